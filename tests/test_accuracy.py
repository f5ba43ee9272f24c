"""summary.json's `accuracy` against the test's own computation from svf.npz and the
trajectories: another raster for the geodesic, wall distances from densely sampled walls, and
the exact any-angle geodesic on a map."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wavewarp.reference.accuracy import wall_distance
from wavewarp.world.arena import Arena
from wavewarp.reference.evaluation import angle_errors
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.world.map_arena import MapArena
from wavewarp.world.maps import OccupancyGrid
from wavewarp.outputs.run_dir import arena_from_summary, write_outputs
from wavewarp.planner import Planner
from wavewarp.world.scenario import parse_scenario

L_ROOM = """name = "l-room"
seed = 11
[arena]
free = [[[0.0, 0.0], [1.0, 0.0], [1.0, 0.3], [0.0, 0.3]], [[0.0, 0.0], [0.3, 0.0], [0.3, 0.8], [0.0, 0.8]]]
obstacles = [[[0.55, 0.1], [0.65, 0.1], [0.65, 0.2], [0.55, 0.2]]]
[[targets]]
position = [0.15, 0.7]
[[starts]]
position = [0.9, 0.15]
[[starts]]
position = [0.15, 0.1]
[cells]
cell_count = 600
"""

RING = ["@@@@@@@@@@@@", "@..........@", "@..........@", "@..@@@@@@..@", "@..@@@@@@..@", "@..........@",
        "@..........@", "@@@@@@@@@@@@"]


def ring_arena() -> MapArena:
    return MapArena(OccupancyGrid(np.array([[c == "." for c in row] for row in RING]), 1.0, (0.0, 0.0)), "ring")


def written_run(tmp_path_factory, scenario):
    out = tmp_path_factory.mktemp(scenario.name)
    write_outputs(out, Planner(scenario, device="cpu").run())
    return json.loads((out / "summary.json").read_text()), dict(np.load(out / "svf.npz"))


@pytest.fixture(scope="module")
def polygon_run(tmp_path_factory):
    return written_run(tmp_path_factory, parse_scenario(L_ROOM, "l-room"))


@pytest.fixture(scope="module")
def map_run(tmp_path_factory):
    text = ('name = "ring"\nseed = 3\n[arena]\nmap = "ring.map"\n[[targets]]\nposition = [1.5, 6.0]\n'
            "[[starts]]\nposition = [10.5, 1.5]\n[cells]\ncell_count = 400\n")
    return written_run(tmp_path_factory, parse_scenario(text, "ring", arena=ring_arena()))


def sampled_walls(arena) -> np.ndarray:
    """Points every 1/2000 of the arena along every polygon edge (or map outline), kept where
    free space lies on one side only: edges inside the union of free polygons are no walls."""
    step = arena.size / 2000
    segments = arena.outline() if isinstance(arena, MapArena) else [np.vstack([p, p[:1]]) for p in
                                                                    (*arena.free, *arena.obstacles)]
    points, normals = [], []
    for line in segments:
        for a, b in zip(line[:-1], line[1:]):
            n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
            points.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
            normals.append(np.repeat([[a[1] - b[1], b[0] - a[0]]], n, axis=0) / np.linalg.norm(b - a))
    points, normals = np.concatenate(points), np.concatenate(normals)
    if isinstance(arena, MapArena):
        return points
    eps = 1e-6 * arena.size
    return points[arena.contains(points + eps * normals) != arena.contains(points - eps * normals)]


def own_accuracy(summary: dict, svf: dict) -> dict:
    """The accuracy numbers, computed here from the run's files alone."""
    arena = arena_from_summary(summary)
    h = summary["cell_spacing"]
    pos, vec, first = svf["positions"], svf["vectors"], svf["first_spike_ms"]
    target = np.array(summary["targets"])
    field = geodesic_field(arena, target, cell=arena.size / 500)  # a raster of its own
    d = field.at(pos)
    ok = np.isfinite(d) & np.isfinite(first)
    err = np.full(len(pos), np.nan)
    away = np.isfinite(d) & (d > 3 * h)
    err[away] = angle_errors(vec[away], field.direction(pos[away]))
    walls, _ = cKDTree(sampled_walls(arena)).query(pos)
    scored = np.isfinite(err)
    at_wall = scored & (walls <= 2 * h)
    ratios = []
    for t in summary["trials"]:
        traj = np.array(t["trajectory"])
        if t["reached_target"] is None:
            ratios.append(None)
            continue
        goal = target[t["reached_target"]]
        length = np.linalg.norm(np.diff(traj, axis=0), axis=1).sum() + np.linalg.norm(traj[-1] - goal)
        ratios.append(length / field.at(traj[:1])[0])
    return {"first_spike_r": np.corrcoef(d[ok], first[ok])[0, 1], "svf_angle_median_deg": np.median(err[scored]),
            "svf_angle_p90_deg": np.percentile(err[scored], 90), "svf_angle_wall_median_deg": np.median(err[at_wall]),
            "path_ratio": ratios, "wall_cells": int(at_wall.sum())}


@pytest.mark.parametrize("which", ["polygon_run", "map_run"])
def test_summary_accuracy_agrees_with_an_own_computation(which, request):
    summary, svf = request.getfixturevalue(which)
    got, want = summary["accuracy"], own_accuracy(summary, svf)
    assert want["wall_cells"] >= 20  # the wall score is over a real set of cells
    assert got["first_spike_r"] == pytest.approx(want["first_spike_r"], abs=0.003)
    # the two references' directions differ by themselves: on the ring map, a median of 0.8 deg per
    # cell (90th percentile 3.8 deg) between the summary's raster (h / 3) and this one (size / 500),
    # which moved the median error by 1.1 deg with the defaults of 2026-12-14
    assert got["svf_angle_median_deg"] == pytest.approx(want["svf_angle_median_deg"], abs=1.5)
    assert got["svf_angle_p90_deg"] == pytest.approx(want["svf_angle_p90_deg"], abs=2.5)
    assert got["svf_angle_wall_median_deg"] == pytest.approx(want["svf_angle_wall_median_deg"], abs=1.5)
    assert got["svf_wall_cells"] == pytest.approx(want["wall_cells"], rel=0.05)
    assert len(got["path_ratio"]) == len(summary["trials"])
    for mine, theirs in zip(got["path_ratio"], want["path_ratio"]):
        assert (mine is None) == (theirs is None)
        if mine is not None:
            assert mine == pytest.approx(theirs, rel=0.005)


@pytest.mark.parametrize("which", ["polygon_run", "map_run"])
def test_the_reference_costs_a_small_part_of_the_run(which, request):
    summary, _ = request.getfixturevalue(which)
    assert summary["accuracy"]["seconds"] < 0.25 * sum(summary["phase_seconds"].values())


def test_wall_distance_is_exact_on_polygons_and_maps():
    room = Arena.from_lists([[[0, 0], [2, 0], [2, 1], [0, 1]]], [[[0.8, 0.4], [1.2, 0.4], [1.2, 0.6], [0.8, 0.6]]])
    pts = np.array([[0.1, 0.5], [1.0, 0.3], [0.5, 0.5], [1.5, 0.9], [0.7, 0.3]])
    np.testing.assert_allclose(wall_distance(room, pts), [0.1, 0.1, 0.3, 0.1, np.hypot(0.1, 0.1)], atol=1e-12)
    # a T of two overlapping rectangles: the edges inside the union are no walls
    tee = Arena.from_lists([[[0, 0.8], [1, 0.8], [1, 1], [0, 1]], [[0.4, 0], [0.6, 0], [0.6, 0.8], [0.4, 0.8]]])
    pts = np.array([[0.5, 0.8], [0.5, 0.75], [0.45, 0.85], [0.2, 0.85]])
    np.testing.assert_allclose(wall_distance(tee, pts), [0.1, 0.1, np.hypot(0.05, 0.05), 0.05], atol=1e-12)
    ring = ring_arena()  # map cell (col, row from the bottom) is free where RING[7 - row][col] == "."
    pts = np.array([[1.5, 1.5], [2.5, 2.0], [5.0, 2.2], [2.9, 3.5]])
    np.testing.assert_allclose(wall_distance(ring, pts), [0.5, 1.0, 0.8, 0.1], atol=1e-12)


def test_the_accuracy_experiment_writes_its_table_and_figure(tmp_path):
    """Two scenarios, a polygon file and a map, with a parameter set on both."""
    import subprocess
    import sys
    from pathlib import Path

    from wavewarp.world.maps import write_movingai

    write_movingai(tmp_path / "ring.map", np.array([[c == "." for c in row] for row in RING]))
    (tmp_path / "ring.toml").write_text('name = "ring"\nseed = 3\n[arena]\nmap = "ring.map"\n[[targets]]\n'
                                        'position = [1.5, 6.0]\n[[starts]]\nposition = [10.5, 1.5]\n[cells]\n'
                                        'cell_count = 300\n')
    tiny = Path(__file__).parent / "data" / "tiny.toml"
    out = tmp_path / "exp"
    r = subprocess.run([sys.executable, "-m", "wavewarp", "experiment", "accuracy", str(tiny),
                        str(tmp_path / "ring.toml"), "--set", "explore.partner_reach=4.0", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    result = json.loads((out / "accuracy.json").read_text())
    assert [a["name"] for a in result["arenas"]] == ["tiny", "ring"]
    assert result["overrides"] == {"explore": {"partner_reach": 4.0}}
    for a in result["arenas"]:
        assert a["reached"] == a["trials"] == 1
        assert a["accuracy"]["svf_angle_median_deg"] is not None and len(a["cell_angle_deg"]) == a["cells"]
    assert (out / "accuracy.png").stat().st_size > 0
    assert "tiny: r " in r.stdout and "ring: r " in r.stdout
    bad = subprocess.run([sys.executable, "-m", "wavewarp", "experiment", "accuracy", "no-such-arena", "--out",
                          str(out)], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "generated arenas: spiral" in bad.stderr
