"""The geodesic reference itself, against distances known in closed form."""

import numpy as np

from wavewarp.world.arena import Arena
from wavewarp.reference.geodesic import geodesic_field, raster_graph


def test_open_square_gives_euclidean_distance():
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    src = np.array([[0.2, 0.3]])
    field = geodesic_field(arena, src)
    pts = np.random.default_rng(0).uniform(0.05, 0.95, size=(200, 2))
    d = field.at(pts)
    exact = np.linalg.norm(pts - src, axis=1)
    assert np.all(np.abs(d - exact) <= 0.01 * exact + 3 * arena.fine_raster.cell)


def test_l_shape_goes_round_the_corner():
    # L: the inner corner at (0.3, 0.3); from the top arm to the right arm the path bends there
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 1], [0, 1]]])
    a, b, corner = np.array([0.15, 0.9]), np.array([0.9, 0.15]), np.array([0.3, 0.3])
    field = geodesic_field(arena, a[None])
    exact = np.linalg.norm(corner - a) + np.linalg.norm(b - corner)
    assert abs(field.at(b[None])[0] - exact) <= 0.01 * exact
    assert field.at(b[None])[0] > np.linalg.norm(b - a) * 1.05  # not through the wall


def test_direction_points_down_the_distance():
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    src = np.array([[0.5, 0.5]])
    field = geodesic_field(arena, src)
    pts = np.array([[0.8, 0.5], [0.5, 0.1], [0.2, 0.8]])
    want = (src - pts) / np.linalg.norm(src - pts, axis=1, keepdims=True)
    got = field.direction(pts)
    assert np.all(np.sum(got * want, axis=1) > 0.99)


def test_disconnected_region_is_unreachable():
    arena = Arena.from_lists([[[0, 0], [0.4, 0], [0.4, 1], [0, 1]], [[0.6, 0], [1, 0], [1, 1], [0.6, 1]]])
    field = geodesic_field(arena, np.array([[0.2, 0.5]]))
    assert np.isinf(field.at(np.array([[0.8, 0.5]]))[0])
    assert np.isfinite(field.at(np.array([[0.3, 0.2]]))[0])


def test_path_has_the_field_length_and_stays_free():
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 1], [0, 1]]])
    a, b = np.array([0.15, 0.9]), np.array([0.9, 0.15])
    graph = raster_graph(arena, 0.01)
    field = geodesic_field(arena, a[None], graph=graph)
    path = field.path(b)
    assert np.allclose(path[0], b) and np.allclose(path[-1], a)
    assert np.isclose(np.linalg.norm(np.diff(path, axis=0), axis=1).sum(), field.at(b[None])[0])
    assert all(arena.segment_is_free(p, q) for p, q in zip(path[:-1], path[1:]))
    assert len(path) > 3  # guard: the path bends at the corner, it is no single hop
    np.testing.assert_array_equal(geodesic_field(arena, a[None], cell=0.01).distance, field.distance)


def test_no_path_to_a_disconnected_region():
    arena = Arena.from_lists([[[0, 0], [0.4, 0], [0.4, 1], [0, 1]], [[0.6, 0], [1, 0], [1, 1], [0.6, 1]]])
    field = geodesic_field(arena, np.array([[0.2, 0.5]]), cell=0.02)
    assert field.path([0.8, 0.5]) is None and field.path([0.3, 0.2]) is not None


def test_a_cost_factor_weights_the_distance_through_its_region():
    # a band 0.4 wide across the room at factor 3: straight across, 0.6 of free ground and 0.4 x 3
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    band = lambda p: np.where((p[:, 0] > 0.3) & (p[:, 0] < 0.7), 3.0, 1.0)  # noqa: E731
    a, b = np.array([0.1, 0.5]), np.array([0.9, 0.5])
    field = geodesic_field(arena, a[None], cost=band, cell=0.01)
    assert abs(field.at(b[None])[0] - (0.4 + 0.4 * 3.0)) <= 0.01 * 1.6
    ones = geodesic_field(arena, a[None], cost=lambda p: np.ones(len(p)), cell=0.01)
    np.testing.assert_allclose(ones.distance, geodesic_field(arena, a[None], cell=0.01).distance, rtol=1e-12)


def test_a_dear_region_is_gone_around_when_the_detour_is_cheaper():
    # the band stops at y = 0.3: round its end costs 2 * hypot(0.2, 0.2) + 0.4 < 0.4 + 0.4 * 3
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    band = lambda p: np.where((p[:, 0] > 0.3) & (p[:, 0] < 0.7) & (p[:, 1] > 0.3), 3.0, 1.0)  # noqa: E731
    a, b = np.array([0.1, 0.5]), np.array([0.9, 0.5])
    field = geodesic_field(arena, a[None], cost=band, cell=0.005)
    exact = 2 * np.hypot(0.2, 0.2) + 0.4
    assert abs(field.at(b[None])[0] - exact) <= 0.01 * exact
    assert field.path(b)[:, 1].min() < 0.31  # guard: the path dips to the band's end


def test_polygon_visibility_geodesic_is_exact():
    """Round the corner of an L and past a pillar, and through overlapping free polygons whose
    inner corner lies where their edges cross (no vertex there)."""
    from wavewarp.reference.polygon_reference import PolygonGeodesic

    def length(points):
        return float(np.sum(np.linalg.norm(np.diff(np.array(points, float), axis=0), axis=1)))

    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 1], [0, 1]]],
                             [[[0.5, 0.0], [0.6, 0.0], [0.6, 0.2], [0.5, 0.2]]])
    # via the inner corner, then over the pillar's top corners
    want = length([[0.15, 0.9], [0.3, 0.3], [0.6, 0.2], [0.9, 0.1]])
    assert abs(PolygonGeodesic(arena).distance([0.15, 0.9], [0.9, 0.1]) - want) < 1e-4
    cross = PolygonGeodesic(Arena.from_lists([[[0, 0], [1, 0], [1, 0.2], [0, 0.2]],
                                              [[0.8, 0], [1, 0], [1, 1], [0.8, 1]]]))
    assert abs(cross.distance([0.1, 0.1], [0.9, 0.9]) - length([[0.1, 0.1], [0.8, 0.2], [0.9, 0.9]])) < 1e-4
    assert abs(cross.distance([0.1, 0.1], [0.5, 0.1]) - 0.4) < 1e-12
