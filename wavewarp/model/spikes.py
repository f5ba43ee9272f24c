"""Every spike of a run, as a spike monitor gives them (Brian2's SpikeMonitor, NEST's
spike_recorder): cell index, time, phase and trial. `wavewarp run` writes them to `spikes.npz`
unless `--record spikes_npz=false`."""

from __future__ import annotations

import numpy as np

PHASE_NAMES = ("explore", "wave", "navigate")


class SpikeCollector:
    """A spike sink that keeps (cell, step, phase, trial) of every spike it is handed."""

    wants_trials = True

    def __init__(self, dt_ms: float):
        self.dt_ms = dt_ms
        self.phase = "explore"
        self._parts: list[tuple[np.ndarray, np.ndarray, int, np.ndarray | None]] = []

    def __call__(self, cells: np.ndarray, steps: np.ndarray, trials: np.ndarray | None = None) -> None:
        if len(cells):
            self._parts.append((np.asarray(cells, np.int32), np.asarray(steps, np.int64),
                                PHASE_NAMES.index(self.phase), None if trials is None else np.asarray(trials, np.int32)))

    def cells_and_steps(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell and step of every spike, in the order they were simulated."""
        cells = [p[0] for p in self._parts]
        steps = [p[1] for p in self._parts]
        return (np.concatenate(cells) if cells else np.zeros(0, np.int32),
                np.concatenate(steps) if steps else np.zeros(0, np.int64))

    def arrays(self) -> dict[str, np.ndarray]:
        """`cell`, `time_ms` (model time since the run began), `phase` (index into
        `phase_names`) and `trial` (the start's index while navigating, -1 otherwise), in the
        order the spikes were simulated."""
        cells = [p[0] for p in self._parts]
        steps = [p[1] for p in self._parts]
        phases = [np.full(len(p[0]), p[2], np.int8) for p in self._parts]
        trials = [p[3] if p[3] is not None else np.full(len(p[0]), -1, np.int32) for p in self._parts]

        def cat(a, dtype):
            return np.concatenate(a).astype(dtype) if a else np.zeros(0, dtype)
        return {"cell": cat(cells, np.int32), "time_ms": cat(steps, np.float64) * self.dt_ms,
                "phase": cat(phases, np.int8), "trial": cat(trials, np.int32), "phase_names": np.array(PHASE_NAMES)}


def binned_spikes(time_ms: np.ndarray, bin_ms: float, end_ms: float) -> tuple[np.ndarray, np.ndarray]:
    """(bin edges in ms, spikes per bin): bins of `bin_ms` from 0 through `end_ms`, at least one."""
    edges = np.arange(0.0, end_ms + bin_ms, bin_ms)
    if len(edges) < 2:
        edges = np.array([0.0, bin_ms])
    return edges, np.histogram(time_ms, bins=edges)[0]


def population_rate(time_ms: np.ndarray, cell_count: int, bin_ms: float, end_ms: float | None = None):
    """(bin start times in ms, mean rate per cell in Hz): every spike of every trial counted in
    its bin of `bin_ms` from 0, divided by the cells and the bin's length."""
    end = float(time_ms.max()) if end_ms is None and len(time_ms) else float(end_ms or 0.0)
    edges, counts = binned_spikes(time_ms, bin_ms, end)
    return edges[:-1], counts / (max(1, cell_count) * bin_ms / 1000.0)


class SpikeMonitor:
    """Every spike of a plan, read like Brian2's SpikeMonitor: `i` (cell), `t` (ms), plus the
    `phase` name and `trial` (the start's index while navigating, -1 otherwise) of each."""

    def __init__(self, arrays: dict[str, np.ndarray], cell_count: int):
        self.i = arrays["cell"]
        self.t = arrays["time_ms"]
        names = arrays["phase_names"]
        self.phase = np.asarray(names)[arrays["phase"]] if len(arrays["phase"]) else np.zeros(0, str)
        self.trial = arrays["trial"]
        self.cell_count = cell_count

    @property
    def num_spikes(self) -> int:
        return len(self.i)

    @property
    def count(self) -> np.ndarray:
        """[N] spikes of each cell."""
        return np.bincount(self.i, minlength=self.cell_count)

    def spike_trains(self, phase: str | None = None) -> dict[int, np.ndarray]:
        """Cell -> its sorted spike times, ms (only `phase`'s spikes if given)."""
        keep = np.ones(len(self.i), bool) if phase is None else self.phase == phase
        i, t = self.i[keep], self.t[keep]
        order = np.lexsort((t, i))
        i, t = i[order], t[order]
        cells, first = np.unique(i, return_index=True)
        return dict(zip(cells.tolist(), np.split(t, first[1:])))

    def rate(self, bin_ms: float = 1.0, phase: str | None = None):
        """Population rate: (bin start, mean rate per cell in Hz)."""
        t = self.t if phase is None else self.t[self.phase == phase]
        return population_rate(t, self.cell_count, bin_ms)


class SpikeFanout:
    """Hands each batch of spikes to several sinks (the recorder, a collector)."""

    def __init__(self, *sinks):
        self.sinks = [s for s in sinks if s is not None]
        self.wants_trials = any(getattr(s, "wants_trials", False) for s in self.sinks)

    def __call__(self, cells, steps, trials=None) -> None:
        for s in self.sinks:
            if getattr(s, "wants_trials", False):
                s(cells, steps, trials)
            else:
                s(cells, steps)
