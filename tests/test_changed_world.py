"""A plan whose world changes on the way, as its outputs tell it: each trial's path ratio is
measured in the world it navigated (leg by leg between the changes), the figures draw the added
obstacle with its time, and the wave's cells outside every basin are told apart (never fired,
fired without a basin)."""

import json
from pathlib import Path

import numpy as np
import pytest

import wavewarp
from wavewarp.outputs import figures
from wavewarp.outputs.run_dir import summary_dict, write_outputs
from wavewarp.reference.accuracy import exact_geodesic, path_ratios
from wavewarp.world.changes import World
from wavewarp.world.scenario import parse_scenario

from contract_helpers import undefined_keys
from test_replan import DOOR, small_door

pytestmark = pytest.mark.slow  # explores two sheets (tests/conftest.py: SLOW_MODULES)

DATA = Path(__file__).parent / "data"
BLOCK = [[0.4, 0.13], [0.5, 0.13], [0.5, 0.3], [0.4, 0.3]]
"""An obstacle across most of the L-shaped room's lower arm, 100 ms into navigation: the agents
must drop below it to reach the upright arm."""


def blocked_room() -> str:
    """tests/data/tiny.toml with 1500 cells, a second start, and BLOCK appearing at 100 ms."""
    text = (DATA / "tiny.toml").read_text().replace("cell_count = 500", "cell_count = 1500")
    return text.replace('name = "tiny"', 'name = "tiny-block"') + (
        "\n[[starts]]\nposition = [0.8, 0.25]\n\n[[changes]]\ntime = 100.0\nname = \"block\"\n"
        f"polygon = {json.dumps(BLOCK)}\n")


@pytest.fixture(scope="module")
def door():
    """t-maze-door's small variant (the door closes at 300 ms), with time to reach the target."""
    return wavewarp.build(parse_scenario(small_door(time_limit=8000.0), "<small door>")).plan()


@pytest.fixture(scope="module")
def room():
    return wavewarp.build(parse_scenario(blocked_room(), "<blocked room>")).plan()


def open_world_ratios(plan) -> list:
    """The ratios against the world the plan began in, as they were measured before."""
    sc = plan.result.scenario
    trials = [(np.round(t.astype(np.float64), 7), r) for t, r in zip(plan.trajectories, plan.reached_targets)]
    return path_ratios(sc.arena, sc.target_positions, trials)


@pytest.mark.parametrize("which", ["door", "room"])
def test_every_reached_trial_is_measured_in_the_world_it_navigated(which, request):
    plan = request.getfixturevalue(which)
    acc = summary_dict(plan.result)["accuracy"]
    (change,) = plan.changes
    under_way = [k for k, a in zip(change.trials, change.agents) if not a.finished]
    assert under_way and all(o == "reached" for o in plan.outcomes)  # guard: the world changed under them
    assert max(r for r in open_world_ratios(plan) if r is not None) > 1.2  # guard: the old measure fails here
    for k, ratio in enumerate(acc["path_ratio"]):
        assert ratio is not None and 0.98 < ratio <= 1.2, (k, ratio)
    # the geodesic of each trial: to where it stood in the world before, then on in the world after
    sc = plan.result.scenario
    before, after = exact_geodesic(sc.arena), exact_geodesic(World(sc.arena).after(change.change).arena())
    target = sc.target_positions[0]
    for k, agent in zip(change.trials, change.agents):
        start = np.asarray(sc.starts[k], float)
        legs = before.distance(start, agent.position) + after.distance(np.asarray(agent.position), target)
        assert acc["path_geodesic"][k] == pytest.approx(legs, rel=1e-9)


def test_the_figures_draw_the_added_obstacle_when_it_appeared(door, tmp_path, monkeypatch):
    """The trajectory panels of a changed world hold the door as a patch with its polygon and its
    time, and a marker where each agent stood when it closed; starts and targets read S0, T0."""
    write_outputs(tmp_path, door.result)
    drawn = {}
    monkeypatch.setattr(figures, "save", lambda fig, path: drawn.setdefault(Path(path).stem, fig))
    figures.render_run(door.result.scenario.arena, tmp_path, tmp_path / "figures")
    (change,) = summary_dict(door.result)["changes"]
    for name in ("trajectories", "overview"):
        ax = drawn[name].axes[-1] if name == "overview" else drawn[name].axes[0]
        doors = [p for p in ax.patches if p.get_label() == "door from 300 ms"]
        assert len(doors) == 1, [p.get_label() for p in ax.patches]
        np.testing.assert_allclose(doors[0].get_xy()[:4], DOOR)
        marks = [c for c in ax.collections if c.get_label() == "agents at a change"]
        np.testing.assert_allclose(marks[0].get_offsets(), [a["position"] for a in change["agents"]])
        texts = {t.get_text() for t in ax.texts}
        assert {"S0", "S1", "S2", "S3", "T0"} <= texts and "0" not in texts
    svf_axes = drawn["overview"].axes[0]  # the first wave's field: before the door closed
    assert not [p for p in svf_axes.patches if "door" in str(p.get_label())]


def test_never_reached_counts_only_the_cells_that_never_fired(door):
    d = summary_dict(door.result)
    wave = d["wave"]
    first, basin = door.result.wave.first_spike_ms, door.result.basin
    assert wave["never_reached"] == int(np.isnan(first).sum())
    assert wave["fired_without_basin"] == int((np.isfinite(first) & (basin < 0)).sum()) > 0  # guard: some
    assert wave["unlabelled_cells"] == wave["never_reached"] + wave["fired_without_basin"]
    assert not undefined_keys(d), undefined_keys(d)  # docs/output-contract.md defines each key


def test_the_basins_figure_shows_cells_that_never_fired_apart_from_those_without_a_basin(tmp_path, monkeypatch):
    drawn = []
    monkeypatch.setattr(figures, "save", lambda fig, path: drawn.append(fig))
    arena = parse_scenario((DATA / "tiny.toml").read_text(), "tiny").arena
    positions = np.array([[0.1, 0.1], [0.2, 0.1], [0.8, 0.1], [0.9, 0.2], [0.1, 0.6], [0.2, 0.7]])
    basin = np.array([0, 0, 1, -1, -1, -1])
    first = np.array([1.0, 2.0, 1.0, 5.0, np.nan, np.nan])
    figures.basins(arena, positions, basin, [[0.15, 0.1], [0.85, 0.15]], tmp_path / "b.png", first_spike_ms=first)
    (ax,) = drawn[0].axes
    by_label = {c.get_label(): c.get_offsets() for c in ax.collections}
    np.testing.assert_allclose(by_label["never fired (2)"], positions[4:])
    np.testing.assert_allclose(by_label["fired without a basin (1)"], positions[3:4])
