"""Stopping between steps, on Ctrl-C (SIGINT) or on the SIGTERM a batch scheduler sends (SLURM
at its time limit, Kubernetes stopping a pod, systemd): the first signal asks the step loop to
stop after the current step, so what is complete can be written and recordings closed cleanly; a
second one, of either kind, raises KeyboardInterrupt at once.

A command stopped this way exits with 128 + the signal's number, as a shell reports a process
the signal ended: 130 for SIGINT, 143 for SIGTERM (`exit_status`).
"""

from __future__ import annotations

import contextlib
import signal

SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that ask for a stop."""


class Interrupted(Exception):
    """Raised by the step loop after a requested stop."""


_received: int | None = None
"""The last stop signal received since `install`, or None."""
_requested = False


def _handler(signum, frame):
    global _requested, _received
    _received = signum
    if _requested:
        raise KeyboardInterrupt
    _requested = True


def install() -> None:
    """Handle SIGINT and SIGTERM from now on (in the main thread), with no stop requested."""
    global _requested, _received
    _requested, _received = False, None
    for s in SIGNALS:
        signal.signal(s, _handler)


@contextlib.contextmanager
def handling():
    """`install` for the length of a block, then the handlers from before are put back and the
    request is dropped (a later run in the same process starts afresh; `exit_status` still tells
    the signal). Inside another such block (a command around a library call) it changes
    nothing, so a signal that came before is not forgotten."""
    global _requested
    if signal.getsignal(signal.SIGINT) is _handler:
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    install()
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _requested = False


def requested() -> bool:
    return _requested


def check() -> None:
    if _requested:
        raise Interrupted


def signal_name() -> str:
    """The name of the signal that asked for the stop (SIGINT when none was received: a
    KeyboardInterrupt that Python raised itself)."""
    return signal.Signals(_received or signal.SIGINT).name


def exit_status() -> int:
    """128 + the stop signal's number: 130 for SIGINT, 143 for SIGTERM."""
    return 128 + int(_received or signal.SIGINT)
