"""How long and how large a run's phases are, from its parameters. Plain arithmetic without Warp,
so that the scenario checks (`wavewarp.world.validation`) bound the very numbers that the phases
(`explore`, `state`) then run and allocate, computed in one place."""

from __future__ import annotations

EXPLORE_CHUNK_MS = 2000.0
"""Exploration walks and runs the animal's path in chunks of this much model time, ms."""
PAIR_SLOTS_PER_CELL = 256
"""Slots of exploration's co-activity hash table per cell, before rounding to a power of two."""
PAIR_SLOT_BYTES = 16
"""One slot of the co-activity table: an int64 key and an int64 value."""


def next_power_of_two(n: int) -> int:
    return 1 << max(0, int(n - 1).bit_length())


def pair_table_capacity(cell_count: int) -> int:
    """Slots of exploration's co-activity hash table (a power of two, so a slot is a mask away)."""
    return next_power_of_two(max(1 << 16, cell_count * PAIR_SLOTS_PER_CELL))


def synapse_slots(inputs_per_cell: int, environments: int, partners: str) -> int:
    """Incoming synapse slots per cell: m, or m for each environment when every environment
    keeps its own m partners (explore.partners = "per_environment")."""
    return inputs_per_cell * (environments if partners == "per_environment" else 1)


def knn_candidates(inputs_per_cell: int) -> int:
    """Nearest neighbours kNN connectivity asks the k-d tree for, the cell itself included: three
    for each input kept, since walls hide some of them."""
    return 3 * inputs_per_cell + 1


def pair_window_ms(explore) -> float:
    """How far apart two spikes may be and still count as a pair while exploring, ms."""
    return explore.pair_window * explore.pair_tau


def pair_window_steps(params) -> int:
    """The pair window in whole steps of dt: how far back the co-activity kernel looks."""
    return int(pair_window_ms(params.explore) / params.neuron.dt)


def exploration_span(area: float, spacing: float, explore) -> tuple[float, float]:
    """Least and most model time exploration plans, ms (each region's last chunk may run past the
    most): long enough for a strip six spacings wide along the path to sweep the free area
    `coverage` times, and on up to `max_coverage` while cells are under-explored."""
    path_length = explore.coverage * area / (6.0 * spacing)
    least = path_length / (explore.speed * spacing)
    return least, least * max(1.0, explore.max_coverage / explore.coverage)
