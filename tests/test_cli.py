"""The command line as a user meets it: outputs that follow the contract, clear errors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


def wavewarp(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "wavewarp", *args], capture_output=True, text=True,
                          cwd=cwd or Path(__file__).parent, timeout=600)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    proc = wavewarp("run", str(DATA / "tiny.toml"), "--out", str(out), "--quiet")
    return proc, out


def test_run_writes_the_output_contract(tiny_run):
    proc, out = tiny_run
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in ("name", "device", "cell_count", "synapse_count", "wave", "phase_seconds", "trials"):
        assert key in summary
    assert summary["device"] == "cpu"
    for key in ("fired_fraction", "multiple_spike_cells", "duration_ms", "never_reached"):
        assert key in summary["wave"]
    assert summary["wave"]["extra_sources"] == 0 and summary["wave"]["extinct_cells"] == 0  # a noise-free wave
    assert set(summary["phase_seconds"]) == {"explore", "wave", "navigate"}
    trial = summary["trials"][0]
    traj = np.array(trial["trajectory"])
    assert traj.shape[1] == 2
    assert trial["path_length"] == pytest.approx(np.linalg.norm(np.diff(traj, axis=0), axis=1).sum(), rel=1e-6)
    assert len(traj) >= trial["time_s"] / 0.005
    z = np.load(out / "svf.npz")
    n = summary["cell_count"]
    assert z["positions"].shape == (n, 2) and z["vectors"].shape == (n, 2) and z["first_spike_ms"].shape == (n,)
    assert z["extinct"].shape == (n,) and z["extra_sources"].shape == (0, 4)
    assert (out / "recording.rrd").stat().st_size > 0
    assert not list(out.glob("*.partial"))


def test_run_passes_the_shared_checker(tiny_run):
    proc, out = tiny_run
    checker = Path(__file__).resolve().parents[2] / "shared" / "tools" / "check_run.py"
    if not checker.exists():
        pytest.skip("shared/tools/check_run.py is not beside this checkout")
    res = subprocess.run([sys.executable, str(checker), str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout


def test_list_names_the_builtins():
    proc = wavewarp("list")
    assert proc.returncode == 0
    assert "t-maze" in proc.stdout and "two-bifurcation" in proc.stdout


@pytest.mark.parametrize(
    "text, words",
    [
        ("name = 1\n", "name: must be a string"),
        ("this is not toml", "invalid TOML"),
    ],
)
def test_bad_scenario_is_one_line_exit_2(tmp_path, text, words):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    proc = wavewarp("run", str(p), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert words in proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("item, words", [("rate_bin_ms=0", "rate_bin_ms must be positive"),
                                         ("adaptation_every_ms=2e5", "at most 100000"),
                                         ("agent_every_ms=nan", "finite"), ("spikes=maybe", "true or false")])
def test_record_options_keep_the_ranges_of_a_scenario(item, words):
    from wavewarp.cli import parse_record_options
    from wavewarp.world.record_options import RecordOptions

    assert parse_record_options(["rate_bin_ms=2", "spikes=no"], RecordOptions()) == {"rate_bin_ms": 2.0,
                                                                                      "spikes": False}
    with pytest.raises(ValueError, match=words):
        parse_record_options([item], RecordOptions())

def test_missing_scenario_and_bad_device(tmp_path):
    proc = wavewarp("run", "no-such-maze", "--out", str(tmp_path))
    assert proc.returncode == 2 and "no such file or built-in scenario" in proc.stderr
    proc = wavewarp("run", str(DATA / "tiny.toml"), "--device", "tpu", "--out", str(tmp_path))
    assert proc.returncode == 2 and "--device" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("command", [("bench", "--sizes", "64"), ("experiment", "accuracy", "t-maze")])
def test_every_command_names_a_bad_device_alike(command, tmp_path):
    proc = wavewarp(*command, "--device", "tpu", *(("--out", str(tmp_path / "x")) if "experiment" in command else ()))
    assert proc.returncode == 2 and proc.stderr.startswith("wavewarp: --device: unknown device 'tpu'"), proc.stderr
    assert not (tmp_path / "x").exists()  # nothing written


def test_progress_is_silent_when_not_a_terminal(tmp_path):
    proc = wavewarp("run", str(DATA / "tiny.toml"), "--out", str(tmp_path), "--no-record")
    assert proc.returncode == 0
    assert "\r" not in proc.stderr and "%" not in proc.stderr
    assert "1/1 trials reached a target" in proc.stdout


def test_progress_on_a_terminal_shows_the_phase_total_and_an_eta():
    import io

    from wavewarp.outputs.progress import Progress

    out = io.StringIO()
    p = Progress(enabled=True, stream=out)
    p.begin("wave", 2025, "cells")
    p.update(500, 2025, model_s="0.10")
    text = out.getvalue()
    assert "wave" in text and "500/2025" in text and "cells" in text and "model_s=0.10" in text
    assert "<" in text  # tqdm's elapsed<remaining: an ETA
    p.end("(done)")
    assert "(done)" in out.getvalue()
    quiet = io.StringIO()
    q = Progress(enabled=None, stream=quiet)  # a StringIO is not a terminal
    q.begin("wave", 10, "cells")
    q.update(1, 2, model_s="1.0")
    q.end("x")
    assert quiet.getvalue() == ""
