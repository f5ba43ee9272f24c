"""Ctrl-C between steps: the first SIGINT asks the step loop to stop after the current step
(so recordings can be closed cleanly); a second one interrupts at once."""

from __future__ import annotations

import signal


class Interrupted(Exception):
    """Raised by the step loop after a requested stop."""


_requested = False


def _handler(signum, frame):
    global _requested
    if _requested:
        raise KeyboardInterrupt
    _requested = True


def install() -> None:
    global _requested
    _requested = False
    signal.signal(signal.SIGINT, _handler)


def requested() -> bool:
    return _requested


def check() -> None:
    if _requested:
        raise Interrupted
