"""Recorders: what a run shows. `NullRecorder` does nothing (tests, benchmarks); `RerunRecorder`
owns one explicit `rr.RecordingStream` and writes an .rrd file, sending spikes in bulk columns.

Timelines: `step` (sequence, global across phases) and `time` (model time). Entities, for each
layout (a set of place-field centres; "arena" is the scenario's own, and further layouts, e.g.
the same cells in a second environment, are added with `add_layout` and get the same views; a
scenario of several environments has one layout per environment, named after it, so every
environment's activity and SVF are drawn in every environment's coordinates, Fig. 7, and each
trial's path in its own environment, Fig. 8):
  <layout>/outline, <layout>/cells, <layout>/targets, <layout>/starts   static
  <layout>/spikes        every spike: position, phase (a class id of the annotation context at
                         "/", which names and colours the phases) and `cell`, its cell index
  <layout>/first_spike   first-spike time of each cell in the wave (viridis, with the value in
                         `first_spike_ms`, shown on hover)
  <layout>/adaptation    i_Ca of each cell, sampled during the wave (Fig. 2C-D; `i_ca_nA`)
  <layout>/svf           SVF arrows after the wave (Fig. 3A-D), Eq. 9 at the layout's centres
  <layout>/basins, <layout>/basin_boundaries   with several targets (Fig. 4)
  <layout>/agent, <layout>/trajectories/<k>    the agent over time and each trial's path (in the
                         layout of the environment the trial ran in: `use_layout`)
  <layout>/changes       obstacles added since exploration, from the change that added them
  <layout>/clump, <layout>/rehearsals/<k>      rehearsing: the clump's centre over time and each
                         start's rehearsed path
  rate                   population firing rate, Hz per cell (Fig. 6)
  phase                  text log of phase changes
The recording is named after the scenario and carries properties: the scenario (name, seed,
device, source), the versions, and every parameter group.
The default blueprint opens on the activity of the last 2 ms (the paper's wavefront panels),
the SVF with basins and trajectories, the adaptation map, the rate and the phase log.
The file is written under a temporary name and renamed when closed, so an interrupted run never
leaves a truncated recording under the final name.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..world.record_options import RecordOptions

PHASES = ("explore", "wave", "navigate")
"""Class ids of the phases in the recording's annotation context (spikes carry the id)."""
PHASE_COLORS = {
    "explore": (120, 160, 255),
    "wave": (255, 60, 40),
    "navigate": (60, 200, 90),
}
BASIN_RGB = ((76, 114, 176), (221, 132, 82), (85, 168, 104), (196, 78, 82), (129, 114, 179), (147, 120, 96))


def colormap(values: np.ndarray, lo: float | None = None, hi: float | None = None) -> np.ndarray:
    """matplotlib's viridis over [lo, hi] (default: the values' range) as RGB bytes; NaN shows
    dark grey."""
    import matplotlib

    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    lo = np.nanmin(v) if lo is None and ok.any() else (lo or 0.0)
    hi = np.nanmax(v) if hi is None and ok.any() else (hi or 1.0)
    t = np.clip((np.where(ok, v, lo) - lo) / (hi - lo if hi > lo else 1.0), 0.0, 1.0)
    rgb = (matplotlib.colormaps["viridis"](t)[:, :3] * 255).round().astype(np.uint8)
    rgb[~ok] = (60, 60, 60)
    return rgb


class NullRecorder:
    """The recorder interface; every method is a no-op."""

    wants_spikes = False
    options = RecordOptions(spikes=False, adaptation_every_ms=0.0)

    def begin(self, arena, cells, targets, starts, dt_ms: float, layout: str = "arena") -> None: ...

    def describe(self, name: str, properties: dict[str, dict]) -> None: ...

    def add_layout(self, name: str, arena, positions: np.ndarray, targets=None, starts=None) -> None: ...

    def use_layout(self, name: str) -> None: ...

    def costs(self, polygons: list[np.ndarray], factors: list[float]) -> None: ...

    def phase(self, name: str, step: int) -> None: ...

    def spikes(self, cells: np.ndarray, steps: np.ndarray) -> None: ...

    def adaptation(self, step: int, ca: np.ndarray) -> None: ...

    def wave_done(self, step: int, first_spike_ms: np.ndarray) -> None: ...

    def svf(self, step: int, positions: np.ndarray, vectors: np.ndarray, by_layout: dict | None = None) -> None: ...

    def basins(self, step: int, positions: np.ndarray, basin: np.ndarray, pre: np.ndarray) -> None: ...

    def trial(self, index: int, first_step: int, sample_steps: int, trajectory: np.ndarray,
              steps: np.ndarray | None = None) -> None: ...

    def obstacles(self, step: int, polygons: list[np.ndarray]) -> None: ...

    def rehearsal(self, index: int, first_step: int, sample_steps: int, points: np.ndarray) -> None: ...

    def close(self) -> None: ...

    def abort(self) -> None: ...


class RerunRecorder(NullRecorder):
    wants_spikes = True

    def __init__(self, path: str | os.PathLike, options: RecordOptions | None = None,
                 application_id: str = "wavewarp", recording_id: str | None = None, spawn: bool = False):
        import rerun as rr  # heavy; only when recording

        self._rr = rr
        self.options = options or RecordOptions()
        self.wants_spikes = self.options.spikes
        self.path = Path(path)
        self._partial = self.path.with_name(self.path.name + ".partial")
        self._spawn = spawn
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.rec.set_log_time_enabled(False)  # model time only: the same run gives the same file
        self._phase = "explore"
        self._layouts: dict[str, tuple] = {}
        """name -> (arena, [N, 2] centres, targets or None, starts or None)."""
        self._active = "arena"
        """The layout that trials, the agent and basins are drawn in."""
        self._dt = 0.2
        self._cells = 0
        self._pending_cells: list[np.ndarray] = []
        self._pending_steps: list[np.ndarray] = []
        self._pending = 0
        self.logged_spikes = 0

    # ---- life cycle -------------------------------------------------------------------------
    def _blueprint(self):
        import rerun.blueprint as rrb

        recent = rrb.VisibleTimeRange("time", start=rrb.TimeRangeBoundary.cursor_relative(seconds=-0.002),
                                      end=rrb.TimeRangeBoundary.cursor_relative())
        views = []
        for name in self._layouts:
            static = [f"/{name}/outline", f"/{name}/costs", f"/{name}/cells", f"/{name}/targets", f"/{name}/starts",
                      f"/{name}/changes"]
            views.append(rrb.Spatial2DView(origin=f"/{name}", name=f"{name}: last 2 ms",
                                           contents=static + [f"/{name}/spikes", f"/{name}/agent", f"/{name}/clump"],
                                           time_ranges=recent))
            views.append(rrb.Spatial2DView(origin=f"/{name}", name=f"{name}: SVF, basins, trajectories",
                                           contents=[f"/{name}/outline", f"/{name}/costs", f"/{name}/changes",
                                                     f"/{name}/targets",
                                                     f"/{name}/starts", f"/{name}/basins",
                                                     f"/{name}/basin_boundaries", f"/{name}/svf",
                                                     f"/{name}/trajectories/**", f"/{name}/rehearsals/**"]))
        first = next(iter(self._layouts))
        maps = rrb.Horizontal(
            rrb.Spatial2DView(origin=f"/{first}", name="first spike (ms)",
                              contents=[f"/{first}/outline", f"/{first}/first_spike"]),
            rrb.Spatial2DView(origin=f"/{first}", name="adaptation i_Ca",
                              contents=[f"/{first}/outline", f"/{first}/adaptation"]),
        )
        return rrb.Blueprint(
            rrb.Vertical(
                rrb.Grid(*views),
                rrb.Horizontal(maps, rrb.TimeSeriesView(origin="/rate", name="population rate (Hz per cell)"),
                               rrb.TextLogView(origin="/phase", name="phases"), column_shares=[2, 2, 1]),
                row_shares=[3, 2],
            ),
            collapse_panels=True,
        )

    def begin(self, arena, cells, targets, starts, dt_ms: float, layout: str = "arena") -> None:
        """Open the file with `layout` (the first environment) and the layouts added before."""
        self._dt = dt_ms
        self._cells = cells.count
        self._spacing = cells.spacing
        self._spike_radius = 0.5 * cells.spacing
        others = self._layouts
        self._layouts = {layout: (arena, np.asarray(cells.positions, np.float32), np.asarray(targets),
                                  np.asarray(starts))}
        self._layouts.update(others)
        self._active = layout
        if self._spawn:  # a live viewer as well as the file
            self.rec.spawn(connect=False)
            self.rec.set_sinks(self._rr.FileSink(str(self._partial)), self._rr.GrpcSink(),
                               default_blueprint=self._blueprint())
        else:
            self.rec.save(str(self._partial), default_blueprint=self._blueprint())
        rr = self._rr
        self.rec.log("/", rr.AnnotationContext([rr.AnnotationInfo(id=k, label=p, color=PHASE_COLORS[p])
                                                for k, p in enumerate(PHASES)]), static=True)
        for name in self._layouts:
            self._log_static(name)

    def describe(self, name: str, properties: dict[str, dict]) -> None:
        """The recording's name and properties (scenario, seed, device, versions, parameters),
        so that a viewer can tell what it shows."""
        self.rec.send_recording_name(name)
        for key, values in properties.items():
            self.rec.send_property(key, self._rr.AnyValues(**values))

    def add_layout(self, name: str, arena, positions: np.ndarray, targets=None, starts=None) -> None:
        """Another view of the same cells: their place-field centres in another environment
        (with that environment's targets and starts, if given). Add layouts before `begin`."""
        self._layouts[name] = (arena, np.asarray(positions, np.float32),
                               None if targets is None else np.asarray(targets),
                               None if starts is None else np.asarray(starts))

    def use_layout(self, name: str) -> None:
        """Draw the next trials, the agent and basins in layout `name`."""
        self._active = name

    def costs(self, polygons: list[np.ndarray], factors: list[float]) -> None:
        """Costly regions of the arena, outlined and labelled with their factors (static)."""
        if len(polygons):
            strips = [np.vstack([p, p[:1]]) for p in polygons]
            lines = self._rr.LineStrips2D(strips, colors=[(230, 140, 40)], radii=0.15 * self._spacing,
                                          labels=[f"x{f:g}" for f in factors])
            self.rec.log("arena/costs", lines, static=True)

    def _log_static(self, name: str) -> None:
        rr = self._rr
        arena, pos, targets, starts = self._layouts[name]
        strips = arena.outline()
        self.rec.log(f"{name}/outline", rr.LineStrips2D(strips, colors=[(200, 200, 200)], radii=0.1 * self._spacing),
                     static=True)
        self.rec.log(f"{name}/cells", rr.Points2D(pos, colors=[(90, 90, 90)], radii=0.15 * self._spacing), static=True)
        if targets is not None:
            self.rec.log(f"{name}/targets", rr.Points2D(targets, colors=[(0, 220, 255)], radii=2.5 * self._spacing,
                                                        labels=[f"T{k}" for k in range(len(targets))]), static=True)
        if starts is not None:
            self.rec.log(f"{name}/starts", rr.Points2D(starts, colors=[(255, 220, 0)], radii=1.5 * self._spacing,
                                                       labels=[f"S{k}" for k in range(len(starts))]), static=True)

    def _at(self, step: int) -> None:
        self.rec.set_time("step", sequence=int(step))
        self.rec.set_time("time", duration=float(step) * self._dt / 1000.0)

    def _times(self, steps: np.ndarray) -> list:
        rr = self._rr
        return [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("time", duration=steps * self._dt / 1000.0)]

    def phase(self, name: str, step: int) -> None:
        self._flush()
        self._phase = name
        self._at(step)
        self.rec.log("phase", self._rr.TextLog(f"{name} begins at step {step}"))

    # ---- spikes -----------------------------------------------------------------------------
    def spikes(self, cells: np.ndarray, steps: np.ndarray) -> None:
        if not self.options.spikes or (self._phase == "explore" and not self.options.explore_spikes):
            return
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
        order = np.lexsort((cells, steps))
        cells, steps = cells[order], steps[order]
        unique, counts = np.unique(steps, return_counts=True)
        phase = np.full(len(cells), PHASES.index(self._phase) if self._phase in PHASES else 0, np.uint16)
        radii = np.full(len(cells), self._spike_radius, np.float32)
        for name, (_, pos, _, _) in self._layouts.items():
            self.rec.send_columns(
                f"{name}/spikes", indexes=self._times(unique),
                columns=[*rr.Points2D.columns(positions=pos[cells], class_ids=phase, radii=radii).partition(counts),
                         *rr.AnyValues.columns(cell=cells.astype(np.int64)).partition(counts)],
            )
        self.logged_spikes += len(cells)
        bin_steps = max(1, int(round(self.options.rate_bin_ms / self._dt)))
        bins, per_bin = np.unique(steps // bin_steps, return_counts=True)
        rate = per_bin / (self._cells * bin_steps * self._dt / 1000.0)
        self.rec.send_columns("rate", indexes=self._times(bins * bin_steps), columns=rr.Scalars.columns(scalars=rate))

    # ---- fields -----------------------------------------------------------------------------
    def adaptation(self, step: int, ca: np.ndarray) -> None:
        self._at(step)
        for name, (_, pos, _, _) in self._layouts.items():
            self.rec.log(f"{name}/adaptation", self._rr.Points2D(pos, colors=colormap(ca, 0.0),
                                                                 radii=0.45 * self._spacing),
                         self._rr.AnyValues(i_ca_nA=np.asarray(ca, np.float64)))

    def wave_done(self, step: int, first_spike_ms: np.ndarray) -> None:
        self._flush()
        self._at(step)
        for name, (_, pos, _, _) in self._layouts.items():
            self.rec.log(f"{name}/first_spike", self._rr.Points2D(pos, colors=colormap(first_spike_ms),
                                                                  radii=0.45 * self._spacing),
                         self._rr.AnyValues(first_spike_ms=np.asarray(first_spike_ms, np.float64)))

    def svf(self, step: int, positions: np.ndarray, vectors: np.ndarray, by_layout: dict | None = None) -> None:
        """The SVF at `positions` in the active layout; `by_layout` gives Eq. 9 of the same
        weights at other layouts' centres (Fig. 7B), else the vectors are drawn there as they are."""
        self._flush()
        self._at(step)
        rr = self._rr
        by_layout = by_layout or {}
        for name, (_, pos, _, _) in self._layouts.items():
            origins, arrows = (positions, vectors) if name == self._active else (pos, by_layout.get(name, vectors))
            self.rec.log(f"{name}/svf", rr.Arrows2D(origins=origins, vectors=arrows, colors=[(255, 140, 0)],
                                                    radii=0.08 * self._spacing))

    def basins(self, step: int, positions: np.ndarray, basin: np.ndarray, pre: np.ndarray) -> None:
        """Cells coloured by basin, and the boundary: cells with an input from another basin."""
        if basin.max(initial=-1) < 1:
            return  # one target: nothing to tell apart
        self._flush()
        self._at(step)
        palette = np.array(BASIN_RGB, np.uint8)
        colors = np.where(basin[:, None] >= 0, palette[np.maximum(basin, 0) % len(palette)], 0).astype(np.uint8)
        src = np.where(pre >= 0, basin[np.maximum(pre, 0)], basin[:, None])
        boundary = np.any((src != basin[:, None]) & (pre >= 0), axis=1) & (basin >= 0)
        self.rec.log(f"{self._active}/basins", self._rr.Points2D(positions, colors=colors, radii=0.4 * self._spacing))
        self.rec.log(f"{self._active}/basin_boundaries", self._rr.Points2D(positions[boundary], colors=[(20, 20, 20)],
                                                                          radii=0.3 * self._spacing))

    def trial(self, index: int, first_step: int, sample_steps: int, trajectory: np.ndarray,
              steps: np.ndarray | None = None) -> None:
        """One trial's agent over time and its path; `steps` gives each sample's step (default:
        every `sample_steps` from `first_step`; a trial that waited for a new wave has a gap)."""
        rr = self._rr
        self._flush()
        traj = np.asarray(trajectory, np.float32)
        every = max(1, int(round(self.options.agent_every_ms / (sample_steps * self._dt))))
        idx = np.arange(0, len(traj), every)
        steps = first_step + idx * sample_steps if steps is None else np.asarray(steps, np.int64)[idx]
        self.rec.send_columns(
            f"{self._active}/agent", indexes=self._times(steps),
            columns=rr.Points2D.columns(positions=traj[idx], colors=np.tile(np.array([255, 255, 255], np.uint8),
                                                                             (len(idx), 1)),
                                        radii=np.full(len(idx), 1.2 * self._spacing, np.float32)),
        )
        self._at(int(steps[-1]))
        self.rec.log(f"{self._active}/trajectories/{index}", rr.LineStrips2D([traj], colors=[(30, 80, 160)],
                                                                             radii=0.25 * self._spacing))

    def obstacles(self, step: int, polygons: list[np.ndarray]) -> None:
        """The obstacles added to the arena since exploration, from `step` on (a change of the
        world; an empty list clears them)."""
        self._flush()
        self._at(step)
        strips = [np.vstack([p, p[:1]]) for p in polygons]
        self.rec.log(f"{self._active}/changes", self._rr.LineStrips2D(strips, colors=[(230, 40, 40)],
                                                                      radii=0.3 * self._spacing))

    def rehearsal(self, index: int, first_step: int, sample_steps: int, points: np.ndarray) -> None:
        """A rehearsed path: the clump's centre over time and its whole path."""
        rr = self._rr
        self._flush()
        pts = np.asarray(points, np.float32)
        steps = first_step + np.arange(len(pts)) * sample_steps
        self.rec.send_columns(
            f"{self._active}/clump", indexes=self._times(steps),
            columns=rr.Points2D.columns(positions=pts, colors=np.tile(np.array([255, 0, 200], np.uint8), (len(pts), 1)),
                                        radii=np.full(len(pts), 1.5 * self._spacing, np.float32)))
        self._at(int(steps[-1]))
        self.rec.log(f"{self._active}/rehearsals/{index}", rr.LineStrips2D([pts], colors=[(200, 40, 170)],
                                                                         radii=0.25 * self._spacing))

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
