"""CPU and CUDA give the same answer; CUDA gives the same answer twice.

Runs only where CUDA is available (skipped, with the reason, on CPU-only machines)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import warp as wp

from wavewarp.model.device import init_warp
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

init_warp()
pytestmark = pytest.mark.skipif(not wp.is_cuda_available(), reason="no CUDA device on this machine")

TINY = Path(__file__).parent / "data" / "tiny.toml"


def quiet(scenario):
    p = scenario.params.replace(explore={"noise": False}, wave={"noise": False}, navigate={"noise": False})
    return dataclasses.replace(scenario, params=p)


@pytest.fixture(scope="module")
def runs():
    sc = quiet(load_scenario(TINY))
    return {dev: Planner(sc, device=dev).run() for dev in ("cpu", "cuda:0")}, Planner(sc, device="cuda:0").run()


def test_cpu_and_cuda_fire_the_same_steps(runs):
    (both, _) = runs
    a, b = both["cpu"].wave.first_spike_ms, both["cuda:0"].wave.first_spike_ms
    same = np.mean((a == b) | (np.isnan(a) & np.isnan(b)))
    assert same >= 0.99


def test_cpu_and_cuda_reach_the_same_targets(runs):
    (both, _) = runs
    for x, y in zip(both["cpu"].trials, both["cuda:0"].trials):
        assert x.trial.reached_target == y.trial.reached_target


def test_cuda_is_deterministic(runs):
    (both, again) = runs
    first = both["cuda:0"]
    np.testing.assert_array_equal(first.exploration.pre, again.exploration.pre)
    np.testing.assert_array_equal(first.wave.first_spike_ms, again.wave.first_spike_ms)
    for x, y in zip(first.trials, again.trials):
        np.testing.assert_array_equal(x.trial.trajectory, y.trial.trajectory)


TWO_ROOMS = Path(__file__).parent / "data" / "two-rooms-envs.toml"


def differing_partners(a: np.ndarray, b: np.ndarray, m: int) -> int:
    """Partners that one exploration chose and the other did not, per cell and environment block
    of m slots (a partner in another slot of the same block is the same partner)."""
    out = 0
    for k in range(0, a.shape[1], m):
        for x, y in zip(a[:, k:k + m], b[:, k:k + m]):
            out += len(set(x[x >= 0].tolist()) ^ set(y[y >= 0].tolist()))
    return out


def test_several_environments_explore_alike_and_give_the_same_waves_on_cpu_and_cuda():
    """Exploration of each environment in turn, and a wave in each, read the active
    environment's centres on either device alike. The explorations agree but for a few near-tied
    partners (the devices' exp in the sensory drive may differ in the last bit, so a cell can
    fire a step apart); on the same synapses the waves are identical."""
    from wavewarp.world.scenario import parse_scenario

    sc = quiet(parse_scenario(TWO_ROOMS.read_text() + "[cells]\ncell_count = 400\n", str(TWO_ROOMS)))
    planners = {dev: Planner(sc, device=dev) for dev in ("cpu", "cuda:0")}
    for p in planners.values():
        p.explore()
    cpu, cuda = planners["cpu"], planners["cuda:0"]
    a, b = cpu.exploration, cuda.exploration
    assert differing_partners(a.pre, b.pre, sc.params.synapse.inputs_per_cell) <= 0.002 * np.sum(a.pre >= 0)
    same = a.pre == b.pre
    np.testing.assert_array_equal(a.environment[same], b.environment[same])
    cuda.install(a, cpu.explored_weights)
    for name in sc.environment_names:
        x, y = cpu.plan(name).wave.first_spike_ms, cuda.plan(name).wave.first_spike_ms
        assert np.isfinite(x).mean() > 0.9
        np.testing.assert_array_equal(x, y)
