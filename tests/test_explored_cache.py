"""The explored cache (wavewarp/explored_cache.py): a run that takes its exploration from the cache
writes what a run that explores writes; the key follows the code and the parameters; one key is
explored once by processes that ask at the same time."""

import dataclasses
import json
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import wavewarp.explored_cache as EC
from wavewarp.cli import main
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

TINY = Path(__file__).parent / "data" / "tiny.toml"
TIMINGS = {"phase_seconds", "wall_seconds", "timings", "seconds", "versions"}


def run_tiny(out: Path, *flags: str) -> Path:
    assert main(["run", str(TINY), "--out", str(out), "--quiet", *flags]) == 0
    return out


def without_timings(x):
    """summary.json with its wall-clock entries left out (a cache hit is faster, and says so)."""
    if isinstance(x, dict):
        return {k: without_timings(v) for k, v in x.items() if k not in TIMINGS and not k.endswith("_seconds")}
    if isinstance(x, list):
        return [without_timings(v) for v in x]
    return x


def same_npz(a: Path, b: Path) -> None:
    with np.load(a) as x, np.load(b) as y:
        assert sorted(x.files) == sorted(y.files)
        for k in x.files:
            np.testing.assert_array_equal(x[k], y[k], err_msg=f"{a.name}: {k}")


def test_a_run_from_the_cache_writes_what_a_run_that_explores_writes(tmp_path, monkeypatch):
    monkeypatch.delenv(EC.ENV_VAR, raising=False)
    fresh = run_tiny(tmp_path / "fresh", "--no-record")
    monkeypatch.setenv(EC.ENV_VAR, str(tmp_path / "cache"))
    kept = run_tiny(tmp_path / "kept", "--no-record")  # explores, and keeps the entry
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 1
    def no_exploring(*args, **kw):
        raise AssertionError("explored although the cache holds the network")

    monkeypatch.setattr(Planner, "_explore_now", no_exploring)
    taken = run_tiny(tmp_path / "taken", "--no-record")  # takes it
    summaries = {d.name: json.loads((d / "summary.json").read_text()) for d in (fresh, kept, taken)}
    for run in (kept, taken):
        for name in ("spikes.npz", "svf.npz", "network.npz"):
            same_npz(fresh / name, run / name)
        assert without_timings(summaries[run.name]) == without_timings(summaries["fresh"])
    with np.load(taken / "spikes.npz") as z:
        assert np.any(z["phase"] == 0)  # the exploration's spikes reached the spike sinks, from the entry


def test_a_recording_from_the_cache_holds_the_exploration(tmp_path, monkeypatch):
    monkeypatch.setenv(EC.ENV_VAR, str(tmp_path / "cache"))
    kept, taken = (run_tiny(tmp_path / d) for d in ("kept", "taken"))
    from rerun.chunk import RrdReader

    def spike_rows(path: Path) -> int:
        """Spikes logged in the recording (one point each)."""
        total = 0
        for chunk in RrdReader(str(path / "recording.rrd")).stream().collect().stream():
            if chunk.entity_path == "/arena/spikes":
                batch = chunk.to_record_batch()
                column = batch.column("Points2D:positions")
                total += sum(len(row) for row in column.to_pylist() if row is not None)
        return total

    assert spike_rows(taken) == spike_rows(kept) > 0


def copy_of_the_code(tmp_path: Path) -> tuple[Path, ...]:
    """The key's code, copied: each root under its own name (wavewarp/, and kernels/ in a checkout)."""
    roots = []
    for k, root in enumerate(EC.source_roots()):
        dest = tmp_path / str(k) / root.name
        shutil.copytree(root, dest, ignore=shutil.ignore_patterns("__pycache__"))
        roots.append(dest)
    return tuple(roots)


def file_in(roots: tuple[Path, ...], relative: str) -> Path:
    """`relative` (from the package: kernels/neuron.py, model/stepper.py) in the copied roots."""
    first, rest = relative.split("/", 1)
    candidates = [r / relative for r in roots if r.name == "wavewarp"]
    candidates += [r / rest for r in roots if r.name == first]
    return next(p for p in candidates if p.exists())


@pytest.mark.parametrize("edited", ["kernels/neuron.py", "model/stepper.py", "phases/explore.py"])
def test_a_change_to_the_kernels_or_the_model_is_another_key(tmp_path, edited):
    roots = copy_of_the_code(tmp_path)
    before = EC.code_version(roots)
    assert before == EC.code_version(EC.source_roots())  # the copy is the code the key is made of
    path = file_in(roots, edited)
    path.write_text(path.read_text() + "\n# an edit\n")
    assert EC.code_version(roots) != before
    planner = Planner(load_scenario(str(TINY)))
    assert EC.exploration_key(planner, code=EC.code_version(roots)) != EC.exploration_key(planner, code=before)


def test_two_parameter_sets_are_two_entries_and_the_waves_parameters_are_not_part_of_the_key(tmp_path, monkeypatch):
    monkeypatch.setenv(EC.ENV_VAR, str(tmp_path / "cache"))
    sc = load_scenario(str(TINY))
    other_exploration = sc.params.replace(explore={"coverage": sc.params.explore.coverage * 1.5})
    other_wave = sc.params.replace(wave={"synaptic_gain": sc.params.wave.synaptic_gain * 1.1})
    planners = [Planner(dataclasses.replace(sc, params=p)) for p in (sc.params, other_exploration, other_wave)]
    keys = [EC.exploration_key(p) for p in planners]
    assert keys[0] != keys[1] and keys[0] == keys[2]
    assert EC.exploration_key(Planner(sc, seed=sc.seed + 1)) != keys[0]
    for p in planners:
        p.explore()
    assert sorted(f.stem for f in (tmp_path / "cache").glob("*.npz")) == sorted({keys[0], keys[1]})


def test_a_key_is_explored_by_one_process_while_the_others_wait(tmp_path):
    cache = EC.ExploredCache(tmp_path)
    script = ("import sys, time; from wavewarp.explored_cache import ExploredCache\n"
              "with ExploredCache(sys.argv[1]).lock('k') as held: print('got', held, time.time(), flush=True)\n")
    with cache.lock("k"):
        other = subprocess.Popen([sys.executable, "-c", script, str(tmp_path)], stdout=subprocess.PIPE, text=True)
        time.sleep(1.5)
        assert other.poll() is None  # held here: the other process waits
        released = time.time()
    out, _ = other.communicate(timeout=60)
    word, held, at = out.split()
    assert (word, held) == ("got", "True") and float(at) >= released


def test_a_second_thread_of_the_process_is_told_to_explore_without_the_cache(tmp_path):
    """Threads do not wait for each other (the members of a batch share their launches, so a
    waiting member would hold up the one exploring): the second is told the key is busy."""
    cache = EC.ExploredCache(tmp_path)
    seen = []
    with cache.lock("k") as first:
        other = threading.Thread(target=lambda: seen.append(cache.lock("k").__enter__()))
        other.start()
        other.join(timeout=5)
        assert not other.is_alive() and first is True and seen == [False]
    with cache.lock("k") as again:
        assert again is True  # released with the first
