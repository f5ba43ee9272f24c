"""Place fields in several environments: exactly one centre per cell in each, in free space, on
a grid whose spacing follows the environment's area, dealt to the cells independently."""

from pathlib import Path

import numpy as np

from wavewarp.world.cells import cell_spacing, environment_cells, place_cells
from wavewarp.world.scenario import load_scenario, parse_scenario

TWO = parse_scenario((Path(__file__).parent / "data" / "two-rooms-envs.toml").read_text())


def test_every_cell_has_one_centre_in_free_space_of_each_environment():
    arenas = [e.arena for e in TWO.environments]
    layouts = environment_cells(arenas, TWO.params.cells, np.random.default_rng(1))
    n = TWO.params.cells.cell_count
    for arena, cells in zip(arenas, layouts):
        assert cells.count == n and arena.contains(cells.positions).all()
        assert abs(cells.spacing / cell_spacing(arena.area, n) - 1) < 0.03
        # a grid, not a cloud: every centre has a neighbour about one spacing away
        d = np.linalg.norm(cells.positions[:, None] - cells.positions[None], axis=-1)
        np.fill_diagonal(d, np.inf)
        assert np.median(d.min(axis=1)) > 0.6 * cells.spacing


def test_the_assignment_to_cells_is_unrelated_between_environments():
    arena = load_scenario("t-maze").arena
    a, b = environment_cells([arena, arena], load_scenario("t-maze").params.cells, np.random.default_rng(2))
    # the same arena twice: the same grid, dealt twice; a cell's two centres are far apart
    gap = np.linalg.norm(a.positions - b.positions, axis=1)
    assert np.median(gap) > 20 * a.spacing
    assert abs(np.corrcoef(a.positions[:, 0], b.positions[:, 0])[0, 1]) < 0.1


def test_one_environment_is_placed_as_before():
    sc = load_scenario("t-maze")
    (only,) = environment_cells([sc.arena], sc.params.cells, np.random.default_rng(5))
    np.testing.assert_array_equal(only.positions, place_cells(sc.arena, sc.params.cells,
                                                              np.random.default_rng(5)).positions)
