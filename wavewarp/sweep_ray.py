"""Which Ray cluster `wavewarp sweep --engine ray` uses, decided before Ray is imported.

Left to itself, `ray.init()` joins the cluster named in RAY_ADDRESS, or else the one whose
address the last `ray start` on this machine left in `<temp>/ray/ray_current_cluster`, even when
that session is long dead or belongs to another job, and a sweep then hangs or lands on the wrong
machines. So the sweep joins a cluster only when asked to (`--address`, or RAY_ADDRESS set in
its environment), and otherwise starts a local instance of its own (`address="local"`), saying
which it did and naming a session file it passed over.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

SESSION_FILE = "ray_current_cluster"
"""Where `ray start` writes the address of the cluster it started, in Ray's temporary folder."""


@dataclass(frozen=True)
class RayTarget:
    address: str
    """What the sweep passes to `ray.init(address=...)`: "local" starts an instance of its own."""
    message: str
    """The line the sweep prints about it."""

    @property
    def starts_local(self) -> bool:
        return self.address == "local"


def session_file(environ=None) -> Path:
    """`<temp>/ray/ray_current_cluster`, with <temp> RAY_TMPDIR or the system's temporary folder
    (as Ray finds it)."""
    environ = os.environ if environ is None else environ
    return Path(environ.get("RAY_TMPDIR") or tempfile.gettempdir()) / "ray" / SESSION_FILE


def ray_target(address: str | None, environ=None) -> RayTarget:
    """The cluster a sweep uses: `address` (--address) if given, else RAY_ADDRESS if set, else a
    local instance of its own; a session file left by `ray start` is named, not joined."""
    environ = os.environ if environ is None else environ
    if address:
        return RayTarget(address, f"ray: joining the cluster at {address} (--address)")
    if environ.get("RAY_ADDRESS"):
        given = environ["RAY_ADDRESS"]
        return RayTarget(given, f"ray: joining the cluster at {given} (RAY_ADDRESS)")
    message = "ray: starting a local Ray instance for this sweep (it ends with the sweep)"
    stale = session_file(environ)
    try:
        left = stale.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError):
        left = None
    if left is not None:
        message += (f"; the session of an earlier `ray start` in {stale} ({left or 'no address'}) is not joined: "
                    "--address auto joins it")
    return RayTarget("local", message)
