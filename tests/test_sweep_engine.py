"""The sweep's loose ends: Ray joins a cluster only when asked (a stale session folder of an old
`ray start` does not capture the sweep), a failed point has one row however often it is tried,
and results.parquet is written whole through the project's atomic writer. The Ray logic is
tested without Ray: a fake module stands in for it."""

import csv
import importlib.util
import sys
import types
from pathlib import Path

import pytest

from wavewarp.cli import main
from wavewarp.sweep_ray import SESSION_FILE, ray_target, session_file


DATA = Path(__file__).parent / "data"


def stale_session(tmp_path: Path, address: str = "10.0.0.9:6379") -> dict:
    """A Ray temporary folder whose `ray start` session is long gone, as the environment that
    points Ray at it."""
    (tmp_path / "ray").mkdir()
    (tmp_path / "ray" / SESSION_FILE).write_text(address)
    return {"RAY_TMPDIR": str(tmp_path)}


def test_a_stale_session_folder_is_named_not_joined(tmp_path):
    env = stale_session(tmp_path)
    assert session_file(env) == tmp_path / "ray" / SESSION_FILE
    t = ray_target(None, env)
    assert t.address == "local" and t.starts_local
    assert str(tmp_path / "ray" / SESSION_FILE) in t.message and "10.0.0.9:6379" in t.message
    assert "--address auto" in t.message and "starting a local Ray instance" in t.message
    plain = ray_target(None, {"RAY_TMPDIR": str(tmp_path / "empty")})
    assert plain.address == "local" and "session" not in plain.message


def test_a_cluster_is_joined_only_when_named(tmp_path):
    env = stale_session(tmp_path)
    assert ray_target("auto", env).address == "auto"
    assert ray_target("10.1.2.3:6379", env).message == "ray: joining the cluster at 10.1.2.3:6379 (--address)"
    named = ray_target(None, {**env, "RAY_ADDRESS": "10.4.5.6:6379"})
    assert named.address == "10.4.5.6:6379" and "(RAY_ADDRESS)" in named.message


class FakeRay(types.ModuleType):
    """What the sweep's engine calls of Ray, recording how it was started."""

    def __init__(self):
        super().__init__("ray")
        self.calls = []

    def is_initialized(self):
        return False

    def init(self, **kwargs):
        import os

        self.calls.append(("init", kwargs, os.environ.get("RAY_ADDRESS")))

    def remote(self, **kwargs):
        return lambda f: f

    def shutdown(self):
        self.calls.append(("shutdown",))


@pytest.mark.parametrize("address, env_address, inits, seen_env", [
    (None, None, "local", None),               # the stale session folder does not capture it
    ("10.1.2.3:6379", None, "10.1.2.3:6379", None),
    ("10.1.2.3:6379", "10.9.9.9:1", "10.1.2.3:6379", None),  # --address wins over RAY_ADDRESS
    (None, "10.9.9.9:1", "10.9.9.9:1", "10.9.9.9:1"),
])
def test_the_engine_starts_ray_on_the_address_it_decided(tmp_path, monkeypatch, address, env_address, inits,
                                                         seen_env):
    from wavewarp.sweep import RayEngine

    fake = FakeRay()
    monkeypatch.setitem(sys.modules, "ray", fake)
    monkeypatch.setenv("RAY_TMPDIR", stale_session(tmp_path)["RAY_TMPDIR"])
    if env_address:
        monkeypatch.setenv("RAY_ADDRESS", env_address)
    else:
        monkeypatch.delenv("RAY_ADDRESS", raising=False)
    said = []
    engine = RayEngine(address, "cpu", echo=said.append)
    (call,) = fake.calls
    assert call[1]["address"] == inits and call[2] == seen_env
    assert len(said) == 1 and said[0].startswith("ray: ")
    import os

    assert os.environ.get("RAY_ADDRESS") == env_address  # given back after ray.init
    engine.close()
    assert fake.calls[-1] == ("shutdown",)


def rows(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow  # three sweeps
def test_a_failed_point_has_one_row_however_often_it_is_run(tmp_path, capsys):
    spec = tmp_path / "fail.toml"
    spec.write_text(f'scenario = "{(DATA / "tiny.toml").as_posix()}"\nseeds = [1]\nmetrics = ["trials.reached:fraction"]\n'
                    '[axes]\n"synapse.a_syn" = [1.0, 1000.0]\n')
    out = tmp_path / "out"
    for retries in ("1", "0"):  # tried twice in the first sweep, again in the second
        assert main(["sweep", str(spec), "--out", str(out), "--quiet", "--retries", retries]) == 0
        r = rows(out)
        assert sorted(x["synapse.a_syn"] for x in r) == ["1.0", "1000.0"], r
        assert {x["synapse.a_syn"]: x["status"] for x in r} == {"1.0": "ok", "1000.0": "failed"}
    assert main(["sweep", str(spec), "--out", str(out), "--retries", "0"]) == 0
    assert "1 points ok, 1 failed" in capsys.readouterr().out  # the summary counts the table's rows
    assert len(rows(out)) == 2


def test_a_table_of_an_earlier_version_with_a_point_twice_keeps_its_last_row(tmp_path):
    from wavewarp.sweep import Table, columns
    from wavewarp.sweep_spec import load_spec

    spec_file = tmp_path / "s.toml"
    spec_file.write_text(f'scenario = "{(DATA / "tiny.toml").as_posix()}"\nseeds = [1]\n'
                         'metrics = ["wave.fired_fraction"]\n[axes]\n"synapse.a_syn" = [1.0]\n')
    spec = load_spec(spec_file)
    head = ",".join(columns(spec))
    (tmp_path / "results.csv").write_text(f"{head}\n1.0,1,,failed,first,1.0,cpu,x\n1.0,1,,failed,second,1.0,cpu,x\n")
    table = Table(tmp_path / "results.csv", spec)
    assert [r["error"] for r in table.rows] == ["second"]
    assert [r["error"] for r in rows(tmp_path)] == ["second"]


@pytest.mark.skipif(importlib.util.find_spec("pyarrow") is None, reason="pyarrow is not installed")
def test_results_parquet_is_written_through_the_atomic_writer(tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    from wavewarp.outputs import atomic
    from wavewarp.sweep import write_parquet

    (tmp_path / "results.csv").write_text("navigate.drive,seed,status\n20.0,1,ok\n24.0,1,failed\n")
    (tmp_path / "results.parquet").write_bytes(b"an earlier table")
    written = []
    real = atomic.atomic_write_bytes
    monkeypatch.setattr(atomic, "atomic_write_bytes", lambda path, data: (written.append(path), real(path, data)))
    assert write_parquet(tmp_path) == tmp_path / "results.parquet"
    assert written == [tmp_path / "results.parquet"]
    table = pq.read_table(tmp_path / "results.parquet").to_pydict()
    assert table == {"navigate.drive": [20.0, 24.0], "seed": [1, 1], "status": ["ok", "failed"]}
    assert not list(tmp_path.glob("*.partial"))

    def killed(path, data):  # the writer stops mid-write: the earlier file stays whole
        Path(str(path) + ".partial").write_bytes(data[:10])
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic, "atomic_write_bytes", killed)
    with pytest.raises(KeyboardInterrupt):
        write_parquet(tmp_path)
    assert pq.read_table(tmp_path / "results.parquet").to_pydict() == table


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed (pip install '.[ray]')")
@pytest.mark.slow  # a sweep on Ray
def test_with_ray_installed_a_stale_session_folder_does_not_capture_a_sweep(tmp_path, monkeypatch):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'scenario = "{(DATA / "tiny.toml").as_posix()}"\nseeds = [1]\nmetrics = ["wave.fired_fraction"]\n'
                    '[axes]\n"navigate.drive" = [20.0]\n')
    import shutil
    import tempfile

    short = Path(tempfile.mkdtemp(prefix="rw"))  # Ray's socket paths under it must stay short
    try:
        monkeypatch.setenv("RAY_TMPDIR", stale_session(short, "127.0.0.1:1")["RAY_TMPDIR"])  # nothing listens
        monkeypatch.delenv("RAY_ADDRESS", raising=False)
        assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--engine", "ray", "--quiet"]) == 0
    finally:
        shutil.rmtree(short, ignore_errors=True)
    assert [r["status"] for r in rows(tmp_path / "out")] == ["ok"]
