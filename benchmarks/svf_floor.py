"""How much of the SVF's angle error is the front's, and how much Eq. 9's own.

One explored network; its wave without noise gives first-spike times. Eq. 9 is then computed
from the same synapses with two sets of times put through the wave's STDP rule (one spike a
cell, Eq. 7-8 with d = -1, clipped at w_min, a pair in the same step on the causal side as in
kernels/stdp.py): the network's own times, and an ideal front whose times are the geodesic
distance at the network's mean speed. The ideal front's error is what
Eq. 9 over these partners gives at best; the difference is the front's shape. A weighting
linear in the spike-time difference (not an STDP rule: a least-squares gradient) is shown
beside, for scale.

    python benchmarks/svf_floor.py two-bifurcation [--seed S] [--set GROUP.FIELD=VALUE ...]

Prints one line per variant: the median and 90th percentile of the angle error against the
geodesic direction, over cells more than 3 spacings from the targets.
"""

from __future__ import annotations

import argparse

import numpy as np


def wave_change(times: np.ndarray, pre: np.ndarray, before: np.ndarray, params, kind: str = "stdp") -> np.ndarray:
    """[N, m] the weight change of one spike a cell at `times` (ms; NaN: silent, no change) on
    the weights `before`: Eq. 7-8 with d = -1 for "stdp", -(t_post - t_pre) for "linear"."""
    st = params.stdp
    dt = times[:, None] - times[np.maximum(pre, 0)]  # >= 0: the input fired first or in the same step
    if kind == "linear":
        dw = -dt
    else:
        depress = np.minimum(st.amplitude_causal * np.exp(-np.abs(dt) / st.tau), before - st.w_min)
        dw = np.where(dt >= 0, -depress, st.amplitude_anticausal * np.exp(-np.abs(dt) / st.tau))
    return np.where((pre >= 0) & np.isfinite(dt), dw, 0.0)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE")
    args = p.parse_args(argv)

    from wavewarp.reference.accuracy import TARGET_CLEARANCE, reference
    from wavewarp.reference.evaluation import angle_errors
    from wavewarp.experiments.accuracy import load_scenario, with_overrides
    from wavewarp.planner import Planner
    from wavewarp.world.scenario_tables import parse_set
    from wavewarp.phases.svf import synaptic_vector_field

    try:
        scenario = with_overrides(load_scenario(args.scenario), parse_set(args.set))
    except (ValueError, FileNotFoundError) as e:
        p.error(str(e))
    planner = Planner(scenario, seed=args.seed)
    ex = planner.explore()
    planner.set_parameters(planner.params.replace(wave={"noise": False}))
    wave = planner.wave()
    if wave.spike_total.max() > 1:
        p.error(f"{int(np.count_nonzero(wave.spike_total > 1))} cells fired more than once in the wave; "
                "the replay assumes one spike a cell (raise wave.adaptation_scale with wave.synaptic_gain)")
    params, cells = planner.params, planner.cells
    x, h = cells.positions.astype(np.float64), cells.spacing
    ref = reference(scenario.arena, scenario.target_positions, h)
    d = ref.nearest.at(x) / h
    scored = np.isfinite(d) & (d > TARGET_CLEARANCE) & (wave.spike_total > 0)
    t = wave.first_spike_ms.astype(np.float64)
    speed = np.polyfit(d[scored], t[scored], 1)[0]
    ideal = d * speed
    w0 = wave.weights_before.astype(np.float64)
    rows = [("network wave (its own weights)", synaptic_vector_field(x, ex.pre, wave.weights_after, wave.weights_before))]
    for label, times, kind in (("network times, STDP", t, "stdp"), ("network times, linear in dt", t, "linear"),
                               ("ideal front, STDP", ideal, "stdp"), ("ideal front, linear in dt", ideal, "linear")):
        rows.append((label, synaptic_vector_field(x, ex.pre, w0 + wave_change(times, ex.pre, w0, params, kind), w0)))
    direction = ref.nearest.direction(x)
    print(f"{args.scenario}: {cells.count} cells, {speed:.2f} ms per spacing, "
          f"{np.mean(np.bincount(ex.pre[ex.pre >= 0], minlength=cells.count)):.1f} outputs a cell")
    for label, v in rows:
        e = angle_errors(v[scored], direction[scored])
        print(f"  {label:32s} median {np.median(e):5.1f}  p90 {np.percentile(e, 90):5.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
