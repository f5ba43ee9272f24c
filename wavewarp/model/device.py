"""Starting Warp quietly and choosing a device."""

from __future__ import annotations

import os
import tempfile

import warp as wp

_CUDA_MISSING = "Could not find or load the NVIDIA CUDA driver"
_started = False


def init_warp() -> None:
    """wp.init() without its banner, and without the missing-driver line on CPU-only machines
    (any other native message still reaches stderr)."""
    global _started
    if _started:
        return
    wp.config.log_level = wp.LOG_WARNING
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as capture:
        os.dup2(capture.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        capture.seek(0)
        for line in capture.read().decode(errors="replace").splitlines():
            if _CUDA_MISSING not in line and line.strip():
                os.write(2, (line + "\n").encode())
    _started = True


def resolve_device(name: str) -> str:
    """'cpu', 'cuda' or 'cuda:N' to a Warp device name; ValueError with a reason if unavailable."""
    init_warp()
    if name == "cpu":
        return "cpu"
    if name == "cuda" or name.startswith("cuda:"):
        if not wp.is_cuda_available():
            raise ValueError("no CUDA device is available on this machine (use --device cpu)")
        device = "cuda:0" if name == "cuda" else name
        try:
            wp.get_device(device)
        except Exception:
            raise ValueError(f"no such CUDA device: {name}") from None
        return device
    raise ValueError(f"unknown device '{name}' (expected cpu, cuda or cuda:N)")
