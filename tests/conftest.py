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
