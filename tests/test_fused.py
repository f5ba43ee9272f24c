"""The fused step loop (`run_steps`: a block of steps inside one launch, the step's three
launches as its phases) against the captured loop of three launches: the same spikes, cell for
cell and step for step, on each device."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import warp as wp

import wavewarp.model.stepper as S
from wavewarp.world.arena import Arena
from wavewarp.world.cells import place_cells
from wavewarp.phases.explore import knn_connectivity
from wavewarp.model.kernel_params import PhaseSettings
from wavewarp.params import ModelParameters
from wavewarp.planner import Planner
from wavewarp.scenario import load_scenario
from wavewarp.model.sheet import Sheet
from wavewarp.model.stepper import StopRule
from wavewarp.phases.wave import run_wave

from conftest import DEVICES

TINY = str(Path(__file__).parent / "data" / "tiny.toml")
SQUARE = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])


LOOPS = ("eager", "captured", "fused")


def plan_spikes(monkeypatch, scenario, device: str, loop: str):
    """A whole plan with every stepper it makes (the sheet's and navigation's) on one loop."""

    def choose(stepper):
        stepper.fused = loop == "fused"
        stepper.graph_mode = loop != "eager"

    monkeypatch.setattr(S, "NEW_STEPPER_HOOKS", [choose])
    planner = Planner(scenario, device=device, spikes=True)
    result = planner.run()
    st = planner.sheet.stepper  # guard: the loop asked for is the loop that ran
    assert (st.fused and st.graph_mode, st.graph_mode) == (loop == "fused", loop != "eager")
    return result, planner.spikes.arrays()


def short_exploration(name: str):
    """A built-in scenario with a short exploration, so the three loops fit in CI."""
    sc = load_scenario(name)
    p = sc.params.replace(explore={"coverage": 0.75, "max_coverage": 0.75},
                          navigate={"time_limit": 1500.0, "time_per_spacing": 0.0})
    return dataclasses.replace(sc, params=p)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", [TINY, "t-maze", "three-targets"])
def test_the_same_spikes_in_every_phase(monkeypatch, name, device):
    """Eager, captured and fused stepping give the same plan, spike for spike, in every phase."""
    sc = short_exploration(name) if name != TINY else load_scenario(name)
    (a, spikes_a), *others = (plan_spikes(monkeypatch, sc, device, loop) for loop in LOOPS)
    assert len(spikes_a["cell"]) > 1000 and set(np.unique(spikes_a["phase"])) >= {0, 1, 2}  # every phase spiked
    for b, spikes_b in others:
        for key in ("cell", "time_ms", "phase", "trial"):
            np.testing.assert_array_equal(spikes_a[key], spikes_b[key])
        np.testing.assert_array_equal(a.exploration.pre, b.exploration.pre)
        np.testing.assert_array_equal(a.svf, b.svf)
        for x, y in zip(a.trials, b.trials):
            np.testing.assert_array_equal(x.trial.trajectory, y.trial.trajectory)


def square_sheet(params, device, fused: bool):
    cells = place_cells(SQUARE, params.cells, np.random.default_rng(2))
    sheet = Sheet(cells.positions, params, device, 2, cells.spacing)
    sheet.stepper.fused = fused
    pre = knn_connectivity(SQUARE, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return cells, sheet


@pytest.mark.parametrize("device", DEVICES)
def test_a_stop_mid_block_leaves_the_later_steps_undone(device):
    """One launch of 20,000 steps whose wave ends on its own far sooner: the launch stops at the
    same step as eager stepping, which checks the stop after every step, and the state is the
    eager state bit for bit (no step ran after the stop)."""
    params = ModelParameters().replace(cells={"cell_count": 600}, wave={"noise": False})
    states = {}
    for mode in ("eager", "fused"):
        cells, sheet = square_sheet(params, device, fused=mode == "fused")
        sheet.stepper.graph_mode = mode == "fused"
        wave = run_wave(sheet, cells, np.array([[0.5, 0.5]]), params, block=20000)
        c = sheet.state.cells
        states[mode] = (sheet.step_index, int(sheet.clock.numpy()[0]), wave.first_spike_ms,
                        {k: getattr(c, k).numpy() for k in ("u", "ca", "syn_sum", "syn_trace", "stdp_trace",
                                                             "last_update", "spike_total")}, sheet.weights())
    (se, ce, fe, arrays_e, we), (sf, cf, ff, arrays_f, wf) = states["eager"], states["fused"]
    assert se == sf == ce == cf < 20000 - 1000  # the stop came mid-launch, long before its end
    np.testing.assert_array_equal(fe, ff)
    for k in arrays_e:
        np.testing.assert_array_equal(arrays_e[k], arrays_f[k], err_msg=k)
    np.testing.assert_array_equal(we, wf)


@pytest.mark.parametrize("device", DEVICES)
def test_a_step_of_3000_spikes(device):
    """Every cell of a 3000-cell sheet fires in the same step: the fused loop's phases read the
    step's count on the device like the launches do, so the burst is delivered in full."""
    params = ModelParameters().replace(cells={"cell_count": 3000}, wave={"exciter_radius": 100.0, "noise": False})
    out = {}
    for fused in (False, True):
        cells, sheet = square_sheet(params, device, fused)
        out[fused] = run_wave(sheet, cells, np.array([[0.5, 0.5]]), params), cells
    (a, cells), (b, _) = out[False], out[True]
    assert np.sum(a.first_spike_ms == np.nanmin(a.first_spike_ms)) == cells.count
    np.testing.assert_array_equal(a.first_spike_ms, b.first_spike_ms)
    np.testing.assert_array_equal(a.weights_after, b.weights_after)
    assert np.abs(a.weights_after - a.weights_before).max() > 0.01  # STDP acted on the burst


def test_blocks_of_many_threads_emulated_on_the_cpu(monkeypatch):
    """CUDA's layout of the fused loop, a block of many threads with barriers between phases,
    run on the CPU with Warp's cooperative fibers: the same wave and trials as one thread."""
    monkeypatch.setattr(wp.config, "enable_cpu_blocks", True)
    params = ModelParameters().replace(cells={"cell_count": 500}, wave={"noise": False},
                                       navigate={"time_limit": 400.0, "time_per_spacing": 0.0})
    runs = []
    for width in (1, 48):
        cells, sheet = square_sheet(params, "cpu", fused=True)
        st = sheet.stepper
        st.fused_block_dim, st.threads, st.lanes = width, width, (4 if width > 1 else 1)
        wave = run_wave(sheet, cells, np.array([[0.1, 0.1]]), params, block=333)
        assert sheet.stepper.lazy
        runs.append((wave, sheet.step_index))
    (a, sa), (b, sb) = runs
    assert a.fired_fraction == 1.0
    np.testing.assert_array_equal(a.first_spike_ms, b.first_spike_ms)
    np.testing.assert_array_equal(a.weights_after, b.weights_after)
    assert sa == sb


@pytest.mark.parametrize("device", DEVICES)
def test_steps_after_the_stop_in_an_unrolled_captured_loop_change_nothing(device):
    """A captured loop replays several steps an iteration (CUDA's unroll); those after the wave's
    stop must be no-ops in every launch, Eq. 7's decay of every weight included: the captured
    loop, unrolled 4 steps on either device, leaves the weights and spikes of eager stepping."""
    params = ModelParameters().replace(cells={"cell_count": 500}, wave={"noise": False}, stdp={"decay": -1e-4})
    out = {}
    for mode in ("eager", "captured"):
        cells, sheet = square_sheet(params, device, fused=False)
        sheet.stepper.graph_mode = mode == "captured"
        sheet.stepper.steps_per_iteration = 4
        out[mode] = run_wave(sheet, cells, np.array([[0.5, 0.5]]), params), sheet.step_index
    (eager, se), (captured, sc) = out["eager"], out["captured"]
    assert se % 4 != 0  # guard: the stop falls inside an iteration, so its later steps are replayed
    assert not np.array_equal(eager.weights_after, eager.weights_before)  # the decay acted
    assert se == sc
    np.testing.assert_array_equal(eager.first_spike_ms, captured.first_spike_ms)
    np.testing.assert_array_equal(eager.weights_after, captured.weights_after)


@pytest.mark.parametrize("device", DEVICES)
def test_the_forgetting_term_runs_after_the_synapses_of_a_step(device):
    """With Eq. 7's a != 0 the fused loop puts a barrier between the spikes' synapse work and the
    decay of every weight, as the launches are ordered: the same weights."""
    params = ModelParameters().replace(cells={"cell_count": 500}, wave={"noise": False}, stdp={"decay": -1e-4})
    out = {}
    for fused in (False, True):
        cells, sheet = square_sheet(params, device, fused)
        out[fused] = run_wave(sheet, cells, np.array([[0.5, 0.5]]), params)
    assert not np.array_equal(out[False].weights_after, out[False].weights_before)
    np.testing.assert_array_equal(out[False].weights_after, out[True].weights_after)
    np.testing.assert_array_equal(out[False].first_spike_ms, out[True].first_spike_ms)
