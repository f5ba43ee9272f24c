"""Shared fixtures of the kernel tests: Warp started once, a device parameter (CUDA skipped
cleanly where no CUDA device is available)."""

import os
from pathlib import Path

import pytest
import warp as wp

from wavewarp.explored_cache import ENV_VAR as EXPLORED_CACHE_VAR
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


EXPLORING_MODULES = {
    # modules whose subject is exploration itself, or that compare two explorations that must
    # each run (determinism, CPU against CUDA, fused against captured, two forms of a scenario):
    # they explore afresh, with the explored cache off
    "test_explore", "test_environment_explore", "test_determinism", "test_fused", "test_cuda",
    "test_environment_equivalence", "test_explored_cache", "test_gpu_check",
}
"""Every other test takes explored networks from one cache for the whole suite
(wavewarp/explored_cache.py); a single test opts out with @pytest.mark.explores."""


def explored_cache_folder(config) -> Path:
    """One folder for every worker of the run, under pytest's cache folder: an entry's key holds
    a hash of the code, so entries of another version of the code are never taken."""
    cache = getattr(config, "cache", None)
    if cache is not None:
        return Path(cache.mkdir("wavewarp-explored"))
    return Path(config.rootpath) / ".pytest_cache" / "d" / "wavewarp-explored"


def explores_afresh(item) -> bool:
    return item.path.stem in EXPLORING_MODULES or item.get_closest_marker("explores") is not None


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """The explored cache is on for the test and the fixtures it sets up (a module's fixtures
    are set up with its first test), and for the processes it starts, unless it explores afresh."""
    if explores_afresh(item):
        os.environ.pop(EXPLORED_CACHE_VAR, None)
    else:
        os.environ[EXPLORED_CACHE_VAR] = str(explored_cache_folder(item.config))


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
