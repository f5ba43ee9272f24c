"""The exact map references: segment tests against dense sampling, the any-angle geodesic against
closed forms and the raster Dijkstra, and the kernel's line of sight against the segment test."""

import numpy as np
import pytest
import warp as wp

from wavewarp import kernels as K
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.reference.grid_reference import GridGeodesic, distance_outside, segments_free
from wavewarp.world.map_arena import MapArena
from wavewarp.world.maps import OccupancyGrid


def arena_of(rows: list[str], res=1.0, origin=(0.0, 0.0)) -> MapArena:
    return MapArena(OccupancyGrid(np.array([[c == "." for c in r] for r in rows]), res, origin))


def random_mask(rng, shape=(12, 15), blocked=0.3):
    return rng.random(shape) > blocked


def without_pinches(mask):
    """Free one blocked cell of every 2 x 2 block whose free cells touch only at a corner (the
    raster Dijkstra's diagonal moves pass such pinches)."""
    m = mask.copy()
    while True:
        a, b, c, d = m[:-1, :-1], m[:-1, 1:], m[1:, :-1], m[1:, 1:]
        pinch = (a & d & ~b & ~c) | (b & c & ~a & ~d)
        if not pinch.any():
            return m
        y, x = np.argwhere(pinch)[0]
        m[y, x] = m[y, x + 1] = True


def random_segments(rng, mask, count):
    free = np.argwhere(mask)  # (iy, ix)
    pick = free[rng.integers(len(free), size=(count, 2))]
    a = pick[:, 0, ::-1] + rng.random((count, 2))
    b = pick[:, 1, ::-1] + rng.random((count, 2))
    return a, b


def test_segments_agree_with_dense_sampling():
    rng = np.random.default_rng(3)
    mask = random_mask(rng)
    a, b = random_segments(rng, mask, 3000)
    exact = segments_free(mask, a, b)
    t = np.linspace(0, 1, 4001)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    ix, iy = np.floor(pts[..., 0]).astype(int), np.floor(pts[..., 1]).astype(int)
    sampled = mask[np.clip(iy, 0, mask.shape[0] - 1), np.clip(ix, 0, mask.shape[1] - 1)].all(axis=1)
    assert 0.1 < exact.mean() < 0.9
    assert (exact != sampled).mean() < 0.003  # only grazes shorter than a sample step differ
    assert not (exact & ~sampled).any()  # a segment the exact test passes never meets a blocked sample


def test_walls_pinches_and_grid_lines():
    mask = np.array([[1, 0], [0, 1]], bool)  # a pinch: free cells touch only at (1, 1)
    assert not segments_free(mask, [[0.5, 0.5]], [[1.5, 1.5]])[0]
    open_ = np.ones((2, 2), bool)
    assert segments_free(open_, [[0.5, 0.5]], [[1.5, 1.5]])[0]
    wall = np.array([[1, 1, 1], [0, 0, 1]], bool)  # row 0 (bottom) free, row 1 free only at x = 2
    assert segments_free(wall, [[0.0, 1.0]], [[2.0, 1.0]])[0]  # along the wall's face
    assert not segments_free(wall, [[0.5, 0.5]], [[2.5, 1.9]])[0]


def test_geodesic_closed_forms():
    rows = ["..........", "..........", "....@.....", "....@.....", "....@.....", "....@.....", ".........."]
    g = GridGeodesic(arena_of(rows))
    assert g.distance([1.0, 5.0], [8.0, 5.0]) == pytest.approx(7.0)  # above the wall (y 1..5 is blocked)
    # around the wall (x 4..5, y 1..5): a leg to a corner, along the end, a leg from the other corner
    a, b = np.array([3.5, 3.0]), np.array([5.5, 3.0])
    assert g.distance(a, b) == pytest.approx(np.linalg.norm(a - [4, 1]) + 1.0 + np.linalg.norm(b - [5, 1]))
    pinch = GridGeodesic(arena_of(["..@", "@..", "..."][::1]))
    assert np.isfinite(pinch.distance([0.5, 2.5], [2.5, 0.5]))
    cut = GridGeodesic(arena_of([".@", "@."]))
    assert cut.distance([0.5, 1.5], [1.5, 0.5]) == np.inf


def test_geodesic_matches_the_raster_dijkstra():
    rng = np.random.default_rng(5)
    mask = without_pinches(random_mask(rng, (14, 18), 0.25))
    arena = MapArena(OccupancyGrid(mask[::-1], 0.5, (2.0, -1.0)))
    g = GridGeodesic(arena)
    a, b = random_segments(rng, mask, 12)
    a, b = a * 0.5 + [2.0, -1.0], b * 0.5 + [2.0, -1.0]
    checked = 0
    for p, q in zip(a, b):
        exact = g.distance(p, q)
        approx = float(geodesic_field(arena, q[None], cell=0.5 / 8).at(p[None])[0])
        if np.isfinite(exact):
            assert exact <= approx * 1.001 and approx <= exact * 1.03 + 0.1
            checked += 1
        else:
            assert not np.isfinite(approx) or arena.region_of(p[None])[0] != arena.region_of(q[None])[0]
    assert checked >= 6


def test_distance_outside():
    arena = arena_of(["@@@", "@.@", "@@@"], res=2.0)
    d = distance_outside(arena, [[3.0, 3.0], [1.5, 3.0], [1.0, 1.0]])
    np.testing.assert_allclose(d, [0.0, 0.5, np.hypot(1.0, 1.0)])


@wp.kernel
def sight_of(space: K.FreeSpace, a: wp.array(dtype=wp.vec2), b: wp.array(dtype=wp.vec2),
             out: wp.array(dtype=wp.int32)):
    k = wp.tid()
    out[k] = wp.where(K.in_sight(space, a[k], b[k]), 1, 0)


def test_kernel_line_of_sight_matches_the_exact_test(device):
    rng = np.random.default_rng(9)
    mask = random_mask(rng, (20, 16), 0.2)
    a, b = random_segments(rng, mask, 4000)
    res, origin = 0.25, np.array([-1.0, 3.0])
    with wp.ScopedDevice(device):
        space = K.FreeSpace()
        space.free = wp.array(mask.astype(np.uint8), dtype=wp.uint8)
        space.origin = wp.vec2(*origin.astype(np.float32))
        space.inv_cell = 1.0 / res
        out = wp.zeros(len(a), dtype=wp.int32)
        wp.launch(sight_of, dim=len(a), inputs=[space, wp.array((a * res + origin).astype(np.float32), dtype=wp.vec2),
                                                wp.array((b * res + origin).astype(np.float32), dtype=wp.vec2), out])
        got = out.numpy().astype(bool)
    want = segments_free(mask, a, b)
    assert 0.1 < want.mean() < 0.9
    assert (got != want).mean() < 0.002  # float32 ends of segments that graze a corner
