"""Scenarios on maps: the coordinate convention, the place-cell density, and bad maps as one-line
errors with exit status 2."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wavewarp.world.cells import place_cells
from wavewarp.world.map_arena import MapArena
from wavewarp.world.maps import OccupancyGrid, write_movingai
from wavewarp.model.params import PlaceCellParameters
from wavewarp.world.scenario import ScenarioError, load_scenario, parse_scenario

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).parent.parent

RING = ["@@@@@@@@", "@......@", "@.@@@@.@", "@.@..@.@", "@......@", "@@@@@@@@"]


def scenario_text(map_name: str, target="[1.5, 4.5]", start="[6.5, 1.5]", extra="") -> str:
    return (f'name = "m"\nseed = 1\n[arena]\nmap = "{map_name}"\n{extra}\n[[targets]]\nposition = {target}\n'
            f"[[starts]]\nposition = {start}\n")


@pytest.fixture
def ring(tmp_path) -> Path:
    write_movingai(tmp_path / "ring.map", np.array([[c == "." for c in row] for row in RING]))
    return tmp_path


def write(folder: Path, text: str) -> Path:
    p = folder / "s.toml"
    p.write_text(text)
    return p


def test_cell_convention(ring):
    """Column c of row r covers x in [c, c+1) res, y in [H-1-r, H-r) res (plus the origin)."""
    sc = load_scenario(write(ring, scenario_text("ring.map")))
    h, w = len(RING), len(RING[0])
    for res, origin in ((1.0, (0.0, 0.0)), (0.25, (-3.0, 7.5))):
        arena = MapArena(OccupancyGrid(sc.arena.grid.free, res, origin))
        rr, cc = np.mgrid[0:h, 0:w]
        for fx, fy in ((0.5, 0.5), (0.01, 0.01), (0.99, 0.99)):
            pts = np.stack([origin[0] + (cc.ravel() + fx) * res, origin[1] + (h - 1 - rr.ravel() + fy) * res], axis=1)
            np.testing.assert_array_equal(arena.contains(pts), [RING[r][c] == "." for r, c in zip(rr.ravel(), cc.ravel())])
        # the fine raster and the sight raster split cells exactly
        for raster in (arena.fine_raster, arena.sight_raster, arena.raster(res / 3)):
            np.testing.assert_array_equal(raster.is_free(raster.centers().reshape(-1, 2)),
                                          arena.contains(raster.centers().reshape(-1, 2)))
        assert arena.area == pytest.approx(18 * res**2)


def test_ros_origin_and_resolution(tmp_path):
    (tmp_path / "m.pgm").write_text("P2\n3 2\n255\n254 0 254\n254 254 0\n")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.5\norigin: [10.0, -2.0, 0.0]\nnegate: 0\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    sc = parse_scenario(scenario_text("m.yaml", target="[10.25, -1.25]", start="[10.75, -1.75]",
                                      extra="resolution = 0.5"), str(tmp_path / "s.toml"))
    a = sc.arena
    assert a.bounds == (10.0, -2.0, 11.5, -1.0)
    assert a.contains([[10.25, -1.25], [10.75, -1.25], [11.25, -1.25], [11.25, -1.75]]).tolist() == \
        [True, False, True, False]


def test_default_density_puts_two_cells_across_the_narrowest_opening():
    text = scenario_text(str(DATA / "den312d.map"), target="[10.5, 70.5]", start="[40.5, 12.5]")
    sc = parse_scenario(text)
    free = int(sc.arena.mask.sum())
    assert sc.arena.narrowest_opening() == 1
    assert sc.params.cells.cell_count == 4 * free
    assert "2 across the narrowest opening" in sc.cell_note
    cells = place_cells(sc.arena, sc.params.cells, np.random.default_rng(1))
    assert cells.spacing <= 0.5 and sc.arena.contains(cells.positions).all()
    row, col = sc.arena.cell_of(cells.positions)
    covered = np.zeros_like(sc.arena.grid.free)
    covered[row, col] = True
    assert covered.sum() >= 0.99 * free  # the cells cover the free cells
    chosen = parse_scenario(text + "[cells]\nper_map_cell = 1.5\n")
    assert chosen.params.cells.cell_count == int(np.ceil(1.5 * free)) and "per_map_cell" in chosen.cell_note


def test_a_large_map_loads_as_a_raster(tmp_path):
    """512 x 512 cells with 16-cell corridors: no polygons, so it loads in seconds."""
    free = np.zeros((512, 512), bool)
    free[8:-8, 8:24] = True
    free[8:24, 8:-8] = True
    free[8:-8, -24:-8] = True
    write_movingai(tmp_path / "big.map", free)
    sc = load_scenario(write(tmp_path, scenario_text("big.map", target="[16.0, 16.0]", start="[496.0, 16.0]")))
    assert sc.arena.area == free.sum() and sc.params.cells.cell_count == PlaceCellParameters().cell_count  # the default count: no opening needs more
    assert sc.regions[0][0] == sc.regions[1][0]


def cli(*args):
    return subprocess.run([sys.executable, "-m", "wavewarp", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


@pytest.mark.parametrize("case, key", [
    ("start on an obstacle", "starts[0].position"),
    ("missing map", "arena.map"),
    ("missing image", "image"),
    ("too large for the cell budget", "arena.map"),
    ("both counts", "cells.per_map_cell"),
    ("polygons and a map", "arena.free"),
    ("ragged rows", "line 6"),
    ("unknown characters", "line 7"),
    ("missing header", "line 2"),
])
def test_bad_map_scenarios_exit_2(tmp_path, ring, case, key):
    text = scenario_text("ring.map")
    if case == "start on an obstacle":
        text = scenario_text("ring.map", start="[2.5, 3.5]")
    elif case == "missing map":
        text = scenario_text("nowhere.map")
    elif case == "missing image":
        (tmp_path / "m.yaml").write_text("image: gone.pgm\nresolution: 1.0\norigin: [0, 0, 0]\nnegate: 0\n"
                                         "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        text = scenario_text("m.yaml")
    elif case == "too large for the cell budget":
        free = np.ones((1200, 1200), bool)
        free[::2, ::2] = False  # 1-cell openings everywhere: 4 place cells per free cell
        write_movingai(tmp_path / "huge.map", free)
        text = scenario_text("huge.map", start="[7.5, 1.5]")
    elif case == "both counts":
        text = scenario_text("ring.map") + "[cells]\ncell_count = 3000\nper_map_cell = 2.0\n"
    elif case == "polygons and a map":
        text = scenario_text("ring.map", extra="free = [[[0, 0], [1, 0], [1, 1]]]")
    elif case in ("ragged rows", "unknown characters", "missing header"):
        rows = list(RING)
        if case == "ragged rows":
            rows[1] = rows[1][:-1]
        if case == "unknown characters":
            rows[2] = "@.@@?@.@"
        head = "type octile\nmap\n" if case == "missing header" else "type octile\nheight 6\nwidth 8\nmap\n"
        (tmp_path / "bad.map").write_text(head + "\n".join(rows) + "\n")
        text = scenario_text("bad.map")
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    assert key in str(e.value)
    r = cli("check", str(path))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr and key in lines[0]


def test_a_saved_map_network_keeps_its_map(ring, tmp_path):
    import wavewarp

    path = write(ring, scenario_text("ring.map", extra="") + '[cells]\ncell_count = 300\n[explore]\nconnectivity = "knn"\n')
    net = wavewarp.build(str(path))
    net.save(tmp_path / "net.npz")
    (ring / "ring.map").unlink()  # the map travels in the network file
    again = wavewarp.load(tmp_path / "net.npz")
    assert again.scenario.arena.same_as(net.scenario.arena)
    a, b = net.plan(), again.plan()
    np.testing.assert_array_equal(a.trajectories[0], b.trajectories[0])
    assert a.outcomes == b.outcomes == ["reached"]


def test_run_and_figures_of_a_map_run(ring, tmp_path):
    import json

    path = write(ring, scenario_text("ring.map") + '[cells]\ncell_count = 300\n[explore]\nconnectivity = "knn"\n')
    out = tmp_path / "run"
    r = cli("run", str(path), "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    arena = json.loads((out / "summary.json").read_text())["arena"]
    assert arena["map"]["rows"] == RING and arena["free"] == []
    assert (out / "recording.rrd").stat().st_size > 0
    r = cli("figures", str(path), "--run", str(out), "--out", str(tmp_path / "fig"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig" / "overview.png").is_file()


def test_a_sweep_over_a_map_scenario_keys_the_map(ring):
    from wavewarp.sweep_spec import load_spec

    write(ring, scenario_text("ring.map"))
    (ring / "spec.toml").write_text('scenario = "s.toml"\nseeds = [1]\nmetrics = ["wave.fired_fraction"]\n'
                                    '[axes]\n"navigate.drive" = [20.0, 24.0]\n')
    spec = load_spec(ring / "spec.toml")
    points = spec.points()
    scenarios = [spec.scenario(p) for p in points]
    assert all(isinstance(s.arena, MapArena) for s in scenarios)
    key = spec.exploration_key(scenarios[0])
    assert key == spec.exploration_key(scenarios[1])  # navigation does not change the network
    rows = list(RING)
    rows[1] = "@..@...@"
    write_movingai(ring / "ring.map", np.array([[c == "." for c in r] for r in rows]))
    assert spec.exploration_key(spec.scenario(points[0])) != key  # another map, another network
