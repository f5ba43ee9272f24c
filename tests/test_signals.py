"""Stopped as a batch scheduler stops a job: SIGTERM is handled as Ctrl-C (the step in flight
ends, what is complete is kept and named, exit 143), and no worker of a local sweep outlives its
driver, however the driver ends (SIGKILL included). Real processes and real signals; every wait
is on a condition, bounded in time."""

import csv
import fcntl
import importlib.util
import os
import pty
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import psutil
import pytest

from wavewarp import interrupt

HERE = Path(__file__).parent
TINY = HERE / "data" / "tiny.toml"
POINTS = 12
SPEC = f"""
scenario = "{TINY.as_posix()}"
seeds = [1]
metrics = ["trials.reached:fraction"]
[axes]
"navigate.drive" = {{ low = 20.0, high = 28.0, samples = {POINTS} }}
"""
STARTUP_S = 300
"""Longest wait for a process to reach the moment it is signalled (2 shared cores, Warp to start)."""
EXIT_S = 60
"""Longest wait for a signalled process to end."""
ORPHAN_S = 5
"""Workers must be gone this soon after their driver."""


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(SPEC)
    return path


def rows(out: Path) -> list[dict]:
    try:
        with open(out / "results.csv", newline="") as f:
            return list(csv.DictReader(f))
    except FileNotFoundError:
        return []


def wait_for(condition, timeout: float, what: str, proc: subprocess.Popen | None = None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if value := condition():
            return value
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the process ended ({proc.returncode}) before {what}: {proc.stderr.read()}")
        time.sleep(0.1)
    pytest.fail(f"no {what} within {timeout} s")


def alive(procs: list[psutil.Process]) -> list[psutil.Process]:
    out = []
    for p in procs:
        try:
            if p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def kill_left(procs: list[psutil.Process]) -> None:
    for p in alive(procs):  # a failed test leaves nothing running
        p.kill()


def sweep(spec: Path, out: Path, *extra: str) -> subprocess.Popen:
    """A sweep of its own session (a process group the test can signal whole)."""
    return subprocess.Popen([sys.executable, "-m", "wavewarp", "sweep", str(spec), "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=HERE,
                            start_new_session=True)


def running_sweep(spec: Path, out: Path, *extra: str, rows_before: int = 2):
    """A local sweep of two workers with `rows_before` points finished, and its processes."""
    proc = sweep(spec, out, "--workers", "2", "--quiet", *extra)
    wait_for(lambda: len(rows(out)) >= rows_before, STARTUP_S, f"{rows_before} rows in results.csv", proc)
    children = psutil.Process(proc.pid).children(recursive=True)
    workers = [c for c in children if "spawn_main" in " ".join(c.cmdline())]
    assert len(workers) == 2, [c.cmdline() for c in children]  # the case has the workers it claims
    return proc, children


def test_a_stop_signal_asks_once_and_a_second_stops_at_once():
    before = signal.getsignal(signal.SIGTERM)
    with interrupt.handling():
        os.kill(os.getpid(), signal.SIGTERM)
        wait_for(interrupt.requested, 5, "stop request")
        assert interrupt.exit_status() == 143 and interrupt.signal_name() == "SIGTERM"
        with pytest.raises(interrupt.Interrupted):
            interrupt.check()
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)  # the handler raises first
        assert interrupt.exit_status() == 130
    assert signal.getsignal(signal.SIGTERM) is before
    assert not interrupt.requested()  # a later run in this process is not stopped by it
    interrupt.check()


def test_a_sigkilled_sweep_leaves_no_worker_and_a_rerun_runs_only_the_rest(spec, tmp_path):
    out = tmp_path / "out"
    proc, children = running_sweep(spec, out)
    try:
        proc.kill()
        proc.wait(timeout=EXIT_S)
        killed = time.monotonic()
        wait_for(lambda: not alive(children), ORPHAN_S, "end of every worker and the resource tracker")
        print(f"workers gone {time.monotonic() - killed:.2f} s after the driver")
    finally:
        kill_left(children)
    kept = rows(out)
    assert 2 <= len(kept) < POINTS and all(r["status"] == "ok" for r in kept)  # whole rows only
    again = sweep(spec, out, "--workers", "2")
    stdout, stderr = again.communicate(timeout=STARTUP_S)
    assert again.returncode == 0, stderr
    assert f"{POINTS} points, {len(kept)} already done, {POINTS - len(kept)} to run" in stdout
    final = rows(out)
    assert len(final) == POINTS and len({r["navigate.drive"] for r in final}) == POINTS
    assert all(r["status"] == "ok" for r in final)


@pytest.mark.parametrize("to", ["driver", "group"])
def test_a_sigterm_stops_a_sweep_with_what_finished(spec, tmp_path, to):
    """`group`: the signal reaches every process of the job, as SLURM and systemd send it."""
    out = tmp_path / "out"
    proc, children = running_sweep(spec, out)
    try:
        if to == "driver":
            proc.send_signal(signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGTERM)
        _, stderr = proc.communicate(timeout=EXIT_S)
        assert proc.returncode == 143, stderr
        wait_for(lambda: not alive(children), ORPHAN_S, "end of every worker and the resource tracker")
    finally:
        kill_left(children)
    kept = rows(out)
    assert 2 <= len(kept) < POINTS and all(r["status"] == "ok" for r in kept), kept
    assert f"{len(kept)} points are kept in {out / 'results.csv'}" in stderr
    assert f"runs the {POINTS - len(kept)} left" in stderr and "Traceback" not in stderr
    assert not list(out.glob("*.partial"))


def long_exploration(tmp_path: Path) -> Path:
    """The tiny room, explored long enough to be stopped in the middle."""
    path = tmp_path / "long.toml"
    path.write_text(TINY.read_text() + "\n[explore]\ncoverage = 200.0\nmax_coverage = 200.0\n")
    return path


def signalled_in_exploration(args: list[str], sig: int = signal.SIGTERM) -> tuple[int, str]:
    """Run `wavewarp ARGS` with stderr on a terminal, so its progress shows; once the explore bar
    has moved, send `sig`. Returns the exit status and everything written to stderr."""
    main, secondary = pty.openpty()
    fcntl.ioctl(secondary, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))  # bars need columns
    proc = subprocess.Popen([sys.executable, "-m", "wavewarp", *args], stdout=subprocess.DEVNULL, stderr=secondary,
                            cwd=HERE)
    os.close(secondary)
    text, sent = "", False
    deadline = time.monotonic() + STARTUP_S
    try:
        while True:
            if time.monotonic() > deadline:
                pytest.fail(f"{'no end' if sent else 'no exploration'} in time: {text[-2000:]}")
            ready, _, _ = select.select([main], [], [], 0.2)
            if ready:
                try:
                    chunk = os.read(main, 65536)
                except OSError:  # the terminal's other side closed: the process ended
                    chunk = b""
                if not chunk:
                    break
                text += chunk.decode(errors="replace")
            if not sent and re.search(r"explore\s*:\s*[1-9]\d*%", text):
                proc.send_signal(sig)
                sent, deadline = True, time.monotonic() + EXIT_S
        assert sent, text
        return proc.wait(timeout=EXIT_S), text
    finally:
        os.close(main)
        if proc.poll() is None:
            proc.kill()


@pytest.mark.explores  # the signal must come while it explores
def test_a_sigterm_during_exploration_keeps_a_complete_recording(tmp_path):
    out = tmp_path / "run"
    status, err = signalled_in_exploration(["run", str(long_exploration(tmp_path)), "--out", str(out)])
    assert status == 143, err
    assert "Traceback" not in err
    step = int(re.search(r"interrupted \(SIGTERM\) at step (\d+)", err).group(1))
    assert step > 0
    assert (out / "recording.rrd").exists() and not list(out.glob("*.partial"))
    assert not (out / "summary.json").exists()
    rerun = shutil.which("rerun", path=os.path.dirname(sys.executable)) or shutil.which("rerun")
    if rerun is not None:
        subprocess.run([rerun, "analytics", "disable"], capture_output=True, timeout=EXIT_S)
        check = subprocess.run([rerun, "rrd", "verify", str(out / "recording.rrd")], capture_output=True, text=True,
                               timeout=EXIT_S)
        assert check.returncode == 0, check.stdout + check.stderr


@pytest.mark.explores  # the signal must come while it explores
def test_a_sigterm_during_explore_writes_no_network(tmp_path):
    net = tmp_path / "net.npz"
    status, err = signalled_in_exploration(["explore", str(long_exploration(tmp_path)), "--out", str(net)])
    assert status == 143, err
    assert f"explore interrupted (SIGTERM); nothing was written to {net}" in err and "Traceback" not in err
    assert not net.exists() and not list(tmp_path.glob("*.partial"))


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed (pip install '.[ray]')")
def test_a_sigterm_stops_a_ray_sweep_and_its_local_instance(spec, tmp_path):
    out = tmp_path / "out"
    # "local": Ray starts an instance of its own, even where another one runs (`ray start`, RAY_ADDRESS)
    proc = subprocess.Popen([sys.executable, "-m", "wavewarp", "sweep", str(spec), "--out", str(out), "--engine", "ray",
                             "--address", "local", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=HERE)
    children = []
    try:
        wait_for(lambda: len(rows(out)) >= 1, STARTUP_S, "a row in results.csv", proc)
        children = psutil.Process(proc.pid).children(recursive=True)
        raylets = [c for c in children if "raylet" in c.name()]
        assert raylets, [c.name() for c in children]  # the driver started the instance
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=EXIT_S)
        assert proc.returncode == 143, stderr
        wait_for(lambda: not alive(raylets), EXIT_S, "end of the raylet")
    finally:
        if proc.poll() is None:
            proc.kill()
        kill_left(children)
    kept = rows(out)
    assert 1 <= len(kept) < POINTS and all(r["status"] == "ok" for r in kept)
    assert f"{len(kept)} points are kept" in stderr
