"""Honest outcomes: an unreachable start is reported as such, a run that reaches nothing exits
with its own status, and a rerun into the same folder never mixes two runs' files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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
    text = (DATA / "tiny.toml").read_text() + "\n[navigate]\ntime_limit = 50.0\ntime_per_spacing = 0.0\n"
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


def limit(distance, starts, **navigate):
    """Planner.trial_time_limit for cells at (0, 0) and (1, 0), `distance` along the geodesic."""
    from types import SimpleNamespace

    from wavewarp.model.params import ModelParameters
    from wavewarp.planner import Planner

    cells = SimpleNamespace(positions=np.array([[0.0, 0.0], [1.0, 0.0]], np.float32), spacing=0.01)
    fake = SimpleNamespace(params=ModelParameters().replace(navigate=navigate), cells=cells,
                           front=SimpleNamespace(distance=np.asarray(distance, float)))
    return Planner.trial_time_limit(fake, starts)


def test_a_start_far_along_the_geodesic_gets_time_by_its_distance():
    from wavewarp.model.params import TIME_LIMIT_MOST, NavigateParameters

    nav = NavigateParameters()
    assert limit([0.05, 3.0], [[0.0, 0.0]]) == nav.time_limit  # 5 spacings: the time limit
    assert limit([0.05, 3.0], [[0.9, 0.1]]) == pytest.approx(300 * nav.time_per_spacing)  # 300 spacings
    assert limit([0.05, 3.0], [[0.0, 0.0], [1.0, 0.0]]) == pytest.approx(300 * nav.time_per_spacing)  # the farthest
    assert limit([0.05, np.inf], [[1.0, 0.0]]) == nav.time_limit  # no free path: nothing to measure
    assert limit([0.05, 3.0], [[1.0, 0.0]], time_per_spacing=0.0) == nav.time_limit  # 0: time_limit alone
    assert limit([0.05, 1e9], [[1.0, 0.0]]) == TIME_LIMIT_MOST


def test_the_t_mazes_starts_keep_the_time_limit():
    """Its runs are unchanged: every start lies closer along the geodesic than time_limit /
    time_per_spacing spacings."""
    from wavewarp.planner import Planner
    from wavewarp.reference.geodesic import geodesic_field
    from wavewarp.world.scenario import load_scenario

    sc = load_scenario("t-maze")
    spacing = Planner(sc).cells.spacing
    far = geodesic_field(sc.arena, sc.target_positions).at(np.asarray(sc.starts, float)).max() / spacing
    nav = sc.params.navigate
    assert 50 < far and far * nav.time_per_spacing < nav.time_limit, far  # guard: starts far enough to matter
