"""Worker processes that end with their driver, however it ends: a clean exit, SIGTERM, or a
SIGKILL (an out-of-memory kill, `kill -9`) that gives it no chance to stop them itself.

`bind_to_parent(pid)` runs first in each worker (a pool's initializer). On Linux it asks the
kernel to send the worker SIGKILL when the driver dies (`prctl(PR_SET_PDEATHSIG)`), then checks
that the driver is still its parent, since it may have died before the call. Where prctl is
missing (macOS, the BSDs) a daemon thread polls the parent's pid instead and ends the worker when
it changes (the orphan was handed to init or a subreaper). On Windows a parent's death does not
change the pid its children see, and nothing here ends them.

Measured (`python -m benchmarks.worker_death`, benchmarks/RESULTS.md; 2 workers, 5 trials of
each case, Linux, Python 3.11): with the driver killed by SIGKILL and no binding, every worker
outlived it (alive after 8 s, as did the resource tracker). PR_SET_PDEATHSIG ended every worker
within 0.08 s whatever it was doing: idle, in Python, in Warp kernels, or in a C call that holds
the GIL for seconds. A thread polling the parent's pid (every 0.2 s), or one blocked on a pipe
that only the driver can write, ended idle and busy workers within 0.3 s but waited for the end
of a GIL-holding call (1.3-5.0 s here, as long as the call lasts): a fallback, not a guarantee. multiprocessing's
resource tracker needs no binding of its own: it ends at EOF on its pipe, which the kernel closes
with the last worker (at most 0.15 s after it here).

The kernel sends the signal when the thread that started the worker ends, not the process: the
pool must be started from a thread that lives as long as the driver (a sweep starts its pool from
the main thread, where its signal handling must run anyway).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
"""linux/prctl.h: the signal this process gets when its parent dies."""

POLL_S = 0.2
"""How often the fallback watcher reads the parent's pid, s."""


def set_parent_death_signal() -> bool:
    """Ask Linux to send this process SIGKILL when its parent dies; False where it cannot."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def watch_parent(parent_pid: int, poll_s: float = POLL_S) -> threading.Thread:
    """A daemon thread that ends this process once its parent is no longer `parent_pid`."""

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(1)

    thread = threading.Thread(target=watch, name="wavewarp-lifeline", daemon=True)
    thread.start()
    return thread


def bind_to_parent(parent_pid: int) -> str:
    """Make this process end when `parent_pid`, its parent, does; returns the mechanism used."""
    if set_parent_death_signal():
        if os.getppid() != parent_pid:  # the parent died before the kernel was asked
            os.kill(os.getpid(), signal.SIGKILL)
        return "pdeathsig"
    watch_parent(parent_pid)
    return "watcher"
