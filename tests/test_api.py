"""The Python API: build once, plan many times; plans do not depend on their order, and a saved
network plans exactly as the original."""

import json
from pathlib import Path

import numpy as np
import pytest

import wavewarp
from docs_blocks import block
from wavewarp.api import NetworkMismatch
from wavewarp.cli import main
from wavewarp.world.scenario import load_scenario

TINY = Path(__file__).parent / "data" / "tiny.toml"
OTHER = dict(targets=[[0.9, 0.15]], starts=[[0.15, 0.7], [0.5, 0.15]])


def same(a, b):
    assert a.outcomes == b.outcomes and a.reached_targets == b.reached_targets
    for x, y in zip(a.trajectories, b.trajectories):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.svf, b.svf)
    np.testing.assert_array_equal(a.first_spike_ms, b.first_spike_ms)


@pytest.fixture(scope="module")
def net():
    return wavewarp.build(TINY)


def test_plans_do_not_depend_on_their_order(net):
    first, other, again = net.plan(), net.plan(**OTHER), net.plan()
    same(first, again)
    other_first = wavewarp.build(TINY).plan(**OTHER)  # the other plan on a fresh network
    same(other, other_first)
    assert first.outcomes == ["reached"] and other.outcomes == ["reached", "reached"]
    assert first.reached_targets == [0] and not np.array_equal(first.svf, other.svf)  # guard: plans differ


def test_save_load_plan_equals_the_original(net, tmp_path):
    net.save(tmp_path / "net.npz")
    loaded = wavewarp.load(tmp_path / "net.npz")
    np.testing.assert_array_equal(loaded.positions, net.positions)
    np.testing.assert_array_equal(loaded.synapses, net.synapses)
    same(loaded.plan(**OTHER), net.plan(**OTHER))


def test_load_refuses_a_scenario_of_another_arena(net, tmp_path):
    net.save(tmp_path / "net.npz")
    with pytest.raises(NetworkMismatch, match="arena"):
        wavewarp.load(tmp_path / "net.npz", scenario=load_scenario("t-maze"))


def test_plan_refuses_points_outside_free_space(net):
    with pytest.raises(ValueError, match="free space"):  # within the arena's bounds, off its L
        net.plan(targets=[[0.9, 0.7]])
    with pytest.raises(ValueError, match="outside the arena"):  # beyond its bounds
        net.plan(targets=[[0.9, 0.9]])


def test_cli_explore_then_run_on_the_network(tmp_path):
    assert main(["explore", str(TINY), "--out", str(tmp_path / "net.npz"), "--quiet"]) == 0
    assert main(["run", str(TINY), "--network", str(tmp_path / "net.npz"), "--out", str(tmp_path / "a"),
                 "--no-record", "--quiet"]) == 0
    assert main(["run", str(TINY), "--out", str(tmp_path / "b"), "--no-record", "--quiet"]) == 0
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    assert a["trials"] == b["trials"]
    assert main(["run", "t-maze", "--network", str(tmp_path / "net.npz"), "--out", str(tmp_path / "c"),
                 "--no-record", "--quiet"]) == 2


def test_the_readme_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(block("api-example"), "README example", "exec"), scope)
    assert scope["plan"].outcomes == ["reached"]


def test_spike_export_holds_every_spike(tmp_path):
    assert main(["run", str(TINY), "--out", str(tmp_path), "--no-record", "--quiet"]) == 0  # written by default
    s = np.load(tmp_path / "spikes.npz")
    summary = json.loads((tmp_path / "summary.json").read_text())
    names = list(s["phase_names"])
    phase = s["phase"]
    assert np.all(np.diff(s["time_ms"]) >= 0)  # in simulation order
    assert np.sum(phase == names.index("explore")) == summary["exploration"]["spike_count"]
    wave = phase == names.index("wave")
    np.testing.assert_array_equal(np.bincount(s["cell"][wave], minlength=summary["cell_count"]),
                                  np.load(tmp_path / "svf.npz")["spike_count"])
    nav = phase == names.index("navigate")
    for k, trial in enumerate(summary["trials"]):
        assert np.sum(s["trial"][nav] == k) == trial["spike_count"] > 0
    assert np.all(s["trial"][~nav] == -1)
    # the population rate: every spike in its bin, per cell and second
    width = float(s["rate_bin_ms"])
    assert s["rate_hz"].sum() * summary["cell_count"] * width / 1000.0 == pytest.approx(len(s["cell"]))
    k = int(s["time_ms"][len(s["time_ms"]) // 2] // width)
    in_bin = np.sum((s["time_ms"] >= s["rate_t_ms"][k]) & (s["time_ms"] < s["rate_t_ms"][k] + width))
    assert s["rate_hz"][k] == pytest.approx(in_bin / (summary["cell_count"] * width / 1000.0))


def test_spike_export_can_be_turned_off(tmp_path):
    assert main(["run", str(TINY), "--out", str(tmp_path), "--no-record", "--quiet",
                 "--record", "spikes_npz=false"]) == 0
    assert (tmp_path / "summary.json").is_file() and not (tmp_path / "spikes.npz").exists()


def test_a_plan_can_keep_its_spikes(net):
    plan = net.plan(spikes=True)
    wave = plan.spikes["phase"] == 1
    assert np.array_equal(np.bincount(plan.spikes["cell"][wave], minlength=len(plan.svf)),
                          plan.result.wave.spike_total)
    assert net.plan().spikes is None
    monitor = plan.spike_monitor
    assert monitor.num_spikes == len(plan.spikes["cell"])
    np.testing.assert_array_equal(monitor.count, np.bincount(plan.spikes["cell"], minlength=len(plan.svf)))
    trains = monitor.spike_trains(phase="wave")
    fired = np.flatnonzero(plan.result.wave.spike_total)
    assert sorted(trains) == fired.tolist()
    c = int(fired[0])
    assert np.all(np.diff(trains[c]) > 0) and len(trains[c]) == plan.result.wave.spike_total[c]
