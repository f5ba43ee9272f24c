"""Shared fixtures of the kernel tests: Warp started once, a device parameter (CUDA skipped
cleanly where no CUDA device is available)."""

import pytest
import warp as wp

from wavewarp.model.device import init_warp

init_warp()

CUDA = wp.is_cuda_available()

DEVICES = [
    "cpu",
    pytest.param(
        "cuda:0",
        marks=[pytest.mark.cuda, pytest.mark.skipif(not CUDA, reason="no CUDA device available")],
    ),
]


@pytest.fixture(params=DEVICES)
def device(request):
    """Warp device name: "cpu", and "cuda:0" where a CUDA device exists."""
    return request.param


def pytest_addoption(parser):
    parser.addoption("--long", action="store_true",
                     help="also run the tests marked long (tens of minutes to hours of CPU)")


SLOW_MODULES = {
    # modules whose tests explore a maze, a map or several environments, run whole plans in child
    # processes, build Brian2 or the docs: ten seconds or more each on 2 cores (`--durations`)
    "test_mazes", "test_generated_arenas", "test_map_maze", "test_bench", "test_environment_outputs",
    "test_noise", "test_own_map", "test_two_environments", "test_targets", "test_docs", "test_fuzz", "test_scen",
    "test_signals", "test_sweep", "test_api", "test_recording", "test_fused", "test_brian2_agreement", "test_lazy",
    "test_cli_views", "test_plan_experiments", "test_map_scenario", "test_compare", "test_outcomes", "test_front",
    "test_accuracy", "test_pro_stdp", "test_explore", "test_cost", "test_cli", "test_environment_pairs",
    "test_environment_explore", "test_replan", "test_rehearsal", "test_refresh", "test_health", "test_defaults",
}
"""Marked slow as a whole, so that the quick loop (`pytest -m "not slow"`) keeps the kernels, the
parameters, the scenario checks and the small sheets; CI runs every one of them."""


def pytest_collection_modifyitems(config, items):
    """Tests of SLOW_MODULES are marked slow. Tests marked long are left out unless --long is
    given: a deselection, not a skip, so that `-m` stays free for the quick loop."""
    for item in items:
        if item.path.stem in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)
    if config.getoption("--long"):
        return
    kept = [item for item in items if item.get_closest_marker("long") is None]
    if len(kept) < len(items):
        config.hook.pytest_deselected(items=[item for item in items if item.get_closest_marker("long")])
        items[:] = kept
