"""What `wavewarp run` and `wavewarp check` say: each start's outcome, the target it reached and
its path ratio, every time labelled model or wall, and the changes of the world, listed by
`check` and said by the run when they happen."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from wavewarp.cli import main
from wavewarp.outputs.run_report import trial_lines, wave_line

from test_replan import small_door


DATA = Path(__file__).parent / "data"
TRIAL = re.compile(r"^  start (\d+): reached T(\d+), path (\d+\.\d{3}), (\d+\.\d{3}) x the geodesic"
                   r"( of the world as it changed)?, in (\d+\.\d\d) s model time$", re.M)


def summary(trials, ratios, changes=()) -> dict:
    return {"trials": trials, "accuracy": {"path_ratio": ratios}, "changes": list(changes),
            "environments": [{"name": "arena", "accuracy": {"path_ratio": ratios}}],
            "wave": {"fired_fraction": 0.995, "duration_ms": 81.4, "never_reached": 3, "fired_without_basin": 4}}


def trial(outcome, target=None, length=1.0, time_s=2.0):
    return {"outcome": outcome, "reached_target": target, "path_length": length, "time_s": time_s,
            "environment": "arena"}


def test_each_start_gets_its_outcome_target_ratio_and_model_time():
    s = summary([trial("reached", 1, 1.049, 3.9), trial("timeout", None, 0.5, 12.0), trial("unreachable", None, 0.0, 0)],
                [1.0123, None, None])
    assert trial_lines(s) == [
        "start 0: reached T1, path 1.049, 1.012 x the geodesic, in 3.90 s model time",
        "start 1: timeout, path 0.500, in 12.00 s model time",
        "start 2: unreachable (the wave never reached it)"]
    assert wave_line(s) == ("wave: 99.5% of cells fired within 81 ms model time; 3 never fired, "
                            "4 fired without a basin")
    changed = summary([trial("reached", 0), trial("reached", 0)], [1.05, 1.02],
                      [{"kind": "add", "agents": [{"trial": 0, "finished": False}, {"trial": 1, "finished": True}]}])
    lines = trial_lines(changed)
    assert lines[0].endswith("1.050 x the geodesic of the world as it changed, in 2.00 s model time")
    assert "changed" not in lines[1]  # it had arrived before the change


@pytest.mark.slow  # a whole run
def test_a_run_prints_what_summary_json_holds(tmp_path):
    import json

    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "wavewarp", "run", str(DATA / "tiny.toml"), "--out", str(out),
                        "--no-record"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    (m,) = TRIAL.findall(r.stdout)
    start, target, path, ratio, _, model_s = m
    t = s["trials"][0]
    assert (int(start), int(target)) == (0, t["reached_target"])
    assert float(path) == pytest.approx(t["path_length"], abs=5e-4)
    assert float(ratio) == pytest.approx(s["accuracy"]["path_ratio"][0], abs=5e-4)
    assert float(model_s) == pytest.approx(t["time_s"], abs=5e-3)
    wall = re.search(r"^  wall time: explore (\d+\.\d) s, wave (\d+\.\d) s, navigate (\d+\.\d) s$", r.stdout, re.M)
    assert wall and float(wall.group(1)) == pytest.approx(s["phase_seconds"]["explore"], abs=0.05)
    for line in r.stdout.splitlines():  # every time on stdout says which clock it is
        for seconds in re.finditer(r"\d s\b(.{0,12})", line):
            assert "model" in line or "wall" in line, line


def test_check_lists_each_change_with_its_time_and_polygon(capsys):
    assert main(["check", "t-maze-door"]) == 0
    out = capsys.readouterr().out
    assert ("  change 0: at 800 ms of navigation, obstacle 'door' added, polygon "
            "[[0.24, 0.8], [0.32, 0.8], [0.32, 1], [0.24, 1]]") in out.splitlines()


def test_check_lists_a_removal_and_the_timed_refresh(tmp_path, capsys):
    (tmp_path / "d.toml").write_text(with_removal())
    assert main(["check", str(tmp_path / "d.toml")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "  change 1: at 600 ms of navigation, obstacle 'door' removed" in lines
    assert "  refresh: a new wave every 400 ms of navigation" in lines


def with_removal() -> str:
    """The small door with a timed refresh every 400 ms and the door removed again at 600 ms."""
    head, nav = small_door(refresh_every=400.0).split("[cells]", 1)
    return head + '[[changes]]\ntime = 600.0\nremove = "door"\n\n[cells]' + nav


@pytest.mark.slow  # a whole run
def test_a_run_says_each_change_and_refresh_when_it_happens(tmp_path, capsys):
    (tmp_path / "d.toml").write_text(with_removal())
    main(["run", str(tmp_path / "d.toml"), "--out", str(tmp_path / "out"), "--no-record"])
    lines = capsys.readouterr().out.splitlines()
    said = [k for k, line in enumerate(lines) if "ms model time of navigation" in line]
    assert [re.search(r"at (\d+) ms", lines[k]).group(1) for k in said] == ["300", "400", "600", "800"]
    assert "obstacle 'door' added, polygon [[0.24, 0.8], [0.32, 0.8], [0.32, 1], [0.24, 1]]" in lines[said[0]]
    assert "cells silenced" in lines[said[0]] and "refresh (the world unchanged)" in lines[said[1]]
    assert "obstacle 'door' removed" in lines[said[2]]
    assert all(re.search(r"a new wave from the targets, \d+ ms model time, \d+\.\d\d s wall$", lines[k]) for k in said)
    summary_line = next(k for k, line in enumerate(lines) if "trials reached a target" in line)
    assert max(said) < summary_line  # said as they came, before the run's summary


def test_several_environments_take_each_trials_ratio_from_its_own_environment():
    from wavewarp.outputs.run_report import trial_ratios

    trials = [dict(trial("reached", 0), environment=e) for e in ("A", "B", "B")]
    s = {"trials": trials, "accuracy": {"path_ratio": [1.1]}, "changes": [], "wave": {},
         "environments": [{"name": "A", "accuracy": {"path_ratio": [1.1]}},
                          {"name": "B", "accuracy": {"path_ratio": [1.2, 1.3]}}]}
    assert trial_ratios(s) == [1.1, 1.2, 1.3]
    assert [line.split(":")[0] for line in trial_lines(s)] == ["start 0 (A)", "start 1 (B)", "start 2 (B)"]
