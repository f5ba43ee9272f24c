"""Rehearsal (`navigate.mode = "rehearse"`): no agent moves; a cue at the start makes a clump of
activity that goes on by itself and drifts along the SVF to the target. With the SVF zeroed (the
weights as exploration left them) it does not drift towards the target."""

import dataclasses
import json

import numpy as np
import pytest

from wavewarp.outputs.run_dir import summary_dict
from wavewarp.planner import Planner
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.world.scenario import load_scenario

from conftest import DEVICES
from contract_helpers import undefined_keys


@pytest.fixture(scope="module", params=DEVICES)
def rehearsing(request):
    """The T-maze at 2000 cells with kNN synapses and noise off, after one wave, on each device."""
    sc = load_scenario("t-maze")
    p = sc.params.replace(explore={"connectivity": "knn"}, cells={"cell_count": 2000}, wave={"noise": False},
                          navigate={"noise": False, "mode": "rehearse", "rehearse_time_limit": 1500.0})
    planner = Planner(dataclasses.replace(sc, params=p), device=request.param)
    planner.explore()
    planner.wave()
    return planner


def test_the_clump_reaches_the_target_from_every_start(rehearsing):
    trials = rehearsing.navigate()
    h = rehearsing.cells.spacing
    target = rehearsing.scenario.target_positions[0]
    for t in trials:
        r = t.trial.rehearsal
        assert t.outcome == r.outcome == "reached" and r.reached_target == 0
        assert np.linalg.norm(r.points[-1] - target) <= 3 * h + 1e-6
        assert len(t.trial.trajectory) == len(r.points) and np.all(t.trial.trajectory == t.trial.start)  # it stood still
        assert r.path_length > 10 * h  # guard: the clump travelled


def test_with_the_svf_zeroed_the_clump_does_not_drift_to_the_target(rehearsing):
    rehearsing.sheet.network.restore_explored_weights()
    try:
        trials = rehearsing.navigate()
    finally:
        rehearsing.wave()  # the SVF back for the other tests
    h = rehearsing.cells.spacing
    field = geodesic_field(rehearsing.scenario.arena, rehearsing.scenario.target_positions)
    for t in trials:
        r = t.trial.rehearsal
        d = field.at(r.points)
        assert (d[0] - d[-1]) / h < 3.0, t.trial.start
        assert r.outcome != "reached"
        assert len(r.points) > 5  # guard: there was a clump to read out


def test_the_summary_holds_each_rehearsal(rehearsing):
    result = rehearsing.plan_active()
    d = summary_dict(result)
    for t in d["trials"]:
        r = t["rehearsal"]
        assert r["outcome"] == t["outcome"] == "reached" and len(r["points"]) >= 2 and r["time_s"] > 0
        assert t["trajectory"][0] == t["trajectory"][-1] and len(t["trajectory"]) == len(r["points"])
    assert all(v is not None for v in d["accuracy"]["path_ratio"])  # judged by the rehearsed path
    json.dumps(d)
    assert not undefined_keys(d), undefined_keys(d)  # docs/output-contract.md defines each key


def test_the_api_gives_each_starts_rehearsal():
    """`plan.rehearsals` (tests/data/tiny.toml with kNN synapses): the clump's path and outcome
    of each start, which the plan's outcome and accuracy follow; None for a moving agent."""
    import wavewarp
    from pathlib import Path

    from wavewarp.world.scenario import parse_scenario

    text = (Path(__file__).parent / "data" / "tiny.toml").read_text() + '\n[explore]\nconnectivity = "knn"\n'
    moving = wavewarp.build(parse_scenario(text, "<tiny>")).plan()
    assert moving.rehearsals == [None] and moving.outcomes == ["reached"]
    net = wavewarp.build(parse_scenario(text + '[navigate]\nmode = "rehearse"\n', "<tiny>"))
    plan = net.plan()
    (r,) = plan.rehearsals
    assert r.outcome == plan.outcomes[0] == "reached" and r.reached_target == plan.reached_targets[0] == 0
    start = np.asarray(plan.result.scenario.starts[0])
    np.testing.assert_allclose(r.points[0], start, atol=3 * plan.result.cells.spacing)  # the cue's clump
    assert np.all(plan.trajectories[0] == start)  # no agent moved
    assert r.time_ms < moving.result.trials[0].trial.time_ms
