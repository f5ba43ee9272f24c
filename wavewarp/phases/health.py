"""Whether a wave crossed the sheet as a front should (docs/getting-started.md, "Wave health"). After each wave the
run checks three ways a front fails, each read from the wave's spikes and its front diagnostics
(wavewarp/phases/front.py), and names every one that held:

- swept: the front swept the sheet instead of crossing it. Most of the cells that fired fired
  more than once (more than SWEEP_MULTIPLE of them), or the wave was over far sooner than the
  geodesic predicts: the farthest cells it reached (the most distant FAR_QUANTILE along the
  geodesic from the targets, at least FAR_SPACINGS away) fired at a median apparent speed
  (geodesic distance over first-spike time) above SWEEP_SPEED spacings per ms, where a front
  crosses ~0.3-1;
- died: cells that a front could reach (a finite geodesic and a path along the synapses from
  the exciters) never fired: more than DEAD_FRACTION of them;
- extra sources: the noise (or crosstalk) started waves of its own, at least EXTRA_SOURCES
  groups of early spikes.

A healthy wave has none. The thresholds sit far from the healthy waves of every built-in
scenario at their own seed and two others (tests/test_health.py), and far from the failures
they name (a several-environment scenario on one environment's parameters, a synaptic gain too
low to carry the front).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .front import FrontDiagnostics
from .wave import WaveResult

SWEEP_MULTIPLE = 0.5
"""A swept sheet: more than this fraction of the cells that fired fired more than once."""
SWEEP_SPEED = 2.5
"""...or its farthest cells fired faster than this, spacings per ms (a front crosses ~0.3-1)."""
FAR_QUANTILE = 0.05
"""The farthest cells: this fraction of the reachable cells, by geodesic distance."""
FAR_SPACINGS = 10.0
"""The speed is judged only where the farthest cells lie at least this many spacings away."""
DEAD_FRACTION = 0.05
"""A dead front: more than this fraction of the reachable cells never fired."""
EXTRA_SOURCES = 1
"""Extra sources: at least this many groups of early spikes (front.py's extra_sources)."""

HEALTH_SECTION = "docs/getting-started.md, 'Wave health'"
ENVIRONMENTS_SECTION = "docs/environments.md, 'Several environments'"
"""The docs sections the messages point to (page and heading; tests/test_health.py checks both)."""

TITLES = {"swept": "the front swept the sheet", "died": "the front died",
          "extra_sources": "extra sources started their own waves"}


@dataclass(frozen=True)
class WaveProblem:
    """One way the wave failed: what was seen, with its numbers, the likely cause and the docs
    section to read."""

    kind: str
    """"swept", "died" or "extra_sources"."""
    seen: str
    cause: str
    read: str

    def line(self, scenario: str, environment: str | None = None) -> str:
        """The problem as one line that names the scenario (and the environment, of several)."""
        where = scenario if environment is None else f"{scenario}, environment '{environment}'"
        return (f"{where}: {TITLES[self.kind]}: {self.seen}; likely cause: {self.cause}; "
                f"read {self.read}")

    def as_dict(self, scenario: str, environment: str | None = None) -> dict:
        return {"kind": self.kind, "environment": environment, "seen": self.seen, "cause": self.cause,
                "read": self.read, "message": self.line(scenario, environment)}


def wave_health(wave: WaveResult, front: FrontDiagnostics, spacing: float, environments: int = 1
                ) -> tuple[WaveProblem, ...]:
    """The problems of one wave (empty: healthy); `environments`: how many the network stores,
    which changes the likely causes."""
    several = environments > 1
    problems = []
    swept = sweep_seen(wave, front, spacing)
    if swept:
        cause = ("the other environments' synapses drive the front (crosstalk): more environments than the "
                 "cells hold, or one environment's values overriding the several-environment defaults "
                 "(summary.json's parameters.defaults)" if several else
                 "synapses too strong for the sheet (synapse.weight, wave.synaptic_gain) or too much noise "
                 "(neuron.noise_std)")
        problems.append(WaveProblem("swept", swept, cause, ENVIRONMENTS_SECTION if several else HEALTH_SECTION))
    reachable = int(front.reachable.sum())
    extinct = front.extinct_cells
    if reachable and extinct > DEAD_FRACTION * reachable:
        fired = int(np.count_nonzero(wave.spike_total > 0))
        cause = ("the synapses too weak to carry the front (synapse.weight, wave.synaptic_gain), too few partners "
                 "(explore.partner_reach)" + (", or the wave's inhibition too strong (wave.inhibition_gain)"
                                             if several else ""))
        problems.append(WaveProblem("died", f"{extinct} of the {reachable} cells a front could reach never fired "
                                            f"({fired} fired, the last first spike at {wave.duration_ms:.0f} ms)",
                                    cause, HEALTH_SECTION))
    sources = front.extra_sources
    if sources is not None and sources >= EXTRA_SOURCES:
        first = (f", the first at ({front.source_xy[0][0]:.3g}, {front.source_xy[0][1]:.3g}) after "
                 f"{front.source_ms[0]:.1f} ms with {int(front.source_spikes[0])} spikes")
        cause = "noise (neuron.noise_std, neuron.injected_spike_rate)" + (
            " or the other environments' synapses" if several else "") + " firing clusters of cells ahead of the front"
        problems.append(WaveProblem("extra_sources", f"{sources} group(s) of spikes fired ahead of the front{first}",
                                    cause, HEALTH_SECTION))
    return tuple(problems)


def sweep_seen(wave: WaveResult, front: FrontDiagnostics, spacing: float) -> str:
    """What shows a swept sheet, in words and numbers ("" when nothing does)."""
    fired = wave.spike_total > 0
    count = int(fired.sum())
    if count == 0:
        return ""
    seen = []
    multiple = int(np.count_nonzero(wave.spike_total > 1))
    if multiple > SWEEP_MULTIPLE * count:
        seen.append(f"{multiple} of the {count} cells that fired fired more than once")
    speed, far = apparent_speed(wave, front, spacing)
    if speed > SWEEP_SPEED:
        seen.append(f"its farthest cells, {far:.0f} spacings along the geodesic, fired after "
                    f"{far / speed:.0f} ms ({speed:.1f} spacings per ms, where a front crosses ~0.3-1: "
                    f"at least {far / SWEEP_SPEED:.0f} ms)")
    return "; ".join(seen)


def apparent_speed(wave: WaveResult, front: FrontDiagnostics, spacing: float) -> tuple[float, float]:
    """(median geodesic distance over first-spike time of the farthest reachable cells that
    fired, spacings per ms; their median distance, spacings). (0, 0) where they lie within
    FAR_SPACINGS or none fired."""
    if front.distance is None:
        return 0.0, 0.0
    d = front.distance / spacing
    reach = front.reachable & np.isfinite(d)
    if not reach.any():
        return 0.0, 0.0
    far = reach & (d >= np.quantile(d[reach], 1.0 - FAR_QUANTILE))
    far &= np.isfinite(wave.first_spike_ms)
    if not far.any() or np.median(d[far]) < FAR_SPACINGS:
        return 0.0, 0.0
    distance = float(np.median(d[far]))
    return distance / max(float(np.median(wave.first_spike_ms[far])), 1e-9), distance
