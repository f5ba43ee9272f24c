"""wavewarp: spiking-wavefront path planning (Ponulak & Hopfield 2013) on NVIDIA Warp."""

import os as _os

from .version import __version__

# An installed wavewarp holds kernels/ and scenarios/ as wavewarp.kernels and wavewarp.scenarios.
# In a source checkout they sit beside this folder; let the package find them there too, so the
# checkout runs without installing (`PYTHONPATH=. python -m wavewarp ...`).
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if not _os.path.isdir(_os.path.join(_os.path.dirname(__file__), "kernels")) and _os.path.isfile(
    _os.path.join(_root, "kernels", "__init__.py")
):
    __path__.append(_root)

__all__ = ["BatchError", "Plan", "PlanningNetwork", "SpikeMonitor", "__version__", "build", "build_many", "load",
           "plan_many", "run_many"]


def __getattr__(name: str):
    """The API (wavewarp.build, .load, ...) is imported on first use: Warp is heavy to start."""
    if name in ("Plan", "PlanningNetwork", "build", "load"):
        from . import api

        return getattr(api, name)
    if name in ("BatchError", "build_many", "plan_many", "run_many"):
        from . import many

        return getattr(many, name)
    if name == "SpikeMonitor":
        from .model.spikes import SpikeMonitor

        return SpikeMonitor
    raise AttributeError(f"module 'wavewarp' has no attribute {name!r}")
