"""Replanning when the world changes: [[changes]] in a scenario, `plan(obstacles=)` and
`Plan.replan`. At a change the cells inside a new obstacle never fire again, the synapses across
it carry nothing, the agents stay in the changed free space, and a new wave runs from the targets
while the trials wait; bad [[changes]] stop before any run."""

import dataclasses
import json

import numpy as np
import pytest

import wavewarp
from wavewarp.cli import main
from wavewarp.model.kernel_params import PhaseSettings
from wavewarp.model.params import ModelParameters
from wavewarp.model.sheet import Sheet
from wavewarp.phases.replan import agent_raster, crossing_synapses, silenced_cells
from wavewarp.planner import Planner
from wavewarp.world.arena import points_in_polygon
from wavewarp.world.changes import World
from wavewarp.world.scenario import builtin_text, load_scenario, parse_scenario

from conftest import DEVICES
from contract_helpers import undefined_keys
from sheet_helpers import PULSE_NA, SpikeRecorder, constant_exciters

DOOR = np.array([[0.24, 0.8], [0.32, 0.8], [0.32, 1.0], [0.24, 1.0]])


def small_door(**navigate) -> str:
    """t-maze-door with 1500 cells, kNN synapses and short trials: the door closes at 300 ms."""
    text = builtin_text("t-maze-door").replace("time = 800.0", "time = 300.0")
    nav = {"time_limit": 900.0, "time_per_spacing": 0.0, **navigate}
    return text + "\n[cells]\ncell_count = 1500\n[explore]\nconnectivity = \"knn\"\n[navigate]\n" + \
        "".join(f"{k} = {json.dumps(v)}\n" for k, v in nav.items())


@pytest.fixture(scope="module")
def door_net():
    return wavewarp.build(parse_scenario(small_door(), "<small door>"))


@pytest.fixture(scope="module")
def door_plan(door_net):
    return door_net.plan(spikes=True)


def test_a_change_silences_the_cells_inside_and_no_spike_comes_from_them(door_plan):
    (report,) = door_plan.changes
    positions = door_plan.result.cells.positions
    silent = silenced_cells(positions, [DOOR])
    assert report.silenced_cells == silent.sum() > 10  # guard: the door holds cells
    s = door_plan.spikes
    after = s["time_ms"] >= report.step * door_plan.result.scenario.params.neuron.dt
    assert np.count_nonzero(silent[s["cell"][~after]]) > 0  # they fired before the change
    assert np.count_nonzero(silent[s["cell"][after]]) == 0
    assert report.wave_result.fired_fraction > 0.8
    assert np.all(np.isnan(report.wave_result.first_spike_ms[silent]))


def test_after_the_change_the_device_tables_hold_no_synapse_across_the_door(door_net, door_plan):
    """The sheet as the plan left it, in the world after the change: every explored synapse whose
    segment meets the door is out of the device's tables (no presynaptic cell, no weight, in no
    cell's outgoing list), every other one is in, and the door's cells are marked silent."""
    planner = door_net._planner
    positions, pre = planner.cells.positions, planner.exploration.pre
    crossing = crossing_synapses(positions, pre, [DOOR])
    assert crossing.sum() > 100  # guard: exploration made synapses through the doorway
    net = planner.sheet.network
    s = net.synapses
    on_device = s.pre.numpy().reshape(pre.shape)
    assert np.all(on_device[crossing] == -1)
    np.testing.assert_array_equal(on_device[~crossing], pre[~crossing])
    assert np.all(s.w.numpy().reshape(pre.shape)[crossing] == 0.0)
    out_start, out_synapse = s.out_start.numpy(), s.out_synapse.numpy()
    listed = np.zeros(pre.size, bool)
    listed[out_synapse[:out_start[-1]]] = True
    assert not listed[crossing.reshape(-1)].any()
    assert listed[(pre >= 0).reshape(-1) & ~crossing.reshape(-1)].all()
    np.testing.assert_array_equal(net.cell_silenced.numpy() != 0, silenced_cells(positions, [DOOR]))


def test_the_agents_never_stand_inside_the_new_obstacle_and_go_round(door_plan):
    (report,) = door_plan.changes
    under_way = [k for k, a in zip(report.trials, report.agents) if not a.finished]
    assert under_way  # guard: the door closed on agents on their way
    for k, a in zip(report.trials, report.agents):
        path = door_plan.trajectories[k][a.sample:]
        assert not points_in_polygon(path, DOOR).any()
        assert not points_in_polygon(np.asarray(a.position)[None], DOOR).any()
    # the agent in the stem turns back down it, towards the corridor round the door
    k = report.trials.index(0)
    path = door_plan.trajectories[0][report.agents[k].sample:]
    assert path[-1][1] < report.agents[k].position[1] - 0.05


def test_the_summary_lists_the_change_its_wave_and_each_agents_geodesic(door_plan, tmp_path):
    from wavewarp.outputs.run_dir import summary_dict

    d = summary_dict(door_plan.result)
    (c,) = d["changes"]
    assert c["kind"] == "add" and c["name"] == "door" and c["time_ms"] == pytest.approx(300.0)
    assert c["wave"]["model_ms"] > c["wave"]["front_ms"] > 50 and c["wave"]["wall_s"] > 0
    for a in c["agents"]:
        if not a["finished"]:
            assert a["geodesic"] > 0.3  # round by the corridor, from the stem or the junction
    json.dumps(d)
    assert not undefined_keys(d), undefined_keys(d)  # docs/output-contract.md defines each key


def test_a_synapse_across_the_obstacle_carries_no_current(device):
    """Two cells either side of a wall that appears: the synapse between them is out of the
    tables on the device, and a spike of its presynaptic cell no longer reaches the other."""
    params = ModelParameters().replace(synapse={"inputs_per_cell": 2})
    positions = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], np.float32)
    sheet = Sheet(positions, params, device, 1, 1.0)
    pre = np.array([[1, 2], [0, -1], [0, -1]], np.int32)
    sheet.set_synapses(pre, np.full((3, 2), 0.5, np.float32))
    wall = np.array([[0.4, -0.5], [0.6, -0.5], [0.6, 0.5], [0.4, 0.5]])
    crossing = crossing_synapses(positions, pre, [wall])
    np.testing.assert_array_equal(crossing, [[True, False], [True, False], [False, False]])
    net = sheet.network
    net.disable_synapses(crossing)
    s = net.synapses
    assert s.pre.numpy().tolist() == [-1, 2, -1, -1, 0, -1]
    assert s.w.numpy()[[0, 2]].tolist() == [0.0, 0.0] and s.w_explored.numpy()[[0, 2]].tolist() == [0.0, 0.0]
    out_start, out_synapse = s.out_start.numpy(), s.out_synapse.numpy()
    listed = {int(x) for x in out_synapse[:out_start[-1]]}
    assert listed == {1, 4}  # only 2 -> 0 and 0 -> 2 are left
    # cell 1 fires; cell 0, across the wall, gets nothing; cell 0 fires; cell 2 gets its input
    sheet.begin_phase(PhaseSettings("test", adaptation_scale=0.0))
    rec = SpikeRecorder(sheet)
    amp = np.array([0.0, PULSE_NA, 0.0], np.float32)
    sheet.set_exciters(amp, np.zeros(3, np.int32), np.ones(3, np.int32))
    sheet.step()
    for _ in range(3):
        sheet.step()
    assert sheet.syn_sum.numpy()[0] == 0.0 and sheet.active_inputs.numpy()[0] == 0
    sheet.set_exciters(np.array([PULSE_NA, 0, 0], np.float32), np.full(3, sheet.step_index, np.int32),
                       np.full(3, sheet.step_index + 1, np.int32))
    sheet.step()
    sheet.step()
    assert sheet.syn_sum.numpy()[2] > 0.4 and sheet.syn_sum.numpy()[1] == 0.0
    assert {c for c, _ in rec.events()} == {0, 1}
    net.disable_synapses(None)  # everything back, at the explored weight
    assert s.pre.numpy().tolist() == pre.reshape(-1).tolist() and s.w.numpy()[0] == pytest.approx(0.5)


def test_a_silenced_cell_never_fires(device):
    params = ModelParameters().replace(synapse={"inputs_per_cell": 1})
    positions = np.stack([np.arange(6, dtype=np.float32), np.zeros(6, np.float32)], axis=1)
    sheet = Sheet(positions, params, device, 1, 1.0)
    sheet.set_synapses(np.full((6, 1), -1, np.int32), np.zeros((6, 1), np.float32))
    sheet.network.silence_cells(np.array([0, 1, 0, 0, 1, 0], bool))
    sheet.begin_phase(PhaseSettings("test", adaptation_scale=0.0, noise=True))
    rec = SpikeRecorder(sheet)
    constant_exciters(sheet, 5.0)
    sheet.run(500)
    fired = {c for c, _ in rec.events()}
    assert fired == {0, 2, 3, 5}


def test_plan_with_obstacles_and_replan_on_a_saved_network(door_net, door_plan, tmp_path):
    """A saved network plans in a world with an obstacle from the start; `replan` gives the plan
    that changes at its time, equal to the original until then."""
    door_net.save(tmp_path / "net.npz")
    net = wavewarp.load(tmp_path / "net.npz")
    closed = net.plan(obstacles=[DOOR], changes=[])
    assert not closed.changes
    positions = closed.result.cells.positions
    assert np.all(np.isnan(closed.first_spike_ms[silenced_cells(positions, [DOOR])]))
    assert closed.result.scenario.arena.obstacles  # the plan's arena holds the door
    open_plan = net.plan(changes=[])
    again = open_plan.replan(obstacles=[DOOR], at_ms=300.0)
    (report,) = again.changes
    assert report.change.name == "replan[0]"
    for a, b, agent in zip(again.trajectories, door_plan.trajectories, report.agents):
        np.testing.assert_array_equal(a, b)  # the same plan as the scenario's [[changes]]
    for a, b, agent in zip(open_plan.trajectories, again.trajectories, report.agents):
        np.testing.assert_array_equal(a[:agent.sample], b[:agent.sample])
    with pytest.raises(ValueError, match="outside the arena"):
        net.plan(obstacles=[[[0.2, 0.9], [0.3, 0.9], [0.3, 1.2]]])


def test_a_removed_change_gives_its_cells_back():
    world = World(load_scenario("t-maze-door").arena)
    from wavewarp.world.changes import WorldChange

    w = world.after(WorldChange(1.0, "door", DOOR))
    assert w.names == ["door"] and w.arena().obstacles
    back = w.after(WorldChange(2.0, "door"))
    assert not back.changed and back.arena() is world.base
    r = agent_raster(w, 0.01)
    centers = r.centers().reshape(-1, 2)[r.mask.reshape(-1)]
    assert not points_in_polygon(centers, DOOR).any()


BAD_CHANGES = {
    "outside": ('time = 100.0\npolygon = [[0.24, 0.8], [0.32, 0.8], [0.32, 1.3]]', "outside the arena"),
    "late": ('time = 12500.0\npolygon = [[0.24, 0.8], [0.32, 0.8], [0.32, 1.0]]', "time_limit"),
    "unknown": ('time = 100.0\nremove = "gate"', "no obstacle named 'gate'"),
    "target": ("time = 100.0\npolygon = [[0.0, 0.8], [0.2, 0.8], [0.2, 1.0], [0.0, 1.0]]", "covers targets[0]"),
}


@pytest.mark.parametrize("case", sorted(BAD_CHANGES))
def test_bad_changes_are_one_line_errors_before_any_run(case, tmp_path, capsys):
    body, message = BAD_CHANGES[case]
    text = builtin_text("t-maze-door").split("[[changes]]")[0] + "[[changes]]\n" + body + "\n"
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-record"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "changes[0]" in err
    assert not (tmp_path / "out" / "summary.json").exists()


@pytest.mark.cuda
@pytest.mark.parametrize("device", [d for d in DEVICES if d != "cpu"])
def test_cpu_and_cuda_replan_alike_without_noise(device):
    sc = parse_scenario(small_door(noise=False), "<small door>")
    p = sc.params.replace(wave={"noise": False})
    sc = dataclasses.replace(sc, params=p)
    results = {d: Planner(sc, device=d).run() for d in ("cpu", device)}
    a, b = results["cpu"], results[device]
    (ra,), (rb,) = a.changes, b.changes
    assert (ra.silenced_cells, ra.disabled_synapses) == (rb.silenced_cells, rb.disabled_synapses)
    for x, y in zip(ra.agents, rb.agents):  # where the door closed on each agent
        assert x.finished == y.finished
        np.testing.assert_allclose(x.position, y.position, atol=2 * a.cells.spacing)
    x, y = ra.wave_result.first_spike_ms, rb.wave_result.first_spike_ms
    assert np.mean((x == y) | (np.isnan(x) & np.isnan(y))) >= 0.99
    for s, t in zip(a.trials, b.trials):
        assert s.outcome == t.outcome and s.trial.reached_target == t.trial.reached_target
        np.testing.assert_allclose(s.trial.trajectory[-1], t.trial.trajectory[-1], atol=2 * a.cells.spacing)


@pytest.mark.parametrize("body", ['changes = "door"', '[[changes]]\ntime = true\npolygon = [[0.2, 0.8], [0.3, 0.8], [0.3, 1.0]]',
                                  '[[changes]]\ntime = 5.0\npolygon = 3', '[[changes]]\ntime = 5.0\nremove = 5',
                                  '[[changes]]\ntime = 5.0', '[[changes]]\npolygon = [[0.2, 0.8], [0.3, 0.8], [0.3, 1.0]]',
                                  '[[changes]]\ntime = 5.0\nremove = "obstacles[0]"\nname = "x"',
                                  '[[changes]]\ntime = 5.0\npolygon = [[0.2, 0.8], [0.3, 0.8], [0.3, 1.0]]\ncolour = 1'])
def test_malformed_changes_name_their_key(body):
    from wavewarp.world.validation import ScenarioError

    base = builtin_text("t-maze")
    text = body + "\n" + base if body.startswith("changes =") else base.replace("[[targets]]", body + "\n\n[[targets]]", 1)
    with pytest.raises(ScenarioError, match=r": changes"):
        parse_scenario(text, "<bad>")
