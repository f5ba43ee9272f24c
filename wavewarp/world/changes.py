"""Changes of the world during navigation (beyond the paper): a scenario's `[[changes]]`.

    [[changes]]
    time = 800.0                                   # ms of navigation
    name = "door"                                  # optional: names it for a later removal
    polygon = [[0.22, 0.8], [0.3, 0.8], [0.3, 1.0], [0.22, 1.0]]   # becomes an obstacle

    [[changes]]
    time = 2000.0
    remove = "door"                                # or "obstacles[K]", the arena's K-th obstacle

A change is data: `WorldChange`. `World` is what the arena is after some of them, the arena's own
obstacles less the removed ones plus the added polygons. Every arena it makes is of the base's
kind: polygons stay polygons, and on a map the map cells that a polygon touches are blocked.
The network's side of a change (silenced cells, disabled synapses, the new wave) is
`wavewarp.phases.replan`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .arena import Arena, points_in_polygon
from .map_arena import MapArena
from .scenario_tables import check_keys
from .validation import ScenarioError, check_vertex_total, finite_number, polygon as checked_polygon

CHANGE_LIMIT = 64
"""Entries of [[changes]]: each one sends a wave."""
CHANGE_KEYS = ("time", "polygon", "name", "remove")


@dataclass(frozen=True)
class WorldChange:
    """At `time_ms` of navigation, `polygon` becomes an obstacle named `name`, or (`polygon`
    None) the obstacle named `name` is removed."""

    time_ms: float
    name: str
    polygon: np.ndarray | None = None

    @property
    def kind(self) -> str:
        return "add" if self.polygon is not None else "remove"

    def as_dict(self) -> dict:
        return {"time_ms": self.time_ms, "kind": self.kind, "name": self.name,
                "polygon": None if self.polygon is None else self.polygon.tolist()}


def base_obstacle_name(k: int) -> str:
    """The name of the arena's own k-th obstacle, its key in the scenario."""
    return f"obstacles[{k}]"


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[P] distance of each point to the nearest of the segments a[k]-b[k]."""
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    p = points[:, None, :]
    t = np.clip(((p - a[None]) * ab[None]).sum(axis=-1) / length2[None], 0.0, 1.0)
    return np.linalg.norm(p - (a[None] + t[..., None] * ab[None]), axis=-1).min(axis=1)


def touches(polygon: np.ndarray, centers: np.ndarray, half_width: float) -> np.ndarray:
    """[P] whether the square of half side `half_width` around each centre overlaps `polygon`:
    its centre inside, or an edge within half a diagonal (a little more than the square: a
    conservative test, never less)."""
    inside = points_in_polygon(centers, polygon)
    out = inside.copy()
    rest = np.flatnonzero(~inside)
    for s in range(0, len(rest), 1 << 15):
        chunk = rest[s:s + (1 << 15)]
        out[chunk] = segment_distance(centers[chunk], polygon, np.roll(polygon, -1, axis=0)) <= half_width * 1.4143
    return out


@dataclass(frozen=True)
class World:
    """The free space after some changes: the base arena, less the removed obstacles, plus the
    added polygons (by name, in the order they came)."""

    base: Arena | MapArena
    added: tuple[tuple[str, np.ndarray], ...] = ()
    removed: frozenset[int] = frozenset()
    """Indices of the base arena's own obstacles that are gone."""

    @property
    def names(self) -> list[str]:
        """Obstacles a change may remove now."""
        own = [base_obstacle_name(k) for k in range(len(self.base.obstacles)) if k not in self.removed]
        return own + [name for name, _ in self.added]

    @property
    def changed(self) -> bool:
        return bool(self.added or self.removed)

    def after(self, change: WorldChange) -> "World":
        if change.polygon is not None:
            return dataclasses.replace(self, added=self.added + ((change.name, change.polygon),))
        for k in range(len(self.base.obstacles)):
            if change.name == base_obstacle_name(k):
                return dataclasses.replace(self, removed=self.removed | {k})
        return dataclasses.replace(self, added=tuple((n, p) for n, p in self.added if n != change.name))

    def with_obstacles(self, polygons, prefix: str = "obstacle") -> "World":
        """More polygons added at once, named `prefix[k]`."""
        w = self
        for k, p in enumerate(polygons):
            w = w.after(WorldChange(0.0, f"{prefix}[{k}]", np.asarray(p, float)))
        return w

    @property
    def polygons(self) -> list[np.ndarray]:
        """The added polygons in force."""
        return [p for _, p in self.added]

    def arena(self) -> Arena | MapArena:
        """The free space of this world, an arena of the base's kind (the base itself, unchanged)."""
        if not self.changed:
            return self.base
        b = self.base
        if isinstance(b, MapArena):
            free = b.grid.free.copy()
            res = b.resolution
            h = free.shape[0]
            rows, cols = np.nonzero(free)
            centers = b.origin + (np.stack([cols, h - 1 - rows], axis=1) + 0.5) * res
            for p in self.polygons:
                hit = touches(p, centers, 0.5 * res)
                free[rows[hit], cols[hit]] = False
            return MapArena(dataclasses.replace(b.grid, free=free), b.source)  # units and unknown pixels kept
        own = [o for k, o in enumerate(b.obstacles) if k not in self.removed]
        return Arena(tuple(b.free), tuple(own) + tuple(self.polygons))


def checked_obstacle(raw, key: str, arena, targets: np.ndarray, source: str) -> np.ndarray:
    """A polygon that is to become an obstacle: checked as the arena's polygons are, inside the
    arena's bounds, covering some free space and no target."""
    poly = checked_polygon(raw, key, source)
    x0, y0, x1, y1 = arena.bounds
    outside = (poly[:, 0] < x0) | (poly[:, 0] > x1) | (poly[:, 1] < y0) | (poly[:, 1] > y1)
    if outside.any():
        v = poly[np.argmax(outside)]
        raise ScenarioError(source, key, f"vertex {v.tolist()} lies outside the arena (x {x0:g} to {x1:g}, "
                                         f"y {y0:g} to {y1:g})")
    r = arena.fine_raster
    covered = touches(poly, r.centers().reshape(-1, 2), 0.5 * r.cell) & r.mask.reshape(-1)
    if not covered.any():
        raise ScenarioError(source, key, "covers no free space")
    hit = np.flatnonzero(points_in_polygon(np.atleast_2d(targets), poly))
    if len(hit):
        raise ScenarioError(source, key, f"covers targets[{hit[0]}]: no plan can reach it")
    return poly


def parse_changes(entries: list, arena, targets: np.ndarray, time_limit_ms: float, source: str,
                  start: World | None = None) -> tuple[WorldChange, ...]:
    """[[changes]] tables, checked: a time within the trials' time limit, a polygon (as
    `checked_obstacle`), or the name of an obstacle there is at that time in the world that
    begins as `start` (default: `arena` as it is). Sorted by time (entries of one time keep their
    order)."""
    if not isinstance(entries, list):
        raise ScenarioError(source, "changes", "must be a list of tables ([[changes]])")
    if len(entries) > CHANGE_LIMIT:
        raise ScenarioError(source, "changes", f"has {len(entries)} entries; at most {CHANGE_LIMIT} are allowed")
    raw = [e.get("polygon") for e in entries if isinstance(e, dict) and isinstance(e.get("polygon"), list)]
    check_vertex_total(raw, source, closing=len(raw), key="changes")
    read = []
    for i, e in enumerate(entries):
        key = f"changes[{i}]"
        if not isinstance(e, dict):
            raise ScenarioError(source, key, "must be a table with a time and a polygon or a name to remove")
        check_keys(e, CHANGE_KEYS, key, source)
        if "time" not in e:
            raise ScenarioError(source, f"{key}.time", "missing")
        t = finite_number(e["time"], f"{key}.time", source)
        if not 0.0 < t < time_limit_ms:
            raise ScenarioError(source, f"{key}.time", f"{t:g} ms is not within the trials' time "
                                                       f"(0 < time < navigate.time_limit = {time_limit_ms:g} ms)")
        if ("polygon" in e) == ("remove" in e):
            raise ScenarioError(source, key, "give a polygon (a new obstacle) or remove = NAME, one of them")
        if "remove" in e:
            if "name" in e:
                raise ScenarioError(source, f"{key}.name", "names a new obstacle; with remove, give only the name "
                                                           "to remove")
            name = e["remove"]
            if not isinstance(name, str) or not name:
                raise ScenarioError(source, f"{key}.remove", "must name an obstacle")
            read.append((t, i, WorldChange(t, name)))
            continue
        poly = checked_obstacle(e["polygon"], f"{key}.polygon", arena, targets, source)
        name = e.get("name", key)
        if not isinstance(name, str) or not name or not name.isprintable() or len(name) > 100:
            raise ScenarioError(source, f"{key}.name", "must be a plain name of 1 to 100 printable characters")
        read.append((t, i, WorldChange(t, name, poly)))
    read.sort(key=lambda r: (r[0], r[1]))
    world = World(arena) if start is None else start
    seen = set(world.names)
    for _, i, c in read:
        if c.polygon is None and c.name not in world.names:
            there = ", ".join(world.names) or "none"
            raise ScenarioError(source, f"changes[{i}].remove", f"no obstacle named '{c.name}' at {c.time_ms:g} ms "
                                                                 f"(there: {there})")
        if c.polygon is not None and c.name in seen:
            raise ScenarioError(source, f"changes[{i}].name", f"'{c.name}' names another obstacle already")
        seen.add(c.name)
        world = world.after(c)
    return tuple(c for _, _, c in read)
