"""Work per step, read back from the kernels' counters (kernels/work.py, where the byte model is).

A `WorkTally` collects the counts of every stepper that counts into it, by phase name: a stepper
adds its device counters after each run of steps (`Stepper.count_work`). `per_step(phase)` gives
the means over the phase's steps, under the keys of a bench row's `work_per_step`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kernels import work as W

STAGE_NAMES = ("integrate", "propagate", "decay", "coactivity", "end")
"""The stages in the order of the counters' columns (kernels/work.py)."""
QUANTITY_NAMES = ("cells", "synapses", "atomics", "bytes", "events", "extra")
EVENT_NAMES = {"integrate": ("spikes", "catch_ups"), "propagate": ("spikes_read", "pushes"),
               "decay": ("weights_changed", None), "coactivity": ("window_entries", "probes"),
               "end": ("trials", None)}
"""What the EVENTS and EXTRA columns count in each stage."""
KEYS = ("cells_integrated", "synapses_visited", "atomics", "bytes_moved")
"""A bench row's `work_per_step` keys, in this order: the sums over the stages of CELLS,
SYNAPSES, ATOMICS and BYTES."""


def column(stage: str, quantity: str) -> int:
    return STAGE_NAMES.index(stage) * W.QUANTITIES + QUANTITY_NAMES.index(quantity)


def totals(counts: np.ndarray) -> dict[str, float]:
    """The four keys from one row of counters ([COLUMNS]), summed over the stages."""
    c = np.asarray(counts, np.float64).reshape(W.STAGES, W.QUANTITIES)
    return {key: float(c[:, q].sum()) for key, q in zip(KEYS, range(4))}


def by_stage(counts: np.ndarray) -> dict[str, dict[str, float]]:
    """Every nonzero counter of one row ([COLUMNS]) by stage, under its own name."""
    c = np.asarray(counts, np.float64).reshape(W.STAGES, W.QUANTITIES)
    out = {}
    for s, stage in enumerate(STAGE_NAMES):
        names = QUANTITY_NAMES[:4] + EVENT_NAMES[stage]
        row = {name: float(c[s, q]) for q, name in enumerate(names) if name is not None and c[s, q] != 0}
        if row:
            out[stage] = row
    return out


@dataclass
class WorkTally:
    """Counted work by phase name: totals over the phase's steps, and optionally each step."""

    keep_steps: bool = False
    """Also keep each step's counts (the stepper then needs a row per step of a run)."""
    counts: dict[str, np.ndarray] = field(default_factory=dict)
    """Phase name -> [COLUMNS] int64 totals."""
    steps: dict[str, int] = field(default_factory=dict)
    """Phase name -> steps counted."""
    step_counts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)
    """Phase name -> (global steps [k], their counts [k, COLUMNS]) per run, with `keep_steps`."""

    def add(self, phase: str, first_step: int, steps: int, rows: np.ndarray) -> None:
        """The counters of a run of `steps` steps from global step `first_step` ([rows, COLUMNS],
        step s in row s % rows)."""
        if steps <= 0:
            return
        total = rows.sum(axis=0)
        self.counts[phase] = self.counts.get(phase, np.zeros(W.COLUMNS, np.int64)) + total
        self.steps[phase] = self.steps.get(phase, 0) + int(steps)
        if self.keep_steps:
            if steps > rows.shape[0]:
                raise ValueError(f"{steps} steps in one run, the counters hold {rows.shape[0]}: count with more rows")
            at = np.arange(first_step, first_step + steps)
            self.step_counts.setdefault(phase, []).append((at, rows[at % rows.shape[0]].copy()))

    def phases(self) -> list[str]:
        return list(self.counts)

    def per_step(self, phase: str) -> dict[str, float]:
        """Means over the phase's steps of the four keys (a bench row's `work_per_step`)."""
        steps = max(1, self.steps.get(phase, 0))
        return {k: v / steps for k, v in totals(self.counts.get(phase, np.zeros(W.COLUMNS))).items()}

    def per_step_by_stage(self, phase: str) -> dict[str, dict[str, float]]:
        steps = max(1, self.steps.get(phase, 0))
        return {s: {k: v / steps for k, v in row.items()}
                for s, row in by_stage(self.counts.get(phase, np.zeros(W.COLUMNS))).items()}

    def every_step(self, phase: str) -> tuple[np.ndarray, np.ndarray]:
        """(global steps, counts [steps, COLUMNS]) of every counted step of the phase (`keep_steps`)."""
        runs = self.step_counts.get(phase, [])
        if not runs:
            return np.zeros(0, np.int64), np.zeros((0, W.COLUMNS), np.int64)
        return np.concatenate([r[0] for r in runs]), np.concatenate([r[1] for r in runs])

    def summary(self) -> dict[str, dict]:
        """Per phase: steps, the four means per step, and the means by stage."""
        return {ph: {"steps": self.steps[ph], "work_per_step": self.per_step(ph),
                     "by_stage": self.per_step_by_stage(ph)} for ph in self.counts}
