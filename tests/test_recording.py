"""Recordings read back: the entities exist, every spike is there, the arrows are the SVF, and
an interrupted run leaves a complete recording or none."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
ENTITIES = [
    "/arena/outline", "/arena/cells", "/arena/targets", "/arena/starts", "/arena/spikes", "/arena/first_spike",
    "/arena/adaptation", "/arena/svf", "/arena/agent", "/arena/trajectories/0", "/rate", "/phase",
]


def wavewarp(*args, **kw):
    return subprocess.run([sys.executable, "-m", "wavewarp", *args], capture_output=True, text=True,
                          cwd=Path(__file__).parent, timeout=600, **kw)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    proc = wavewarp("run", str(DATA / "tiny.toml"), "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    from rerun.chunk import RrdReader

    reader = RrdReader(str(out / "recording.rrd"))
    columns: dict[str, list] = {}
    for chunk in reader.stream().collect().stream():
        batch = chunk.to_record_batch()
        entity = chunk.entity_path
        for name in batch.schema.names:
            columns.setdefault((entity, name), []).append(batch.column(name))
    return out, columns, json.loads((out / "summary.json").read_text())


def test_entities_exist(recorded):
    _, columns, _ = recorded
    present = {entity for entity, _ in columns}
    for e in ENTITIES:
        assert e in present, e


def test_every_spike_is_logged(recorded):
    _, columns, summary = recorded
    logged = sum(sum(len(row) for row in col.to_pylist() if row is not None)
                 for col in columns[("/arena/spikes", "Points2D:positions")])
    simulated = (summary["exploration"]["spike_count"] + summary["wave"]["spike_count"]
                 + summary["wave"]["probe_spike_count"] + sum(t["spike_count"] for t in summary["trials"]))
    assert logged == simulated


def test_arrows_are_the_svf(recorded):
    out, columns, _ = recorded
    z = np.load(out / "svf.npz")
    vec = np.array(columns[("/arena/svf", "Arrows2D:vectors")][-1].to_pylist()[-1])
    org = np.array(columns[("/arena/svf", "Arrows2D:origins")][-1].to_pylist()[-1])
    np.testing.assert_allclose(vec, z["vectors"], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(org, z["positions"], rtol=1e-6, atol=1e-7)


@pytest.mark.explores  # the signal must come while it explores
def test_sigint_leaves_a_complete_recording_or_none(tmp_path):
    rerun = shutil.which("rerun", path=os.path.dirname(sys.executable)) or shutil.which("rerun")
    if rerun is None:
        pytest.skip("the rerun command is not installed")
    subprocess.run([rerun, "analytics", "disable"], capture_output=True)
    proc = subprocess.Popen([sys.executable, "-m", "wavewarp", "run", "t-maze", "--out", str(tmp_path), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=Path(__file__).parent)
    deadline = time.time() + 120
    while not (tmp_path / "recording.rrd.partial").exists() and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(2.0)  # well into the exploration
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert not list(tmp_path.glob("*.partial"))
    assert not (tmp_path / "summary.json").exists()  # an unfinished run writes no summary
    rrd = tmp_path / "recording.rrd"
    if rrd.exists():
        check = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True)
        assert check.returncode == 0, check.stdout + check.stderr


def _values(columns, entity, name):
    out = []
    for col in columns.get((entity, name), []):
        for row in col.to_pylist():
            if row is not None:
                out.extend(row if isinstance(row, list) else [row])
    return out


def test_recording_describes_itself(recorded):
    _, columns, summary = recorded
    assert _values(columns, "/__properties", "RecordingInfo:name") == [f"tiny (seed {summary['seed']}, cpu)"]
    assert _values(columns, "/__properties/scenario", "name") == ["tiny"]
    assert _values(columns, "/__properties/scenario", "seed") == [summary["seed"]]
    assert _values(columns, "/__properties/parameters.neuron", "dt") == [summary["parameters"]["neuron"]["dt"]]
    assert _values(columns, "/__properties/versions", "warp-lang") == [summary["versions"]["warp-lang"]]
    assert ("/", "AnnotationContext:context") in columns


def test_spikes_carry_their_cell_indices(recorded):
    out, columns, _ = recorded
    z = np.load(out / "svf.npz")
    cells = np.array(_values(columns, "/arena/spikes", "cell"))
    phases = np.array(_values(columns, "/arena/spikes", "Points2D:class_ids"))
    positions = np.array(_values(columns, "/arena/spikes", "Points2D:positions"))
    assert len(cells) == len(phases) == len(positions) > 0
    np.testing.assert_allclose(positions, z["positions"][cells], atol=1e-6)
    wave = phases == 1  # the annotation context's id of the wave
    np.testing.assert_array_equal(np.bincount(cells[wave], minlength=len(z["spike_count"])), z["spike_count"])
    first = np.array(_values(columns, "/arena/first_spike", "first_spike_ms"), dtype=float)
    np.testing.assert_array_equal(first, z["first_spike_ms"])


def _read(path: Path) -> dict:
    from rerun.chunk import RrdReader

    columns: dict[str, list] = {}
    for chunk in RrdReader(str(path)).stream().collect().stream():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            columns.setdefault((chunk.entity_path, name), []).append(batch.column(name))
    return columns


BUMP = [[0.5, 0.0], [0.6, 0.0], [0.6, 0.08], [0.5, 0.08]]


@pytest.mark.parametrize("case", ["rehearse", "change"])
def test_a_rehearsal_and_a_change_of_the_world_are_recorded(case, tmp_path):
    """The clump's centre over time and the rehearsed path, or the obstacle a change adds, as
    summary.json gives them (tiny.toml with kNN synapses)."""
    extra = '\n[explore]\nconnectivity = "knn"\n'
    extra += '[navigate]\nmode = "rehearse"\n' if case == "rehearse" else \
        f"[[changes]]\ntime = 200.0\npolygon = {json.dumps(BUMP)}\n"
    scenario = tmp_path / "tiny.toml"
    scenario.write_text((DATA / "tiny.toml").read_text() + extra)
    out = tmp_path / "out"
    proc = wavewarp("run", str(scenario), "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    columns = _read(out / "recording.rrd")
    if case == "rehearse":
        points = np.array(summary["trials"][0]["rehearsal"]["points"])
        clump = np.array(_values(columns, "/arena/clump", "Points2D:positions"))
        np.testing.assert_allclose(clump, points, atol=1e-6)
        (path,) = _values(columns, "/arena/rehearsals/0", "LineStrips2D:strips")
        np.testing.assert_allclose(np.array(path), points, atol=1e-6)
    else:
        (change,) = summary["changes"]
        assert change["kind"] == "add" and change["polygon"] == BUMP
        (strip,) = _values(columns, "/arena/changes", "LineStrips2D:strips")
        np.testing.assert_allclose(np.array(strip), np.vstack([BUMP, BUMP[:1]]), atol=1e-6)
