"""Files written whole: under a temporary name, flushed to disk, then renamed over the old one,
so a reader (or a process killed mid-write) finds the old file or the new one, never a mix.
Imports nothing heavy, for callers that must not start numpy or Warp (a finished sweep)."""

from __future__ import annotations

import os
from pathlib import Path


def atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".partial")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
