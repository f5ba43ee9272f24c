"""Recorders: what a run shows. `NullRecorder` does nothing (tests, benchmarks); `RerunRecorder`
owns one explicit `rr.RecordingStream` and writes an .rrd file, sending spikes in bulk columns.

Timelines: `step` (sequence, global across phases) and `time` (model time). Entities:
  arena/outline, arena/cells, arena/targets, arena/starts   static
  arena/spikes          spikes as points, coloured by phase
  arena/svf             SVF arrows after the wave
  arena/agent, arena/trajectories/<k>   the agent over time and each trial's path
  rate                  population firing rate, Hz per cell, 1 ms bins
  phase                 text log of phase changes
The file is written under a temporary name and renamed when closed, so an interrupted run never
leaves a truncated recording under the final name.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

BASIN_RGB = ((76, 114, 176), (221, 132, 82), (85, 168, 104), (196, 78, 82), (129, 114, 179), (147, 120, 96))
PHASE_COLORS = {
    "explore": (120, 160, 255),
    "wave": (255, 60, 40),
    "navigate": (60, 200, 90),
}


class NullRecorder:
    """The recorder interface; every method is a no-op."""

    wants_spikes = False

    def begin(self, arena, cells, targets, starts, dt_ms: float) -> None: ...

    def phase(self, name: str, step: int) -> None: ...

    def spikes(self, cells: np.ndarray, steps: np.ndarray) -> None: ...

    def svf(self, step: int, positions: np.ndarray, vectors: np.ndarray, first_spike_ms: np.ndarray) -> None: ...

    def basins(self, step: int, positions: np.ndarray, basin: np.ndarray, pre: np.ndarray) -> None: ...

    def trial(self, index: int, first_step: int, sample_steps: int, trajectory: np.ndarray) -> None: ...

    def close(self) -> None: ...

    def abort(self) -> None: ...


class RerunRecorder(NullRecorder):
    wants_spikes = True

    def __init__(self, path: str | os.PathLike, application_id: str = "wavewarp", recording_id: str | None = None,
                 spawn: bool = False):
        import rerun as rr  # heavy; only when recording

        self._rr = rr
        self.path = Path(path)
        self._partial = self.path.with_name(self.path.name + ".partial")
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        if spawn:
            self.rec.spawn()
        self._blueprint_sent = False
        self._phase = "explore"
        self._positions = None
        self._dt = 0.2
        self._cells = 0
        self._pending_cells: list[np.ndarray] = []
        self._pending_steps: list[np.ndarray] = []
        self._pending = 0

    # ---- life cycle -------------------------------------------------------------------------
    def begin(self, arena, cells, targets, starts, dt_ms: float) -> None:
        rr = self._rr
        import rerun.blueprint as rrb

        blueprint = rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial2DView(origin="/arena", name="sheet"),
                rrb.Vertical(rrb.TimeSeriesView(origin="/rate", name="population rate"),
                             rrb.TextLogView(origin="/phase", name="phases")),
                column_shares=[3, 1],
            ),
            collapse_panels=True,
        )
        self.rec.save(str(self._partial), default_blueprint=blueprint)
        self._positions = np.asarray(cells.positions, np.float32)
        self._dt = dt_ms
        self._cells = len(self._positions)
        strips = [np.vstack([p, p[:1]]) for p in (*arena.free, *arena.obstacles)]
        self.rec.log("arena/outline", rr.LineStrips2D(strips, colors=[(200, 200, 200)], radii=0.002), static=True)
        self.rec.log("arena/cells", rr.Points2D(self._positions, colors=[(90, 90, 90)], radii=0.15 * cells.spacing), static=True)
        self.rec.log("arena/targets", rr.Points2D(np.asarray(targets), colors=[(0, 220, 255)], radii=2.5 * cells.spacing,
                                                 labels=[f"T{k}" for k in range(len(targets))]), static=True)
        self.rec.log("arena/starts", rr.Points2D(np.asarray(starts), colors=[(255, 220, 0)], radii=1.5 * cells.spacing,
                                                labels=[f"S{k}" for k in range(len(starts))]), static=True)
        self._spike_radius = 0.5 * cells.spacing

    def _at(self, step: int) -> None:
        self.rec.set_time("step", sequence=int(step))
        self.rec.set_time("time", duration=float(step) * self._dt / 1000.0)

    def phase(self, name: str, step: int) -> None:
        self._flush()
        self._phase = name
        self._at(step)
        self.rec.log("phase", self._rr.TextLog(f"{name} begins"))

    def spikes(self, cells: np.ndarray, steps: np.ndarray) -> None:
        if len(cells):
            self._pending_cells.append(np.asarray(cells))
            self._pending_steps.append(np.asarray(steps))
            self._pending += len(cells)
        if self._pending >= 50_000:
            self._flush()

    def _flush(self) -> None:
        if not self._pending:
            return
        rr = self._rr
        cells = np.concatenate(self._pending_cells)
        steps = np.concatenate(self._pending_steps)
        self._pending_cells, self._pending_steps, self._pending = [], [], 0
        order = np.argsort(steps, kind="stable")
        cells, steps = cells[order], steps[order]
        unique, counts = np.unique(steps, return_counts=True)
        color = PHASE_COLORS.get(self._phase, (255, 255, 255))
        self.rec.send_columns(
            "arena/spikes",
            indexes=[rr.TimeColumn("step", sequence=unique), rr.TimeColumn("time", duration=unique * self._dt / 1000.0)],
            columns=rr.Points2D.columns(
                positions=self._positions[cells],
                colors=np.tile(np.array(color, np.uint8), (len(cells), 1)),
                radii=np.full(len(cells), self._spike_radius, np.float32),
            ).partition(counts),
        )
        bin_steps = max(1, int(round(1.0 / self._dt)))
        bins = steps // bin_steps
        ub, bc = np.unique(bins, return_counts=True)
        rate = bc / (self._cells * bin_steps * self._dt / 1000.0)
        self.rec.send_columns(
            "rate",
            indexes=[rr.TimeColumn("step", sequence=ub * bin_steps), rr.TimeColumn("time", duration=ub * bin_steps * self._dt / 1000.0)],
            columns=rr.Scalars.columns(scalars=rate),
        )

    def svf(self, step: int, positions: np.ndarray, vectors: np.ndarray, first_spike_ms: np.ndarray) -> None:
        self._flush()
        self._at(step)
        self.rec.log("arena/svf", self._rr.Arrows2D(origins=positions, vectors=vectors, colors=[(255, 160, 0)]))

    def basins(self, step: int, positions: np.ndarray, basin: np.ndarray, pre: np.ndarray) -> None:
        """Cells coloured by basin, and the boundary: cells with an input from another basin."""
        if basin.max(initial=-1) < 1:
            return  # one target: nothing to tell apart
        self._flush()
        self._at(step)
        palette = np.array(BASIN_RGB, np.uint8)
        colors = np.where(basin[:, None] >= 0, palette[np.maximum(basin, 0) % len(palette)], 0).astype(np.uint8)
        self.rec.log("arena/basins", self._rr.Points2D(positions, colors=colors, radii=0.3 * self._spike_radius * 2))
        src = np.where(pre >= 0, basin[np.maximum(pre, 0)], basin[:, None])
        boundary = np.any((src != basin[:, None]) & (pre >= 0), axis=1) & (basin >= 0)
        self.rec.log("arena/basin_boundaries", self._rr.Points2D(positions[boundary], colors=[(20, 20, 20)],
                                                                radii=0.6 * self._spike_radius))

    def trial(self, index: int, first_step: int, sample_steps: int, trajectory: np.ndarray) -> None:
        rr = self._rr
        self._flush()
        traj = np.asarray(trajectory, np.float32)
        steps = first_step + np.arange(len(traj)) * sample_steps
        self.rec.send_columns(
            "arena/agent",
            indexes=[rr.TimeColumn("step", sequence=steps), rr.TimeColumn("time", duration=steps * self._dt / 1000.0)],
            columns=rr.Points2D.columns(positions=traj, colors=np.tile(np.array([255, 255, 255], np.uint8), (len(traj), 1))),
        )
        self._at(int(steps[-1]))
        self.rec.log(f"arena/trajectories/{index}", rr.LineStrips2D([traj], colors=[(255, 255, 255)], radii=0.003))

    def close(self) -> None:
        self._flush()
        self.rec.flush()
        self.rec.disconnect()
        os.replace(self._partial, self.path)

    def abort(self) -> None:
        """Close the stream and drop the partial file."""
        try:
            self.rec.disconnect()
        finally:
            self._partial.unlink(missing_ok=True)
