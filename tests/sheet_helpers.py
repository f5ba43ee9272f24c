"""Building small sheets and driving them with forced spikes, for the kernel tests.

Spikes are forced with one-step exciter pulses: a pulse of `PULSE_NA` nA moves the membrane
from rest by about R * PULSE_NA * (1 - exp(-dt / tau_m)) ~ 1000 mV in one step, far above the
10 mV threshold and beyond what inhibition or adaptation in these tests can hold back, so the
cell fires in exactly the pulsed step (provided it is not refractory).
Every test checks through the spike sink that the recorded spikes are exactly the intended ones.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from wavewarp.model.kernel_params import PhaseSettings
from wavewarp.model.sheet import Sheet
from wavewarp.model.params import ModelParameters

PULSE_NA = 5000.0
FOREVER = 1 << 30


def make_params(inputs_per_cell: int = 4, **groups: dict) -> ModelParameters:
    synapse = dict(groups.pop("synapse", {}))
    synapse.setdefault("inputs_per_cell", inputs_per_cell)
    return ModelParameters().replace(synapse=synapse, **groups)


def make_sheet(n: int, params: ModelParameters, device: str, seed: int = 1) -> Sheet:
    positions = np.stack([np.arange(n, dtype=np.float32), np.zeros(n, np.float32)], axis=1)
    return Sheet(positions, params, device, seed, 1.0)


def empty_synapses(sheet: Sheet) -> None:
    m = sheet.inputs_per_cell
    sheet.set_synapses(np.full((sheet.cell_count, m), -1, np.int32), np.zeros((sheet.cell_count, m), np.float32))


def constant_exciters(sheet: Sheet, amplitude) -> None:
    """A per-cell constant current (nA), on from step 0 for ever."""
    n = sheet.cell_count
    amp = np.broadcast_to(np.asarray(amplitude, np.float32), (n,)).copy()
    sheet.set_exciters(amp, np.zeros(n, np.int32), np.full(n, FOREVER, np.int32))


class SpikeRecorder:
    """spike_sink that keeps every (cell, step) event."""

    def __init__(self, sheet: Sheet):
        self.cells: list[np.ndarray] = []
        self.steps: list[np.ndarray] = []
        self.sheet = sheet
        sheet.spike_sink = self

    def __call__(self, cells: np.ndarray, steps: np.ndarray) -> None:
        self.cells.append(np.array(cells, np.int64))
        self.steps.append(np.array(steps, np.int64))

    def events(self) -> set[tuple[int, int]]:
        self.sheet.drain()
        if not self.cells:
            return set()
        return set(zip(np.concatenate(self.cells).tolist(), np.concatenate(self.steps).tolist()))

    def trains(self, n: int) -> list[list[int]]:
        out = [[] for _ in range(n)]
        for c, s in sorted(self.events(), key=lambda e: (e[1], e[0])):
            out[c].append(s)
        return out


def random_trains(rng: np.random.Generator, n: int, n_steps: int, rate: float, min_gap: int,
                  start: int = 1) -> list[list[int]]:
    """Spike steps per cell: Bernoulli(rate) per step, at least `min_gap` steps apart."""
    trains = []
    for _ in range(n):
        t, last = [], -(10**9)
        for s in range(start, n_steps):
            if s - last >= min_gap and rng.random() < rate:
                t.append(s)
                last = s
        trains.append(t)
    return trains


def schedule_from_trains(trains: list[list[int]]) -> dict[int, list[int]]:
    schedule: dict[int, list[int]] = {}
    for c, t in enumerate(trains):
        for s in t:
            schedule.setdefault(s, []).append(c)
    return schedule


def run_forced(sheet: Sheet, schedule: dict[int, list[int]], n_steps: int, bias=0.0,
               after_step: Callable[[int, int], None] | None = None) -> list[int]:
    """Step the sheet n_steps times from its current step; the cells of schedule[n] get a one-step
    pulse at step n; every other cell gets the constant `bias` (nA, scalar or per cell).
    `after_step(n, count)` is called after each step. Returns the spike count of every step."""
    n = sheet.cell_count
    bias = np.broadcast_to(np.asarray(bias, np.float32), (n,)).copy()
    base_on = np.zeros(n, np.int32)
    base_off = np.full(n, FOREVER, np.int32)
    sheet.set_exciters(bias, base_on, base_off)
    counts = []
    first = sheet.step_index
    for n_ in range(first, first + n_steps):
        cells = schedule.get(n_)
        if cells:
            amp, on, off = bias.copy(), base_on.copy(), base_off.copy()
            amp[cells] = PULSE_NA
            on[cells] = n_
            off[cells] = n_ + 1
            sheet.set_exciters(amp, on, off)
        count = sheet.step()
        if cells:
            sheet.set_exciters(bias, base_on, base_off)
        counts.append(count)
        if after_step is not None:
            after_step(n_, count)
    return counts


def quiet_phase(**kw) -> PhaseSettings:
    """Noise off, inhibition off, no adaptation unless asked."""
    kw.setdefault("adaptation_scale", 0.0)
    return PhaseSettings("test", **kw)
