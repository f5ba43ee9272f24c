"""Score one parameter set on a scenario against the geodesic reference.

The open parameters in wavewarp/model/params.py were chosen with this script: it runs the three
phases and prints the wave's timing correlation, the SVF angle errors, and every trial's path
length over the geodesic, plus how the explored connectivity compares with line-of-sight kNN.

  python benchmarks/calibrate.py t-maze --set explore.drive=40 --set cells.cell_count=2000
"""

from __future__ import annotations

import argparse
import dataclasses
import ast
import time

import numpy as np

from wavewarp.reference.evaluation import expected_basins, score_path, score_wave
from wavewarp.phases.explore import knn_connectivity
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario


def overrides(pairs: list[str]) -> dict:
    out: dict[str, dict] = {}
    for item in pairs:
        key, value = item.split("=", 1)
        group, name = key.split(".", 1)
        try:
            v = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            v = value
        out.setdefault(group, {})[name] = v
    return out


def knn_agreement(pre: np.ndarray, knn: np.ndarray) -> float:
    hits = [np.isin(pre[j][pre[j] >= 0], knn[j]).sum() for j in range(len(pre))]
    return float(np.sum(hits) / max(1, (pre >= 0).sum()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--set", action="append", default=[], help="group.field=value")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--no-nav", action="store_true")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    sc = dataclasses.replace(sc, params=sc.params.replace(**overrides(args.set)))
    t0 = time.perf_counter()
    pl = Planner(sc, device=args.device, seed=args.seed)
    ex = pl.explore()
    t1 = time.perf_counter()
    m = sc.params.synapse.inputs_per_cell
    if sc.params.explore.connectivity == "spiking":
        kn = knn_connectivity(sc.arena, pl.cells, m).pre
        print(f"explore: {t1 - t0:.1f} s, {pl.cells.count} cells, {ex.spike_count} spikes, filled {np.mean(ex.pre >= 0):.3f}, "
              f"kNN agreement {knn_agreement(ex.pre, kn):.3f}")
    wave = pl.wave()
    t2 = time.perf_counter()
    targets = sc.target_positions
    head_start = (sc.rewards.max() - sc.rewards) / sc.params.wave.reward_cost  # fronts start later by this
    field = geodesic_field(sc.arena, targets, offsets=head_start)
    ws = score_wave(pl.cells.positions, wave.first_spike_ms, wave.spike_total, pl.svf, field, 6 * pl.cells.spacing)
    print(f"wave: {t2 - t1:.1f} s, r {ws.pearson_r:.4f}, speed {ws.speed / pl.cells.spacing:.3f} h/ms, SVF angle median "
          f"{ws.angle_median:.1f} p90 {ws.angle_p90:.1f}, fired {ws.fired_fraction:.3f}, multiple {ws.multiple_spike_cells}, "
          f"duration {wave.duration_ms:.0f} ms")
    if len(targets) > 1:
        want = expected_basins(sc.arena, pl.cells.positions, targets, sc.rewards, sc.params.wave.reward_cost)
        print(f"basins: agreement {np.mean(pl.basin == want):.3f}, sizes {np.bincount(pl.basin + 1)[1:].tolist()}, "
              f"speed {pl.wave_speed / pl.cells.spacing:.3f} h/ms, probe {pl.probe_speed}, onsets {wave.start_ms.tolist()}")
    if args.no_nav:
        return
    ratios = []
    for k, t in enumerate(pl.navigate()):
        tr = t.trial
        if tr.reached_target is None:
            print(f"  start {k}: {t.outcome}, end {tr.trajectory[-1].round(3)}")
            ratios.append(np.inf)
            continue
        ps = score_path(sc.arena, tr.trajectory, targets[tr.reached_target])
        ratios.append(ps.length_ratio)
        print(f"  start {k}: target {tr.reached_target} in {tr.time_ms / 1000:.2f} s, length/geodesic {ps.length_ratio:.3f}, "
              f"outside {ps.outside / pl.cells.spacing:.2f} h")
    print(f"navigate: {time.perf_counter() - t2:.1f} s, worst ratio {max(ratios):.3f}")


if __name__ == "__main__":
    main()
