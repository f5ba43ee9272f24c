"""`wavewarp bench` as a harness: the JSON it writes has the contract's keys and consistent
values. No timing is asserted (timings belong in benchmarks/RESULTS.md)."""

import importlib.util
import json

import pytest

from wavewarp.cli import main

KEYS = {"device", "cells", "synapses", "steps", "fired_fraction", "wave_s", "us_per_step", "navigate_s",
        "build_s", "brian2_cpp_wave_s", "brian2_cython_wave_s", "dijkstra_s", "synaptic_events_per_s",
        "peak_host_mb", "peak_device_mb"}
AGREEMENT = {"brian2_same_first_spike_fraction", "brian2_identical_first_spike_fraction",
             "brian2_corrected_identical_first_spike_fraction", "brian2_every_cell_once", "brian2_dw_correlation",
             "brian2_svf_angle_median_deg"}


def _bench(tmp_path, *extra, sizes="256,400"):
    out = tmp_path / "bench.json"
    assert main(["bench", "--sizes", sizes, "--json", str(out), *extra]) == 0
    return json.loads(out.read_text())


def _check_rows(rows, count=2):
    assert [r["cells"] for r in rows] == sorted(r["cells"] for r in rows) and len(rows) == count
    for r in rows:
        assert KEYS | AGREEMENT <= set(r)
        assert r["device"] == "cpu"
        assert r["steps"] > 0 and r["fired_fraction"] == 1.0  # the corner wave crossed the sheet
        assert r["us_per_step"] == pytest.approx(1e6 * r["wave_s"] / r["steps"])
        assert r["synapses"] > 20 * r["cells"]
        assert r["navigate_s"] > 0 and r["build_s"] > 0
        work = r["work_per_step"]  # kernels/work.py's counters, means over the wave's steps
        assert set(work) == {"cells_integrated", "synapses_visited", "atomics", "bytes_moved"}
        assert 0 < work["cells_integrated"] <= r["cells"]
        # every spike's synapses are visited at least once: a wave fires each cell once
        assert work["synapses_visited"] >= r["synapses"] / r["steps"]
        assert work["atomics"] > 0 and work["bytes_moved"] > 24 * work["cells_integrated"]


def test_bench_json_without_baselines(tmp_path):
    data = _bench(tmp_path)
    _check_rows(data["results"])
    for r in data["results"]:
        assert r["brian2_cpp_wave_s"] is None and r["brian2_cython_wave_s"] is None and r["dijkstra_s"] is None
        assert all(r[k] is None for k in AGREEMENT)
    assert isinstance(data["wave_exponent"], float)


@pytest.mark.skipif(importlib.util.find_spec("brian2") is None,
                    reason="Brian2 is not installed (the test extra brings it: pip install '.[test]' -c constraints.txt)")
def test_bench_json_with_baselines(tmp_path):
    """One size (each Brian2 C++ build takes seconds): the timings, and the agreement of Brian2's
    C++ wave with wavewarp's (tests/test_brian2_agreement.py checks it at length)."""
    data = _bench(tmp_path, "--baselines", sizes="256")
    _check_rows(data["results"], count=1)
    for r in data["results"]:
        assert r["brian2_cpp_wave_s"] > 0 and r["brian2_cython_wave_s"] > 0 and r["dijkstra_s"] > 0
        assert r["brian2_cpp_compile_s"] > 0
        assert r["brian2_same_first_spike_fraction"] >= 0.995
        assert r["brian2_corrected_identical_first_spike_fraction"] >= 0.999
        assert r["brian2_every_cell_once"] is True
        assert r["brian2_dw_correlation"] >= 0.999 and r["brian2_svf_angle_median_deg"] <= 1.0


def test_bench_refuses_bad_sizes(capsys):
    assert main(["bench", "--sizes", "10,abc"]) == 2
    assert "--sizes" in capsys.readouterr().err


def test_bench_set_changes_the_model_it_times(tmp_path):
    """--set reaches the benched wave: a wave with twice Eq. 3's gain crosses the sheet in fewer
    steps, and the JSON says what was changed."""
    plain = _bench(tmp_path, "--no-nav")
    same = _bench(tmp_path, "--no-nav", "--set", "wave.synaptic_gain=1")  # the bench's own wave settings kept
    strong = _bench(tmp_path, "--no-nav", "--set", "wave.synaptic_gain=2", "--set", "wave.adaptation_scale=2.5")
    assert plain["overrides"] == {}
    assert strong["overrides"] == {"wave": {"synaptic_gain": 2, "adaptation_scale": 2.5}}
    assert len(plain["results"]) == len(same["results"]) == len(strong["results"]) == 2
    for a, a1, b in zip(plain["results"], same["results"], strong["results"]):
        assert a["cells"] == a1["cells"] == b["cells"] and b["fired_fraction"] == 1.0
        assert a1["steps"] == a["steps"]
        assert b["steps"] < 0.8 * a["steps"]


@pytest.mark.parametrize("item, named", [
    ("wave.synaptic_gain=-1", "wave.synaptic_gain"),
    ("wave.no_such_field=1", "wave.no_such_field"),
    ("nosuch.field=1", "nosuch"),
    ("cells.cell_count=500", "--sizes"),
    ("wave.noise", "GROUP.FIELD=VALUE"),
    ("wave.synaptic_gain=", "no value"),
    ("wave.synaptic_gain=0", "wave.synaptic_gain"),
    ("explore.coverage=2", "does not explore"),
    ("stdp.amplitude_causal=0.1", "amplitude_causal"),  # A_ji > A_ij, checked across fields
])
def test_bench_refuses_bad_set_before_running(tmp_path, capsys, item, named):
    out = tmp_path / "bench.json"
    assert main(["bench", "--sizes", "256", "--json", str(out), "--set", item]) == 2
    assert named in capsys.readouterr().err
    assert not out.exists()


def test_bench_refuses_set_with_baselines(capsys):
    assert main(["bench", "--sizes", "256", "--baselines", "--set", "wave.synaptic_gain=2"]) == 2
    assert "--baselines" in capsys.readouterr().err
