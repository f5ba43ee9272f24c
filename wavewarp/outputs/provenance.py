"""Where a run came from: the versions it ran with and the device's name (summary.json's
`versions`, and the recording's properties)."""

from __future__ import annotations

import platform

from ..version import __version__

DISTRIBUTIONS = ("wavewarp", "warp-lang", "numpy", "scipy", "rerun-sdk", "matplotlib")


def device_name(device: str) -> str:
    """The CPU model or the GPU card a run used."""
    if device.startswith("cuda"):
        import warp as wp

        return wp.get_device(device).name
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def versions(device: str) -> dict:
    """Versions of the distributions a run depends on, keyed by distribution name, with Python and
    the device's name."""
    from importlib import metadata

    out = {}
    for name in DISTRIBUTIONS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = __version__ if name == "wavewarp" else None
    out["python"] = platform.python_version()
    out["device_name"] = device_name(device)
    return out
