"""`wavewarp sweep`: the table a spec gives, resumed after an interruption, with failed points
recorded; the same table from the local engine and from Ray."""

import csv
import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from wavewarp.cli import main

TINY = Path(__file__).parent / "data" / "tiny.toml"
SPEC = f"""
scenario = "{TINY.as_posix()}"
seeds = [1, 2]
metrics = ["wave.fired_fraction", "trials.path_length:mean", "trials.reached:fraction"]
[axes]
"navigate.drive" = [20.0, 24.0, 28.0]
"stdp.amplitude_causal" = {{ low = 0.5, high = 0.7, samples = 3 }}
"""


def rows(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def table(out: Path) -> set:
    """The table without wall_s, as a set: rows may come in any order."""
    return {tuple((k, v) for k, v in r.items() if k != "wall_s") for r in rows(out)}


def sweep_cli(spec: Path, out: Path, *extra) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "wavewarp", "sweep", str(spec), "--out", str(out), "--quiet",
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=Path(__file__).parent)


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "spec.toml"
    path.write_text(SPEC)
    return path


@pytest.fixture(scope="module")
def full(spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("full")
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    return out


def test_a_sweep_gives_one_row_per_point(full):
    r = rows(full)
    assert len(r) == 3 * 3 * 2
    assert len({(x["navigate.drive"], x["stdp.amplitude_causal"], x["seed"]) for x in r}) == 18
    assert all(x["status"] == "ok" and x["error"] == "" for x in r)
    assert all(float(x["trials.reached:fraction"]) == 1.0 for x in r)
    assert list(r[0]) == ["navigate.drive", "stdp.amplitude_causal", "seed", "wave.fired_fraction",
                          "trials.path_length:mean", "trials.reached:fraction", "status", "error", "wall_s",
                          "device", "version"]
    assert (full / "sweep.png").exists() and (full / "results.parquet").exists()
    assert len(list((full / "networks").glob("*.npz"))) == 2  # one exploration per seed, shared by its points


def test_an_interrupted_sweep_resumes_with_only_the_missing_points(spec, full, tmp_path):
    proc = sweep_cli(spec, tmp_path)
    deadline = time.time() + 300
    while time.time() < deadline:
        if (tmp_path / "results.csv").exists() and len(rows(tmp_path)) >= 3:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130
    kept = len(rows(tmp_path))
    assert 3 <= kept < 18
    again = sweep_cli(spec, tmp_path)
    out, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    assert len(rows(tmp_path)) == 18
    assert table(tmp_path) == table(full)


def test_a_finished_sweep_starts_no_worker_and_no_warp(spec, full):
    code = ("import sys; from wavewarp.cli import main; rc = main(['sweep', sys.argv[1], '--out', sys.argv[2]]); "
            "print('warp' in sys.modules, rc)")
    proc = subprocess.run([sys.executable, "-c", code, str(spec), str(full)], capture_output=True, text=True)
    assert "18 points, 18 already done, 0 to run" in proc.stdout
    assert proc.stdout.strip().splitlines()[-1] == "False 0"


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path):
    spec = tmp_path / "fail.toml"
    spec.write_text(f'scenario = "{TINY.as_posix()}"\nseeds = [1]\nmetrics = ["trials.reached:fraction"]\n'
                    '[axes]\n"synapse.a_syn" = [1.0, 1000.0]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet", "--retries", "0"]) == 0
    by_gain = {r["synapse.a_syn"]: r for r in rows(tmp_path / "out")}
    assert by_gain["1.0"]["status"] == "ok"
    assert by_gain["1000.0"]["status"] == "failed" and "numerical blow-up" in by_gain["1000.0"]["error"]


@pytest.mark.parametrize("axes, problem", [
    ('"navigate.drve" = [1.0]', "drive"),
    ('"navigate.drive" = []', "empty"),
    ('"navigate.drive" = [-5.0]', "navigate.drive"),
    ('"nowhere.x" = [1]', "group.field"),
])
def test_a_bad_spec_is_refused_before_any_task(tmp_path, capsys, axes, problem):
    spec = tmp_path / "bad.toml"
    spec.write_text(f'scenario = "{TINY.as_posix()}"\nseeds = [1]\nmetrics = ["wave.fired_fraction"]\n[axes]\n{axes}\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert problem in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed (pip install '.[ray]')")
def test_ray_gives_the_same_table(spec, full, tmp_path):
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert main(["sweep", str(spec), "--out", str(tmp_path), "--engine", "ray", "--quiet"]) == 0
    finally:
        ray.shutdown()
    assert table(tmp_path) == table(full)


def test_a_text_axis_is_summarised_as_categories(tmp_path):
    spec = tmp_path / "text.toml"
    spec.write_text(f'scenario = "{TINY.as_posix()}"\nseeds = [1]\nmetrics = ["trials.reached:fraction"]\n'
                    '[axes]\n"synapse.summation" = ["supralinear", "linear"]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert {r["synapse.summation"] for r in rows(tmp_path / "out")} == {"supralinear", "linear"}
    assert (tmp_path / "out" / "sweep.png").exists()


def test_the_batch_engine_gives_the_same_table(spec, full, tmp_path):
    """Every point a member of a batch of networks in this process (--batch 7: three batches
    of 7, 7 and 4 points): the local engine's table, value for value."""
    assert main(["sweep", str(spec), "--out", str(tmp_path), "--engine", "batch", "--batch", "7", "--quiet"]) == 0
    assert table(tmp_path) == table(full)


def test_the_batch_engine_resumes_an_interrupted_sweep(spec, full, tmp_path):
    """SIGINT while a batch runs: the batches that finished are kept, the one it stopped is
    absent (its members stop at their next block of steps), and a rerun runs only the rest."""
    proc = sweep_cli(spec, tmp_path, "--engine", "batch", "--batch", "4")
    deadline = time.time() + 300
    while time.time() < deadline:
        if (tmp_path / "results.csv").exists() and len(rows(tmp_path)) >= 4:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130
    kept = len(rows(tmp_path))
    assert 4 <= kept < 18 and kept % 4 == 0 and all(r["status"] == "ok" for r in rows(tmp_path))
    assert main(["sweep", str(spec), "--out", str(tmp_path), "--engine", "batch", "--quiet"]) == 0
    assert len(rows(tmp_path)) == 18
    assert table(tmp_path) == table(full)
