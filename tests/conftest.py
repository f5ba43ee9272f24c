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


def pytest_collection_modifyitems(config, items):
    """Tests marked long are left out unless --long is given: a deselection, not a skip, so that
    `-m` stays free for the quick loop (`-m "not slow"`)."""
    if config.getoption("--long"):
        return
    kept = [item for item in items if item.get_closest_marker("long") is None]
    if len(kept) < len(items):
        config.hook.pytest_deselected(items=[item for item in items if item.get_closest_marker("long")])
        items[:] = kept
