"""Phase 2, the wave (d = -1, or +1 with `wave.stdp_sign = "pro"`): exciters near each target start a single-spike front; reverse
STDP along its path leaves the synaptic vector field, computed on the device (Eq. 9).

Several targets start together, or delayed by their reward difference (paper, "multiple targets
and values"): a target k starts (R_max - R_k) / (C v) later, quantised to whole steps.
With noise off the wave runs lazily (only cells with input are integrated; see stepper.py),
and it ends on the device once no cell has fired for the first time for `quiet_after`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..world.cells import PlaceCells
from ..model.kernel_params import PhaseSettings
from ..model.params import ModelParameters
from ..model.sheet import Sheet
from ..model.spikes import SpikeCollector, SpikeFanout
from ..model.stepper import StopRule
from .svf import device_svf


@dataclass
class WaveResult:
    first_spike_ms: np.ndarray
    """[N] time of each cell's first spike after the wave started, ms (NaN: never fired)."""
    spike_total: np.ndarray
    """[N] spikes of each cell during the wave."""
    weights_before: np.ndarray | None
    """[N, m] weights before the wave (None when not kept)."""
    weights_after: np.ndarray | None
    adaptation: np.ndarray
    """[N] i_Ca of each cell when the wave ended, nA (the paper's Fig. 2C-D)."""
    duration_ms: float
    """From the first exciter onset to the last cell's first spike, ms: the front's journey
    (noise spikes after it, and second spikes, do not lengthen it)."""
    source_cells: list[np.ndarray]
    """Cells driven by each target's exciter."""
    start_ms: np.ndarray
    """Onset of each target's exciter, ms after the wave began."""
    exciter_ms: float = 0.0
    """How long each exciter was on, ms."""
    svf: np.ndarray | None = None
    """[N, 2] Eq. 9 over the wave's weight change, arena units (None for a probe wave)."""
    svf_weights: np.ndarray | None = None
    """[N, 2] Eq. 9 over the full weights after the wave, the field the agent follows."""
    steps: int = 0
    """Steps simulated."""
    spike_cell: np.ndarray | None = None
    """[S] cell of every spike of the wave, in time order (None: not kept)."""
    spike_ms: np.ndarray | None = None
    """[S] its time, ms after the wave began, as `first_spike_ms`."""

    @property
    def fired_fraction(self) -> float:
        return float(np.mean(self.spike_total > 0))

    @property
    def multiple_spike_cells(self) -> int:
        return int(np.sum(self.spike_total > 1))


def wave_polarity(params: ModelParameters) -> float:
    """d of Eq. 7 in the wave: -1, the paper's reverse STDP (`wave.stdp_sign = "anti"`), or +1,
    ordinary STDP ("pro")."""
    return 1.0 if params.wave.stdp_sign == "pro" else -1.0


def exciter_cells(cells: PlaceCells, target: np.ndarray, radius: float) -> np.ndarray:
    d = np.linalg.norm(cells.positions - np.asarray(target, np.float32), axis=1)
    chosen = np.flatnonzero(d <= radius * cells.spacing)
    if len(chosen) == 0:
        chosen = np.array([int(np.argmin(d))])
    return chosen


def run_wave(
    sheet: Sheet,
    cells: PlaceCells,
    targets: np.ndarray,
    params: ModelParameters,
    start_ms: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
    plastic: bool = True,
    keep_weights: bool = True,
    block: int = 2000,
    reachable: int | None = None,
    noise_key: int = 0,
    keep_spikes: bool = False,
) -> WaveResult:
    """Send one wave. `plastic=False` (d = 0) leaves the weights alone: a probe wave.
    `keep_weights=False` copies only the SVF and the spike times to the host. `progress(done,
    total)` hears, once per block of steps, how many cells the front reached of `reachable`.
    `noise_key` picks the wave's noise stream: the same key gives the same noise, whatever ran
    before (trials of an experiment differ only in it).
    `keep_spikes` keeps every spike of the wave (for front diagnostics), beside the sheet's own
    spike sink."""
    w = params.wave
    dt = params.neuron.dt
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    start_ms = np.zeros(len(targets)) if start_ms is None else np.asarray(start_ms, dtype=float)
    sheet.reset(np.array([noise_key]))
    t0 = sheet.step_index
    amp = np.zeros(cells.count, np.float32)
    on = np.zeros(cells.count, np.int32)
    off = np.zeros(cells.count, np.int32)
    sources = []
    onset_steps = np.round(start_ms / dt).astype(int)
    exciter_steps = max(1, int(round(w.exciter_duration / dt)))
    for k, target in enumerate(targets):
        chosen = exciter_cells(cells, target, w.exciter_radius)
        sources.append(chosen)
        first = t0 + onset_steps[k]
        fresh = amp[chosen] == 0  # a cell shared by two exciters keeps the earlier one
        amp[chosen[fresh]] = w.exciter_current
        on[chosen[fresh]] = first
        off[chosen[fresh]] = first + exciter_steps
    sheet.set_exciters(amp, on, off)
    weights_before = sheet.weights() if keep_weights else None
    w_before_dev = wp.clone(sheet.synapses.w) if plastic else None
    phase = PhaseSettings(name="wave", polarity=wave_polarity(params) if plastic else 0.0, noise=w.noise, inhibition=w.inhibition,
                          synaptic_gain=w.synaptic_gain, adaptation_scale=w.adaptation_scale, lazy=w.lazy,
                          inhibition_gain=w.inhibition_gain or None, inhibition_tau=w.inhibition_tau or None)
    sheet.begin_phase(phase)
    max_steps = int(w.max_duration / dt)
    rule = StopRule(quiet_steps=int(w.quiet_after / dt), last_exciter=int(off.max()))
    tick = None
    sink = sheet.spike_sink
    kept = SpikeCollector(dt) if keep_spikes else None
    if kept is not None:
        sheet.drain()  # earlier spikes go to the sink alone
        sheet.spike_sink = SpikeFanout(sink, kept)
    if progress is not None:
        total = cells.count if reachable is None else reachable

        def tick(now: int) -> None:
            progress(int(np.count_nonzero(sheet.first_spike_step.numpy() >= 0)), total)
        sheet.observers.append(tick)
    try:
        steps = sheet.run(max_steps, block=block, rule=rule)
        if kept is not None:
            sheet.drain()
    finally:
        if tick is not None:
            sheet.observers.remove(tick)
        sheet.spike_sink = sink
    last = sheet.last_front_step()
    last_spike = last - t0 if last >= 0 else -1
    sheet.check_health()
    svf = device_svf(sheet.network, w_before_dev) if plastic else None
    svf_weights = device_svf(sheet.network, w_before_dev, mode="weights") if plastic else None
    first = sheet.first_spike_step.numpy().astype(np.float64)
    first_ms = np.where(first >= 0, (first - t0 + 1) * dt, np.nan)
    result = WaveResult(
        first_spike_ms=first_ms,
        spike_total=sheet.spike_total.numpy().copy(),
        weights_before=weights_before,
        weights_after=sheet.weights() if keep_weights else None,
        adaptation=sheet.ca.numpy().copy(),
        duration_ms=(last_spike + 1) * dt,
        source_cells=sources,
        start_ms=onset_steps * dt,
        exciter_ms=exciter_steps * dt,
        svf=svf,
        svf_weights=svf_weights,
        steps=steps,
    )
    if kept is not None:
        cell, step = kept.cells_and_steps()
        result.spike_cell = cell.astype(np.int32)
        result.spike_ms = (step.astype(np.float64) - t0 + 1) * dt
    zeros = np.zeros(cells.count)
    sheet.set_exciters(zeros, zeros, zeros)
    return result
