"""A batch of independent networks (wavewarp/model/batch.py): every member, whatever the others
do, gets exactly the spikes, weights, SVF and trajectories it gets alone.

Members differ in seed, cell count and parameters. Each test also checks that the members really
shared launches (a batch that ran them one after another would pass the equalities vacuously),
and that the members differ from one another (so equal results are not one network's, copied).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import wavewarp
from wavewarp.model.batch import Batch
from wavewarp.model.kernel_params import PhaseSettings
from wavewarp.planner import Planner
from wavewarp.scenario import load_scenario

from conftest import DEVICES
from sheet_helpers import SpikeRecorder, constant_exciters, empty_synapses, make_params, make_sheet

TINY = str(Path(__file__).parent / "data" / "tiny.toml")
TWO_ROOMS = str(Path(__file__).parent / "data" / "two-rooms.toml")


def tiny(seed: int | None = None, **groups) -> tuple:
    """The tiny scenario (500 cells, an L-shaped room) with some parameters changed."""
    sc = load_scenario(TINY)
    if groups:
        sc = dataclasses.replace(sc, params=sc.params.replace(**groups))
    return sc, seed


def whole_run(sc, seed, device):
    """What a member does: explore, wave, navigate, keeping every spike."""
    def run():
        planner = Planner(sc, device=device, seed=seed, spikes=True)
        result = planner.run()
        return result, planner.spikes.arrays(), planner.explored_weights
    return run


def shared(batch: Batch) -> None:
    """Guard: the members' fused blocks ran in shared launches, not one member at a time."""
    per_member = [m.launches for m in batch.members]
    assert all(n > 0 for n in per_member) and batch.launches < sum(per_member)


def assert_same_run(a, b) -> None:
    (ra, sa, wa), (rb, sb, wb) = a, b
    for key in ("cell", "time_ms", "phase", "trial"):
        np.testing.assert_array_equal(sa[key], sb[key])
    np.testing.assert_array_equal(ra.exploration.pre, rb.exploration.pre)
    np.testing.assert_array_equal(ra.exploration.potential, rb.exploration.potential)
    np.testing.assert_array_equal(wa, wb)
    np.testing.assert_array_equal(ra.wave.weights_after, rb.wave.weights_after)
    np.testing.assert_array_equal(ra.wave.first_spike_ms, rb.wave.first_spike_ms)
    np.testing.assert_array_equal(ra.svf, rb.svf)
    assert [p.kind for p in ra.health] == [p.kind for p in rb.health]
    assert len(ra.trials) == len(rb.trials)
    for x, y in zip(ra.trials, rb.trials):
        assert (x.outcome, x.trial.reached_target, x.trial.time_ms, x.trial.spike_count) == \
            (y.outcome, y.trial.reached_target, y.trial.time_ms, y.trial.spike_count)
        np.testing.assert_array_equal(x.trial.trajectory, y.trial.trajectory)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("cpu_threads", [1, 2], ids=["one-launch", "two-launches"])
def test_members_of_other_seeds_sizes_parameters_and_scenarios_get_what_they_get_alone(device, cpu_threads):
    """On the CPU, every member in one launch, or the members split over two launches that
    run at once (`Batch.cpu_threads`); on CUDA always one launch."""
    drive = load_scenario(TINY).params.navigate.drive
    members = [tiny(), tiny(5, cells={"cell_count": 300}, navigate={"drive": 0.9 * drive}),
               tiny(7, cells={"cell_count": 400}, wave={"synaptic_gain": 0.8}, inhibition={"gain": 0.12}),
               (load_scenario(TWO_ROOMS), None)]  # another arena, one start unreachable
    alone = [whole_run(sc, seed, device)() for sc, seed in members]
    batch = Batch(cpu_threads)
    outcomes = batch.run([whole_run(sc, seed, device) for sc, seed in members])
    shared(batch)
    counts = [len(a[1]["cell"]) for a in alone]
    assert len(set(counts)) == 4 and min(counts) > 1000  # guard: four different networks, all spiking
    for a, o in zip(alone, outcomes):
        assert o.ok, o.error
        assert set(np.unique(a[1]["phase"])) == {0, 1, 2}  # guard: every phase spiked
        assert any(t.outcome == "reached" for t in a[0].trials)
        assert_same_run(a, o.value)


@pytest.mark.parametrize("device", DEVICES)
def test_members_that_stop_early_sweep_die_or_fail_change_no_other(device):
    """Beside a healthy member: one whose wave dies (no start is reachable, so it has no
    navigation), one whose wave sweeps the sheet, one whose trial ends at once (its start next
    to the target), and one that blows up in its wave. The healthy member, and each of the
    others that finish, get what they get alone; the one that fails reports its own error."""
    target = load_scenario(TINY).targets[0].position
    healthy = tiny(3)
    died = tiny(3, wave={"synaptic_gain": 0.3})
    swept = tiny(4, wave={"synaptic_gain": 3.0})
    near_sc, _ = tiny(6)
    start = (np.asarray(target) - [0.0, 0.08],)
    near = (dataclasses.replace(near_sc, starts=start, environments=(
        dataclasses.replace(near_sc.environments[0], starts=start),)), 6)
    blown = tiny(3, wave={"synaptic_gain": 1e5})
    members = [healthy, died, swept, near, blown]
    alone = [whole_run(sc, seed, device)() for sc, seed in members[:-1]]
    batch = Batch()
    outcomes = batch.run([whole_run(sc, seed, device) for sc, seed in members])
    shared(batch)
    (h, d, s, n), failed = alone, outcomes[-1]
    assert [p.kind for p in h[0].health] == [] and h[0].trials[0].outcome == "reached"  # guards: what each is
    assert "died" in [p.kind for p in d[0].health] and d[0].trials[0].outcome == "unreachable"
    assert "swept" in [p.kind for p in s[0].health]
    assert n[0].trials[0].outcome == "reached" and n[0].trials[0].trial.time_ms < h[0].trials[0].trial.time_ms / 2
    assert not failed.ok and type(failed.error).__name__ == "NumericalError"
    launches = [m.launches for m in batch.members]
    assert launches[1] < launches[0] and launches[4] < launches[0]  # guard: they ended while the healthy one went on
    for a, o in zip(alone, outcomes):
        assert o.ok, o.error
        assert_same_run(a, o.value)


def sheet_run(n: int, amplitude, device: str, steps: int = 1500):
    """A sheet of n unconnected cells, each under its constant current (nA), with global
    inhibition on (noise off, adaptation off): its spikes, and its inhibition and membranes after
    each block."""
    params = make_params()

    def run():
        sheet = make_sheet(n, params, device, seed=n)
        empty_synapses(sheet)
        rec = SpikeRecorder(sheet)
        constant_exciters(sheet, amplitude)
        sheet.begin_phase(PhaseSettings("test", inhibition=True, adaptation_scale=0.0))
        seen = []
        sheet.observers.append(lambda step: seen.append(
            (step, float(sheet.inhibition_drive.numpy()[0]), float(sheet.inhibition_current.numpy()[0]),
             sheet.u.numpy().copy())))
        sheet.run(steps, block=100)
        sheet.drain()
        return sorted(rec.events()), seen
    return run


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("cpu_threads", [1, 2], ids=["one-launch", "two-launches"])
def test_inhibition_never_crosses_members(device, cpu_threads):
    """One member's sheet fires hard under its own strong inhibition; beside it, a sheet held
    just below threshold (any inhibition from elsewhere would pull its membranes down) and one
    firing sparsely (any inhibition from elsewhere would change its spikes) see none of it."""
    hard = sheet_run(200, np.linspace(2.0, 8.0, 200), device)
    quiet = sheet_run(60, 0.45, device)
    sparse = sheet_run(90, np.linspace(0.52, 0.8, 90), device)
    alone = [f() for f in (quiet, sparse)]
    batch = Batch(cpu_threads)
    outcomes = batch.run([hard, quiet, sparse])
    shared(batch)
    assert all(o.ok for o in outcomes), [o.error for o in outcomes]
    (hard_spikes, hard_seen), (quiet_spikes, quiet_seen), (sparse_spikes, sparse_seen) = (o.value for o in outcomes)
    assert len(hard_spikes) > 200 and min(i for _, _, i, _ in hard_seen) > 5.0  # guard: hard, and inhibited
    assert quiet_spikes == [] and all(d == 0.0 and i == 0.0 for _, d, i, _ in quiet_seen)
    r_i = 20.0 * 0.45  # R_m i: where the quiet membranes settle, 1 mV below threshold
    assert np.allclose(quiet_seen[-1][3], r_i, atol=1e-3)
    # guard: sparse, under a weak inhibition of its own (the hard member's would silence it)
    assert 0 < len(sparse_spikes) < len(hard_spikes) / 5 and 0.0 < max(i for _, _, i, _ in sparse_seen) < 1.0
    for (spikes, seen), (spikes_alone, seen_alone) in zip(((quiet_spikes, quiet_seen), (sparse_spikes, sparse_seen)),
                                                          alone):
        assert spikes == spikes_alone
        assert [s[:3] for s in seen] == [s[:3] for s in seen_alone]
        for x, y in zip(seen, seen_alone):
            np.testing.assert_array_equal(x[3], y[3])


@pytest.mark.parametrize("device", DEVICES)
def test_build_many_and_plan_many_equal_build_and_plan(device):
    """The API: `build_many` gives each member the network `build` gives it (synapses and
    weights), and `plan_many` each network the plan its `plan` gives (spikes, SVF, trajectories);
    a plan's own request (here other starts) is kept."""
    specs = [{"scenario": TINY, "seed": 2}, {"scenario": TINY, "seed": 9, "params": {"cells": {"cell_count": 350}}}]
    nets = wavewarp.build_many(specs, device=device)
    alone = [wavewarp.build(tiny(**s.get("params", {}))[0], device=device, seed=s["seed"]) for s in specs]
    requests = [{"spikes": True}, {"spikes": True, "starts": [[0.9, 0.15], [0.6, 0.2]]}]
    plans = wavewarp.plan_many(nets, requests)
    plans_alone = [n.plan(**r) for n, r in zip(alone, requests)]
    assert len(nets[0].positions) != len(nets[1].positions)  # guard: two sizes
    for net, one in zip(nets, alone):
        np.testing.assert_array_equal(net.synapses, one.synapses)
        np.testing.assert_array_equal(net.explored_weights, one.explored_weights)
    for p, q in zip(plans, plans_alone):
        assert len(p.trajectories) == len(q.trajectories) and p.outcomes == q.outcomes
        for key in ("cell", "time_ms", "phase", "trial"):
            np.testing.assert_array_equal(p.spikes[key], q.spikes[key])
        np.testing.assert_array_equal(p.svf, q.svf)
        np.testing.assert_array_equal(p.first_spike_ms, q.first_spike_ms)
        for x, y in zip(p.trajectories, q.trajectories):
            np.testing.assert_array_equal(x, y)
    assert plans[1].network is nets[1]  # a plan of the batch replans like any other


def test_a_failed_member_is_reported_and_the_rest_are_returned():
    specs = [{"scenario": TINY, "seed": 2, "params": {"cells": {"cell_count": 200}}},
             {"scenario": TINY, "seed": 2, "params": {"cells": {"cell_count": 200}, "wave": {"synaptic_gain": 1e5}}}]
    with pytest.raises(wavewarp.BatchError, match="1 of 2 members failed .*NumericalError"):
        wavewarp.run_many(specs)
    good, bad = wavewarp.run_many(specs, return_exceptions=True)
    assert isinstance(good, wavewarp.Plan) and type(bad).__name__ == "NumericalError"
    with pytest.raises(ValueError, match="unknown keys"):
        wavewarp.build_many([{"scenario": TINY, "sede": 1}])
