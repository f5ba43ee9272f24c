"""Pro-STDP (`wave.stdp_sign = "pro"`): its field is anti-STDP's reversed, and the agent that
follows the reversed pull reaches the target too; and the external push of Eq. 11's F_ext,
reproducible by seed."""

import dataclasses
import math

import numpy as np
import pytest

from wavewarp.model.params import ModelParameters
from wavewarp.phases.navigate import Navigator
from wavewarp.planner import Planner
from wavewarp.reference.evaluation import angle_errors
from wavewarp.world.arena import Arena
from wavewarp.world.cells import place_cells
from wavewarp.world.scenario import load_scenario
from wavewarp.model.sheet import Sheet
from wavewarp.phases.explore import knn_connectivity

from conftest import DEVICES


@pytest.fixture(scope="module", params=DEVICES)
def both_signs(request):
    """The T-maze at 2000 cells with kNN synapses, noise off: one plan with each sign, on each
    device."""
    sc = load_scenario("t-maze")
    p = sc.params.replace(explore={"connectivity": "knn"}, cells={"cell_count": 2000}, wave={"noise": False},
                          navigate={"noise": False, "time_limit": 5000.0, "time_per_spacing": 0.0})
    planner = Planner(dataclasses.replace(sc, params=p), device=request.param)
    planner.explore()
    out = {}
    for sign in ("anti", "pro"):
        planner.set_parameters(p.replace(wave={"stdp_sign": sign}))
        out[sign] = planner.plan()
    return out


def test_pro_and_anti_both_reach_the_target_without_push_or_noise(both_signs):
    for sign, plan in both_signs.items():
        assert [t.outcome for t in plan.trials] == ["reached"] * 5, sign


def test_the_pro_field_is_the_anti_field_reversed(both_signs):
    a, b = both_signs["anti"].svf, both_signs["pro"].svf
    both = (np.linalg.norm(a, axis=1) > 0) & (np.linalg.norm(b, axis=1) > 0)
    assert both.mean() > 0.9  # guard: the fields cover the sheet
    assert np.median(angle_errors(b[both], a[both])) >= 150.0


SQUARE = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])


def pushed(device, keys, direction=-1.0, amplitude=0.002):
    """Agents in an open room that spikes do not move (force_gain 0), pushed twice."""
    params = ModelParameters().replace(cells={"cell_count": 400}, navigate={
        "noise": False, "force_gain": 0.0, "time_limit": 400.0, "push_amplitude": amplitude, "push_at": 50.0,
        "push_every": 150.0, "push_duration": 20.0, "push_direction": direction})
    cells = place_cells(SQUARE, params.cells, np.random.default_rng(1))
    sheet = Sheet(cells.positions, params, device, 3, cells.spacing)
    pre = knn_connectivity(SQUARE, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    nav = Navigator(sheet, SQUARE, cells, np.array([[5.0, 5.0]]), params)
    return nav.run_batch([[0.5, 0.5]] * len(keys), keys=keys), cells.spacing, params


@pytest.mark.parametrize("device", DEVICES)
def test_a_push_moves_the_agent_as_eq_11_says(device):
    """A push of amplitude a (spacings per ms^2) for D ms adds a dt h per step to the velocity,
    which the damping then takes away: the displacement is the sum of those steps."""
    (trial,), h, params = pushed(device, [0], direction=90.0)
    nav, dt = params.navigate, params.neuron.dt
    decay = math.exp(-nav.damping * dt)
    v = x = 0.0
    for step in range(int(nav.time_limit / dt)):
        v *= decay
        t = step - int(nav.push_at / dt)
        if t >= 0 and t % int(nav.push_every / dt) < int(nav.push_duration / dt):
            v += nav.push_amplitude * h * dt
        x += v * dt
    end = trial.trajectory[-1] - trial.trajectory[0]
    assert end[0] == pytest.approx(0.0, abs=1e-6)
    assert end[1] == pytest.approx(x, rel=1e-3)
    assert x > 2 * h  # guard: the push moved it some spacings


def test_random_pushes_are_reproducible_by_seed_and_differ_between_trials():
    a, h, _ = pushed("cpu", [0, 1, 2])
    b, _, _ = pushed("cpu", [2, 0])
    ends = [t.trajectory[-1] for t in a]
    np.testing.assert_array_equal(b[0].trajectory, a[2].trajectory)  # a trial's pushes follow its key
    np.testing.assert_array_equal(b[1].trajectory, a[0].trajectory)
    assert np.linalg.norm(ends[0] - ends[1]) > h and np.linalg.norm(ends[1] - ends[2]) > h
