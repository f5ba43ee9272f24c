"""Honest outcomes: an unreachable start is reported as such, a run that reaches nothing exits
with its own status, and a rerun into the same folder never mixes two runs' files."""

import json
import subprocess
import sys
from pathlib import Path

DATA = Path(__file__).parent / "data"


def wavewarp(*args):
    return subprocess.run([sys.executable, "-m", "wavewarp", *args], capture_output=True, text=True,
                          cwd=Path(__file__).parent, timeout=600)


def test_disconnected_start_is_unreachable(tmp_path):
    proc = wavewarp("run", str(DATA / "two-rooms.toml"), "--out", str(tmp_path), "--quiet", "--no-record")
    assert proc.returncode == 0, proc.stderr  # the start in the target's room is reached
    trials = json.loads((tmp_path / "summary.json").read_text())["trials"]
    assert trials[0]["outcome"] == "reached" and trials[0]["reached_target"] == 0
    assert trials[1]["outcome"] == "unreachable" and trials[1]["reached_target"] is None


def test_no_trial_reached_exits_3(tmp_path):
    text = (DATA / "two-rooms.toml").read_text()
    only_far = text.replace("[[starts]]\nposition = [0.5, 0.4]\n\n", "")
    p = tmp_path / "far.toml"
    p.write_text(only_far)
    proc = wavewarp("run", str(p), "--out", str(tmp_path / "out"), "--quiet", "--no-record")
    assert proc.returncode == 3
    trials = json.loads((tmp_path / "out" / "summary.json").read_text())["trials"]
    assert [t["outcome"] for t in trials] == ["unreachable"]


def test_timeout_is_not_a_success(tmp_path):
    text = (DATA / "tiny.toml").read_text() + "\n[navigate]\ntime_limit = 50.0\n"
    p = tmp_path / "short.toml"
    p.write_text(text)
    proc = wavewarp("run", str(p), "--out", str(tmp_path / "out"), "--quiet", "--no-record")
    assert proc.returncode == 3
    t = json.loads((tmp_path / "out" / "summary.json").read_text())["trials"][0]
    assert t["outcome"] == "timeout" and t["reached_target"] is None
    assert t["time_s"] == 0.05


def test_rerun_into_the_same_folder_leaves_no_old_files(tmp_path):
    (tmp_path / "recording.rrd").write_bytes(b"old")
    (tmp_path / "summary.json").write_text("{}")
    (tmp_path / "svf.npz.partial").write_bytes(b"old")
    proc = wavewarp("run", str(DATA / "tiny.toml"), "--out", str(tmp_path), "--quiet", "--no-record")
    assert proc.returncode == 0
    assert not (tmp_path / "recording.rrd").exists()  # not recorded this time, so the old one is gone
    assert not (tmp_path / "svf.npz.partial").exists()
    assert json.loads((tmp_path / "summary.json").read_text())["name"] == "tiny"
