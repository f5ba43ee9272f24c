"""The rules of a valid scenario: numbers, points, polygons, the arena as a whole, parameter
ranges, bounds on the whole run, and the connected regions of free space. `wavewarp.world.scenario` is
the loader that applies them.

Every problem is a `ScenarioError(source, key, problem)`, one line "FILE: KEY: PROBLEM".

What an accepted scenario guarantees (so that no run takes days or allocates absurd memory):
  - every coordinate is finite and at most COORDINATE_LIMIT in magnitude;
  - every polygon has 3 to POLYGON_VERTEX_LIMIT distinct vertices, no repeated vertex, no edge
    that crosses or touches a non-adjacent edge (so none doubles back), and non-zero area;
    all polygons together have at most ARENA_VERTEX_LIMIT vertices;
  - free space is non-empty on the arena's raster and at least two place cells fit in it at the
    scenario's cell count; the grid the cells are placed on is at most GRID_POINT_LIMIT points and
    the polygon tests on it at most GRID_WORK_LIMIT point-vertex pairs; cell positions are well
    resolved in 32-bit floats;
  - every numeric parameter lies in the range its field declares (`wavewarp.model.params`, gathered in
    RANGES; each has an upper bound), dt is at most a tenth of the fastest time constant, and the
    spike-history windows are at most WINDOW_LIMIT steps;
  - the run takes at most STEP_LIMIT steps of dt in all (the step counters are 32-bit) and at most
    WORK_LIMIT cell-steps, keeps at most TRAJECTORY_LIMIT trajectory samples, and its co-activity
    table and neighbour lists stay within SPIKING_CELL_LIMIT and NEIGHBOUR_SLOT_LIMIT.

Where a bound is on a number the run derives, the check asks the code that derives it: the cell
grid is `wavewarp.world.cells`'s, the exploration's duration and the table sizes are `wavewarp.model.sizes`'s
(which `explore` and `state` use too), the windows are the parameters' own.
"""

from __future__ import annotations

import math
import typing

import numpy as np
from scipy import ndimage

from .cells import cell_spacing, grid_axes, grid_shape
from ..model.params import GROUPS, ModelParameters
from ..model.ranges import Range, ranges_of
from .record_options import RecordOptions
from ..model.sizes import (EXPLORE_CHUNK_MS, PAIR_SLOT_BYTES, exploration_span, knn_candidates, pair_table_capacity,
                    pair_window_ms)

COORDINATE_LIMIT = 1e6
"""Largest |x| or |y| of any vertex, target or start, arena units."""
POLYGON_VERTEX_LIMIT = 500
"""Vertices of one polygon. The arena's raster tests 65536 points at a time against all of a
polygon's vertices at once (~20 bytes a pair: 500 vertices ~ 0.7 GB)."""
ARENA_VERTEX_LIMIT = 1000
"""Vertices of all polygons together; rasterising free space costs ~10 us per vertex on a laptop
core, so 1000 vertices take ~10 s."""
GRID_POINT_LIMIT = 5_000_000
"""Points of the square grid place cells start from (cell count x bounding box / free area); the
navigation raster has 16 points per grid point and builds their float64 centres at once (~2.5 GB
at this limit)."""
GRID_WORK_LIMIT = 200_000_000
"""Grid points x vertices: placing cells tests every grid point against a polygon at once, and the
navigation raster has 16 points per grid point."""
FLOAT32_RESOLUTION = 1e-5
"""Cell spacing / largest |coordinate| must be at least this: positions are float32 (relative
precision 6e-8), so a cell is then placed to better than 1 % of the spacing."""


class ScenarioError(ValueError):
    """A problem with a scenario file, already phrased for the user."""

    def __init__(self, source: str, key: str, problem: str):
        source, key, problem = one_line(source, 1000), one_line(key, 200), one_line(problem, 600)
        self.source, self.key, self.problem = source, key, problem
        super().__init__(f"{source}: {key}: {problem}" if key else f"{source}: {problem}")


def one_line(text, limit: int) -> str:
    """`text` with control characters escaped, shortened in the middle past `limit` characters."""
    text = "".join(c if c.isprintable() else ascii(c)[1:-1] for c in str(text))
    if len(text) > limit:
        text = text[: limit // 2 - 2] + " ... " + text[-(limit // 2 - 3):]
    return text


def type_name(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


def finite_number(v, key: str, source: str, limit: float = 1e12) -> float:
    """A TOML integer or float as a float, finite and at most `limit` in magnitude."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(source, key, f"must be a number, not {type_name(v)}")
    try:
        f = float(v)
    except OverflowError:  # an integer beyond the range of a float
        f = math.inf
    if not math.isfinite(f) or abs(f) > limit:
        raise ScenarioError(source, key, f"must be a finite number of sensible size (|value| <= {limit:g})")
    return f


def point(v, key: str, source: str) -> np.ndarray:
    """[x, y], each finite and at most COORDINATE_LIMIT in magnitude; a coordinate below 1e-100 in
    magnitude (a subnormal, or round-off like cos(pi / 2)) is 0, so that no difference of two
    coordinates is so small that dividing by it overflows (the even-odd test divides by edge
    heights)."""
    if not isinstance(v, list) or len(v) != 2:
        raise ScenarioError(source, key, "must be a pair [x, y]")
    xy = [finite_number(c, f"{key}[{i}]", source, COORDINATE_LIMIT) for i, c in enumerate(v)]
    return np.array([c if abs(c) >= 1e-100 else 0.0 for c in xy])


# ---- polygons ----------------------------------------------------------------------------------
def polygon(v, key: str, source: str) -> np.ndarray:
    """[K, 2] vertices of a simple polygon (open: a closing vertex equal to the first is dropped)."""
    if not isinstance(v, list):
        raise ScenarioError(source, key, f"must be a list of [x, y] vertices, not {type_name(v)}")
    if len(v) > POLYGON_VERTEX_LIMIT + 1:
        raise ScenarioError(source, key, f"has {len(v)} vertices; at most {POLYGON_VERTEX_LIMIT} are allowed")
    pts = np.array([point(p, f"{key}[{i}]", source) for i, p in enumerate(v)]).reshape(-1, 2)
    if len(pts) > 3 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise ScenarioError(source, key, "needs at least 3 distinct vertices")
    if len(pts) > POLYGON_VERTEX_LIMIT:
        raise ScenarioError(source, key, f"has {len(pts)} vertices; at most {POLYGON_VERTEX_LIMIT} are allowed")
    extent = float(np.ptp(pts, axis=0).max())
    if extent == 0.0:
        raise ScenarioError(source, key, "is degenerate (zero area)")
    # the same closeness as Arena.from_lists uses to drop a closing vertex, for every pair
    close = np.all(np.isclose(pts[:, None, :], pts[None, :, :]), axis=-1)
    np.fill_diagonal(close, False)
    if close.any():
        i, j = (int(k) for k in np.argwhere(close)[0])
        if j - i == 1 or (i == 0 and j == len(pts) - 1):
            raise ScenarioError(source, key, "has repeated consecutive vertices")
        raise ScenarioError(source, key, f"repeats a vertex (vertices {i} and {j}), so it touches itself")
    crossing = self_intersection(pts)
    if crossing is not None:
        raise ScenarioError(source, key, f"intersects itself (edges {crossing[0]} and {crossing[1]})")
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    if area <= 1e-9 * extent**2:
        raise ScenarioError(source, key, "is degenerate (zero area)")
    return pts


def _cross(ux, uy, vx, vy):
    return ux * vy - uy * vx


def self_intersection(pts: np.ndarray) -> tuple[int, int] | None:
    """First pair of non-adjacent edges (i, j) that cross or touch, or None. Edge i runs from
    vertex i to vertex i + 1."""
    n = len(pts)
    if n < 4:
        return None
    a = pts
    b = np.roll(pts, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    p, q, r, s = a[i], b[i], a[j], b[j]

    def orient(u, v, w):
        return np.sign(_cross(v[:, 0] - u[:, 0], v[:, 1] - u[:, 1], w[:, 0] - u[:, 0], w[:, 1] - u[:, 1]))

    def on_segment(u, v, w):  # w collinear with u-v: inside its bounding box?
        return ((np.minimum(u[:, 0], v[:, 0]) <= w[:, 0]) & (w[:, 0] <= np.maximum(u[:, 0], v[:, 0]))
                & (np.minimum(u[:, 1], v[:, 1]) <= w[:, 1]) & (w[:, 1] <= np.maximum(u[:, 1], v[:, 1])))

    o1, o2, o3, o4 = orient(p, q, r), orient(p, q, s), orient(r, s, p), orient(r, s, q)
    hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    # o = 0 means collinear: it is a contact only where the point lies on the other segment
    collinear = (o1 == 0) & (o2 == 0)
    hit &= ~collinear | (on_segment(p, q, r) | on_segment(p, q, s) | on_segment(r, s, p) | on_segment(r, s, q))
    for o, u, v, w in ((o1, p, q, r), (o2, p, q, s), (o3, r, s, p), (o4, r, s, q)):
        hit &= ~((o == 0) & ~collinear) | on_segment(u, v, w)
    if hit.any():
        k = int(np.argmax(hit))
        return int(i[k]), int(j[k])
    return None


# ---- the arena as a whole ------------------------------------------------------------------------
def check_vertex_total(polygons: list, source: str, closing: int = 0, key: str = "arena") -> None:
    """All polygons together have at most ARENA_VERTEX_LIMIT vertices (plus `closing`: raw lists
    may repeat their first vertex at the end)."""
    total = sum(len(p) for p in polygons)
    if total > ARENA_VERTEX_LIMIT + closing:
        raise ScenarioError(source, key, f"has {total} vertices in all; at most {ARENA_VERTEX_LIMIT} are allowed")


def check_cells_fit(arena, cell_count: int, source: str, where: str = "") -> float:
    """Check that place cells can be laid out: a grid of bounded size, at least two grid points in
    free space, positions resolved in float32. Returns the spacing h. `where` names the
    environment (an [[environments]] entry), "" for a plain [arena]."""
    arena_key = f"{where}.arena" if where else "arena"
    count_key = "cells.cell_count"
    within = f"in {where}: " if where else ""
    if not arena.area > 0:
        raise ScenarioError(source, arena_key, "free space is empty (obstacles cover every free polygon, "
                                               "or it is too thin to resolve)")
    h = cell_spacing(arena.area, cell_count)
    nx, ny = grid_shape(arena.bounds, h)
    grid = nx * ny
    if grid > GRID_POINT_LIMIT:
        x0, y0, x1, y1 = arena.bounds
        fill = arena.area / max((x1 - x0) * (y1 - y0), 1e-300)
        raise ScenarioError(source, count_key, f"{within}free space fills {fill:.2%} of the arena's bounding box, so "
                            f"{cell_count} cells need a grid of {grid:.3g} points (at most {GRID_POINT_LIMIT:.0e}); "
                            "use fewer cells or a tighter arena")
    vertices = sum(len(p) for p in arena.free) + sum(len(p) for p in arena.obstacles)
    if grid * vertices > GRID_WORK_LIMIT:
        raise ScenarioError(source, count_key, f"{within}{cell_count} cells on a {grid:.3g}-point grid against "
                            f"{vertices} vertices is too much polygon work (at most {GRID_WORK_LIMIT:.0e} tests); "
                            "use fewer cells or fewer vertices")
    largest = max(float(np.abs(arena.bounds).max()), 1e-300)
    if h < FLOAT32_RESOLUTION * largest:
        raise ScenarioError(source, arena_key, f"cells {h:.3g} apart at coordinates up to {largest:.3g} are too close "
                            "for 32-bit positions; move the arena nearer the origin or use fewer cells")
    if free_grid_points(arena, h, nx, ny, need=2) < 2:
        raise ScenarioError(source, count_key, f"{within}free space holds fewer than 2 place cells at {cell_count} "
                            "cells; use more cells or a larger arena")
    return h


def free_grid_points(arena, h: float, nx: int, ny: int, need: int) -> int:
    """How many (up to `need`) points of the cell grid lie in free space by the exact test.

    Candidates are the grid points nearest to the centres of free raster cells (and their
    neighbours), so the cost is bounded by the raster, not by the grid."""
    if nx == 0 or ny == 0:
        return 0
    r = arena.fine_raster
    xs, ys = grid_axes(arena.bounds, h)
    if len(xs) == 0 or len(ys) == 0:
        return 0
    near = ndimage.binary_dilation(r.mask, iterations=1) & ~r.mask
    found = 0
    tested = np.zeros(0, dtype=np.int64)
    for mask in (r.mask, near):
        iy, ix = np.nonzero(mask)
        cx = r.origin[0] + (ix + 0.5) * r.cell
        cy = r.origin[1] + (iy + 0.5) * r.cell
        gx = np.clip(np.rint((cx - xs[0]) / h), 0, len(xs) - 1).astype(np.int64)
        gy = np.clip(np.rint((cy - ys[0]) / h), 0, len(ys) - 1).astype(np.int64)
        flat = np.setdiff1d(np.unique(gy * len(xs) + gx), tested, assume_unique=True)
        tested = np.union1d(tested, flat)
        for start in range(0, len(flat), 4096):
            chunk = flat[start : start + 4096]
            pts = np.stack([xs[chunk % len(xs)], ys[chunk // len(xs)]], axis=1)
            found += int(arena.contains(pts).sum())
            if found >= need:
                return found
    return found


# ---- parameters and the run as a whole ----------------------------------------------------------
CHOICES = {
    ("synapse", "summation"): ("supralinear", "linear"),
    ("explore", "connectivity"): ("spiking", "knn"),
    ("explore", "partners"): ("per_environment", "overall"),
    ("neuron", "noise_generator"): ("uniform4", "box-muller"),
    ("wave", "stdp_sign"): ("anti", "pro"),
    ("navigate", "mode"): ("move", "rehearse"),
}

STEP_LIMIT = 200_000_000
"""Steps of dt over the whole run (explore, wave, every trial): 40,000 s of model time at the
default dt, well inside the 32-bit step counters."""
WORK_LIMIT = 1e12
"""Cells x steps over the whole run: about a day on one CPU core, minutes on a GPU. The default
2000-cell run is ~1.3e9."""
TRAJECTORY_LIMIT = 10_000_000
"""Trajectory samples of all trials together (each is a point in summary.json)."""
WINDOW_LIMIT = 100_000
"""Steps of the spike-history ring (active synaptic window, exploration pair window)."""


def parameter_tables() -> dict[str, type]:
    """The dataclass behind each table of parameters a scenario may hold: the groups of
    ModelParameters, and [record]."""
    groups = typing.get_type_hints(ModelParameters)
    return {**{g: groups[g] for g in GROUPS}, "record": RecordOptions}


RANGES: dict[tuple[str, str], Range] = {
    (table, name): accepted for table, cls in parameter_tables().items() for name, accepted in ranges_of(cls).items()
}
"""(table, key) -> accepted range, read from the fields (`param(default, Range(...))` in
`wavewarp.model.params` and `wavewarp.world.record_options`): each range is written once, beside its default."""


def check_consistency(p: ModelParameters, source: str) -> None:
    """Ranges that involve more than one parameter."""
    dt = p.neuron.dt
    taus = {"neuron.tau_m": p.neuron.tau_m, "synapse.tau_syn": p.synapse.tau_syn, "stdp.tau": p.stdp.tau,
            "inhibition.tau": p.inhibition.tau}
    if p.explore.connectivity == "spiking":
        taus["explore.pair_tau"] = p.explore.pair_tau
    if p.wave.inhibition_tau > 0:
        taus["wave.inhibition_tau"] = p.wave.inhibition_tau
    fastest = min(taus.values())
    if dt > 0.1 * fastest:
        which = min(taus, key=taus.get)
        raise ScenarioError(source, "neuron.dt", f"{dt} ms is too large for the fastest time constant ({which} = "
                            f"{fastest:g} ms); use dt <= {0.1 * fastest:g}")
    if p.oscillation.amplitude > 0 and dt > 1000.0 / p.oscillation.frequency / 8:
        raise ScenarioError(source, "neuron.dt", "too large to resolve the oscillation (need 8 steps per period)")
    if p.neuron.threshold <= max(p.neuron.u_rest, p.neuron.u_reset):
        raise ScenarioError(source, "neuron.threshold", f"must be above u_rest ({p.neuron.u_rest:g} mV) and u_reset "
                            f"({p.neuron.u_reset:g} mV), or every cell fires at every chance")
    if p.stdp.amplitude_causal <= p.stdp.amplitude_anticausal:
        raise ScenarioError(source, "stdp.amplitude_causal", "the paper requires A_ji > A_ij (amplitude_causal > amplitude_anticausal)")
    active_steps = p.synapse.active_ms / dt
    if active_steps > WINDOW_LIMIT:
        raise ScenarioError(source, "synapse.tau_syn", f"the active window tau_syn * ln(1 / active_fraction) is "
                            f"{active_steps:.3g} steps of dt, too long for the spike log (at most {WINDOW_LIMIT})")
    if pair_window_ms(p.explore) / dt > WINDOW_LIMIT:
        raise ScenarioError(source, "explore.pair_window", "window too long for the spike log")
    if p.navigate.mode == "rehearse" and p.navigate.refresh_every > 0:
        raise ScenarioError(source, "navigate.refresh_every", "a rehearsal (navigate.mode = \"rehearse\") takes no "
                            "refresh: its clump would not outlive the rested sheet after a wave")
    if p.explore.max_coverage < p.explore.coverage:
        raise ScenarioError(source, "explore.max_coverage", f"must be at least explore.coverage ({p.explore.coverage:g})")


SPIKING_CELL_LIMIT = 250_000
"""Spiking exploration keeps a co-activity hash table (`sizes.pair_table_capacity`: 256 slots
per cell, rounded up to a power of two, 16 bytes a slot)."""
NEIGHBOUR_SLOT_LIMIT = 200_000_000
"""Cells x (3 m + 1) (`sizes.knn_candidates`): the k-d tree query of kNN connectivity, 16 bytes a
slot."""


def check_budget(p: ModelParameters, arenas: list, starts: int, probe_wave: bool, source: str,
                 waves: int = 1) -> None:
    """Bounds on the whole run: model steps, cell-steps, memory, trajectory samples. `arenas` are
    the environments, each explored in turn; `waves` is how many waves the run sends (one per
    environment), `starts` the trials of all of them."""
    dt, n, e = p.neuron.dt, p.cells.cell_count, p.explore
    m = p.synapse.inputs_per_cell
    if n * knn_candidates(m) > NEIGHBOUR_SLOT_LIMIT:
        raise ScenarioError(source, "cells.cell_count", f"{n} cells with {m} inputs each need too much memory for "
                            f"their synapses and neighbours (cells x (3 x inputs_per_cell + 1) at most "
                            f"{NEIGHBOUR_SLOT_LIMIT:.0e})")
    spiking = e.connectivity == "spiking"
    if spiking and n > SPIKING_CELL_LIMIT:
        raise ScenarioError(source, "cells.cell_count", f"spiking exploration of {n} cells needs a co-activity table of "
                            f"{PAIR_SLOT_BYTES * pair_table_capacity(n) / 1e9:.3g} GB; at most {SPIKING_CELL_LIMIT} cells, "
                            "or explore.connectivity = \"knn\"")
    # model time of each phase, ms: exploration plans up to `max_coverage` and runs in whole
    # chunks; the wave is bounded by max_duration (twice with a probe wave for unequal rewards);
    # each trial by time_limit
    explore_ms = 0.0
    if spiking:
        explore_ms = sum(exploration_span(a.area, cell_spacing(a.area, n), e)[1] + EXPLORE_CHUNK_MS for a in arenas)
    wave_ms = p.wave.max_duration * (2 if probe_wave else 1) * waves
    navigate_ms = (p.navigate.rehearse_time_limit if p.navigate.mode == "rehearse" else p.navigate.time_limit) * starts
    steps = (explore_ms + wave_ms + navigate_ms) / dt
    if steps > STEP_LIMIT:
        phases = {"explore.max_coverage": explore_ms, "wave.max_duration": wave_ms, "navigate.time_limit": navigate_ms}
        key = max(phases, key=phases.get)
        raise ScenarioError(source, key, f"the run could take {steps:.3g} steps of dt = {dt:g} ms (exploration "
                            f"{explore_ms:.3g} ms, wave {wave_ms:.3g} ms, {starts} trial(s) {navigate_ms:.3g} ms of "
                            f"model time); at most {STEP_LIMIT:.0e} steps")
    work = n * steps
    if work > WORK_LIMIT:
        hint = ', or explore.connectivity = "knn"' if spiking else ""
        raise ScenarioError(source, "cells.cell_count", f"{n} cells x {steps:.3g} steps = {work:.3g} cell-steps, more than "
                            f"a run may take ({WORK_LIMIT:.0e}, about a day on one CPU core); use fewer cells or "
                            f"shorter phases{hint}")
    samples = starts * p.navigate.time_limit / max(p.navigate.sample_every, dt)
    if samples > TRAJECTORY_LIMIT:
        raise ScenarioError(source, "navigate.sample_every", f"{starts} trial(s) of up to {p.navigate.time_limit:g} ms "
                            f"sampled every {p.navigate.sample_every:g} ms make {samples:.3g} trajectory points; at "
                            f"most {TRAJECTORY_LIMIT:.0e}")
