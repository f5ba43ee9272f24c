"""Exploration of several environments into one network (paper, "Navigation in multiple
environments"): the animal explores each environment in turn, its cells driven by their place
fields there, and every pair of co-active cells gains potential as in one environment.

The pair potentials of all environments share one co-activity table, read out (and emptied)
after each environment's walk, so each potential is known per environment. Each cell then keeps
the partners of largest potential, by `explore.partners`:
- "per_environment": m partners from each environment's potentials (m slots per environment);
- "overall": m partners from the sum of all environments' potentials (m slots in all).
Either way the synapses of all environments coexist in one weight matrix. `explore.partner_reach`
applies in each environment's own coordinates.
`Exploration.environment` says which environment each synapse was learnt in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..world.arena import Arena
from ..world.cells import PlaceCells
from .explore import (Exploration, knn_connectivity, new_pair_table, read_pairs, strongest_partners, walk,
                      within_partner_reach)
from ..model.params import ModelParameters
from ..model.sheet import Sheet
from ..model.sizes import exploration_span, synapse_slots


@dataclass(frozen=True)
class Site:
    """An environment as the exploration sees it: its arena, the cells' centres there, and the
    targets the animal found in it (the regions it explores)."""

    arena: Arena
    cells: PlaceCells
    homes: np.ndarray


def explore_environments(sheet: Sheet, sites: Sequence[Site], params: ModelParameters, rng: np.random.Generator,
                         progress: Callable[[float, float], None] | None = None) -> Exploration:
    """Walk each environment in turn (sheet environment k for site k), then choose partners."""
    n = sites[0].cells.count
    table = new_pair_table(sheet.device, n)
    planned = sum(exploration_span(s.arena.area, s.cells.spacing, params.explore)[0] for s in sites)
    pairs, paths, spikes, duration, silent = [], [], 0, 0.0, 0
    for k, site in enumerate(sites):
        sheet.use_environment(k)
        w = walk(sheet, site.arena, site.cells, params, rng, table, progress, site.homes, done_ms=duration,
                 planned_ms=planned - duration)
        pairs.append(within_partner_reach(read_pairs(table, n, clear=True), site.cells, params))
        paths.append(w.path)
        spikes += w.spikes
        duration += w.duration_ms
        silent += w.silent_cells
    sheet.use_environment(0)
    pre, potential, environment = choose_partners(pairs, n, params.synapse.inputs_per_cell, params.explore.partners)
    return Exploration(pre, potential, np.concatenate(paths), spikes, sum(len(p[2]) for p in pairs), duration,
                       silent, environment)


def knn_environments(sites: Sequence[Site], params: ModelParameters) -> Exploration:
    """The kNN shortcut in every environment: the m nearest neighbours in line of sight, with
    potential exp(-distance / h) so that "overall" keeps the nearest of all environments."""
    n, m = sites[0].cells.count, params.synapse.inputs_per_cell
    pairs = []
    for site in sites:
        pre = knn_connectivity(site.arena, site.cells, m).pre
        post = np.repeat(np.arange(n), m)
        src = pre.reshape(-1)
        ok = src >= 0
        post, src = post[ok], src[ok]
        pos = site.cells.positions.astype(np.float64)
        value = np.exp(-np.linalg.norm(pos[post] - pos[src], axis=1) / site.cells.spacing)
        lo, hi = np.minimum(post, src), np.maximum(post, src)
        key, first = np.unique(lo * n + hi, return_index=True)  # a pair chosen from both ends counts once
        pairs.append((key // n, key % n, value[first]))
    pre, potential, environment = choose_partners(pairs, n, m, params.explore.partners)
    return Exploration(pre, potential, None, 0, 0, 0.0, 0, environment)


def choose_partners(pairs: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]], n: int, m: int,
                    mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """[n, slots] inputs, potentials and environment of each input (-1: empty slot) from each
    environment's symmetric pair potentials (lo, hi, value)."""
    slots = synapse_slots(m, len(pairs), mode)
    if mode == "per_environment":
        pre = np.full((n, slots), -1, np.int32)
        potential = np.zeros((n, slots))
        environment = np.full((n, slots), -1, np.int8)
        for k, (lo, hi, value) in enumerate(pairs):
            p, v = strongest_partners(lo, hi, value, n, m)
            pre[:, k * m:(k + 1) * m] = p
            potential[:, k * m:(k + 1) * m] = v
            environment[:, k * m:(k + 1) * m] = np.where(p >= 0, k, -1)
        return pre, potential, environment
    if mode != "overall":
        raise ValueError(f"unknown explore.partners {mode!r}")
    key = np.concatenate([lo.astype(np.int64) * n + hi for lo, hi, _ in pairs])
    value = np.concatenate([v for _, _, v in pairs])
    label = np.concatenate([np.full(len(v), k, np.int8) for k, (_, _, v) in enumerate(pairs)])
    order = np.lexsort((-value, key))  # by pair, its largest contribution first
    key, value, label = key[order], value[order], label[order]
    unique, first = np.unique(key, return_index=True)
    total = np.add.reduceat(value, first) if len(value) else value
    pre, potential = strongest_partners(unique // n, unique % n, total, n, m)
    post = np.repeat(np.arange(n), m).reshape(n, m)
    chosen = np.minimum(post, pre).astype(np.int64) * n + np.maximum(post, pre)
    where = np.searchsorted(unique, chosen)
    environment = np.where(pre >= 0, label[first][np.minimum(where, len(unique) - 1)], -1).astype(np.int8)
    return pre, potential, environment
