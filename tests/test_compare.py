"""`wavewarp compare`: the classical planners bound the learned ones from below, every method
says when a pair cannot be joined, and the JSON carries the keys docs/compare.md documents."""

import json
from pathlib import Path

import numpy as np
import pytest

import wavewarp
from wavewarp.world.arena_generators import scenario_text
from wavewarp.reference.generated_arenas import room_with_pillars
from wavewarp.world.arena import Arena
from wavewarp.cli import main
from wavewarp.compare import METHODS, ROW_KEYS, SUMMARY_KEYS, Comparison
from wavewarp.reference.queries import Query, random_queries, scenario_queries
from wavewarp.world.scenario import load_scenario, parse_scenario
from wavewarp.phases.svf_path import SvfFollower

DATA = Path(__file__).parent / "data"
PAGE = Path(__file__).parents[1] / "docs" / "compare.md"
CELL = 0.01
"""The reference raster's cell here: coarser than the default, so the tests take seconds."""


def pillars():
    arena, target, starts = room_with_pillars(seed=5)
    text = scenario_text("pillars", arena, target, starts[:1], seed=9) + "[cells]\ncell_count = 700\n"
    return parse_scenario(text, "pillars")


@pytest.fixture(scope="module", params=["tiny", "pillars"])
def compared(request):
    """Every scenario query and four random pairs, by every method."""
    scenario = load_scenario(DATA / "tiny.toml") if request.param == "tiny" else pillars()
    net = wavewarp.build(scenario)
    comparison = Comparison(net, None, CELL)
    queries = scenario_queries(scenario, comparison.raster_graph) + random_queries(scenario, 4, 3, net.spacing)
    return net, [comparison.run(k, q) for k, q in enumerate(queries)]


def by_method(result):
    return {r["method"]: r for r in result.rows}


def test_dijkstra_on_the_synapse_graph_is_no_shorter_than_the_geodesic(compared):
    net, results = compared
    for res in results:
        rows = by_method(res)
        graph, geo = rows["synapse-dijkstra"]["path_length"], rows["geodesic"]["path_length"]
        assert graph is not None and geo is not None and np.isfinite(graph) and np.isfinite(geo)
        # the raster metric is at most 0.5 % long, and each end hops up to a cell diagonal
        assert graph >= geo / 1.005 - 2 * np.sqrt(2) * CELL
        assert rows["synapse-dijkstra"]["ratio"] == pytest.approx(graph / rows["synapse-dijkstra"]["geodesic_length"])


def test_every_ratio_is_over_the_exact_geodesic_that_a_run_uses(compared):
    """One reference for `compare` and a run's accuracy.path_ratio: the same plan gets the same
    ratio from both, and the raster geodesic's own ratio is its small error, not a bound below 1."""
    from wavewarp.reference.accuracy import exact_geodesic, plan_accuracy

    net, results = compared
    exact = exact_geodesic(net.scenario.arena)
    for res in results:
        rows = by_method(res)
        g = exact.distance(res.query.start, res.query.target)
        for m in METHODS:
            assert rows[m]["geodesic_length"] == pytest.approx(g)
            if rows[m]["reached"]:
                assert rows[m]["ratio"] == pytest.approx(rows[m]["path_length"] / g)
        assert 0.99 < rows["geodesic"]["ratio"] < 1.03  # the raster of CELL: a little long, never far below 1
    q = results[0].query
    plan = net.plan(targets=[q.target], starts=[q.start])
    assert plan.outcomes == ["reached"]  # guard: a ratio to compare
    assert plan_accuracy(plan.result)["path_ratio"][0] == pytest.approx(by_method(results[0])["wavewarp"]["ratio"],
                                                                        rel=1e-5)


def test_the_graph_path_crosses_explored_synapses_only(compared):
    net, results = compared
    edges = {(int(p), post) for post, row in enumerate(net.synapses) for p in row if p >= 0}
    cell_of = {tuple(np.asarray(x, float)): k for k, x in enumerate(net.positions)}
    for res in results:
        inner = [cell_of[tuple(p)] for p in res.paths["synapse-dijkstra"][1:-1]]
        assert len(inner) >= 2  # guard: a chain, not one cell
        # walked from the start back to the target: each hop runs against one synapse pre -> post
        assert all((b, a) in edges for a, b in zip(inner[:-1], inner[1:]))


def test_every_path_runs_from_the_start_to_the_target(compared):
    net, results = compared
    for res in results:
        for m in METHODS:
            if by_method(res)[m]["reached"]:
                p = res.paths[m]
                assert np.allclose(p[0], res.query.start) and np.allclose(p[-1], res.query.target)
                assert by_method(res)[m]["path_length"] == pytest.approx(
                    np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def test_a_pair_across_two_rooms_is_unreachable_by_every_method():
    net = wavewarp.build(DATA / "two-rooms.toml")
    comparison = Comparison(net, None, CELL)
    queries = scenario_queries(net.scenario, comparison.raster_graph)
    near, far = (by_method(comparison.run(k, q)) for k, q in enumerate(queries))
    assert all(near[m]["reached"] for m in ("synapse-dijkstra", "geodesic"))  # guard: the near room is joined
    for m in METHODS:
        assert far[m]["outcome"] == "unreachable" and not far[m]["reached"]
        assert far[m]["path_length"] is None and far[m]["ratio"] is None


def test_scenario_queries_go_to_the_best_target():
    text = (DATA / "tiny.toml").read_text().replace(
        "[[starts]]", "[[targets]]\nposition = [0.85, 0.2]\nreward = 1.0\n\n[[starts]]")
    text = text.replace("position = [0.15, 0.7]", "position = [0.15, 0.7]\nreward = 1.0")
    from wavewarp.reference.geodesic import raster_graph

    sc = parse_scenario(text, "two targets")
    graph = raster_graph(sc.arena, CELL)
    assert np.allclose(scenario_queries(sc, graph)[0].target, [0.85, 0.2])  # the near one, rewards equal
    # the near one worth 0.9 less: a cost of 0.9 / 0.5 = 1.8 beats the ~1.0 longer way to the far one
    dearer = parse_scenario(text.replace("reward = 1.0\n\n[[starts]]", "reward = 0.1\n\n[[starts]]")
                            + "\n[wave]\nreward_cost = 0.5\n", "far")
    assert np.allclose(scenario_queries(dearer, graph)[0].target, [0.15, 0.7])  # the near one is worth less


def test_random_pairs_lie_in_free_space_away_from_walls():
    sc = parse_scenario((DATA / "two-rooms.toml").read_text(), "two-rooms")
    qs = random_queries(sc, 30, 7, 0.03)
    points = np.array([p for q in qs for p in (q.start, q.target)])
    assert len(qs) == 30 and sc.arena.contains(points).all()
    assert (points[:, 0] < 0.6).all()  # only the explored room, the target's
    assert (points.min(axis=0) >= 0.03).all() and (points[:, 1] <= 0.5 - 0.03).all()
    again = random_queries(sc, 30, 7, 0.03)
    assert all(np.array_equal(a.start, b.start) and np.array_equal(a.target, b.target) for a, b in zip(qs, again))


def test_svf_readout_follows_a_known_field():
    square = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    g = (np.arange(20) + 0.5) / 20
    positions = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    target, start = np.array([0.8, 0.7]), np.array([0.1, 0.2])
    towards = target - positions
    fired = np.zeros(len(positions))
    follower = SvfFollower(positions, towards, fired, square.fine_raster, 0.05)
    got = follower.follow(start, target, 0.1, 10.0)
    assert got.outcome == "reached"
    length = np.linalg.norm(np.diff(got.path, axis=0), axis=1).sum()
    straight = np.linalg.norm(target - start)
    assert straight - 0.1 - 0.0125 <= length <= 1.01 * straight
    into_wall = SvfFollower(positions, np.tile([-1.0, 0.0], (len(positions), 1)), fired, square.fine_raster, 0.05)
    assert into_wall.follow(start, target, 0.1, 10.0).outcome == "stuck"
    silent = SvfFollower(positions, towards, np.full(len(positions), np.nan), square.fine_raster, 0.05)
    assert silent.follow(start, target, 0.1, 10.0).outcome == "unreachable"


def test_cli_writes_the_documented_json_and_figure(tmp_path):
    net = wavewarp.build(DATA / "tiny.toml")
    net.save(tmp_path / "net.npz")
    out = tmp_path / "cmp"
    assert main(["compare", str(DATA / "tiny.toml"), "--network", str(tmp_path / "net.npz"), "--out", str(out),
                 "--pairs", "2", "--quiet"]) == 0
    doc = json.loads((out / "compare.json").read_text())
    assert (out / "compare.png").stat().st_size > 0
    assert sorted(doc["summary"]) == sorted(METHODS)
    assert len(doc["rows"]) == 3 * len(METHODS)  # the scenario's start and two pairs
    for row in doc["rows"]:
        assert set(row) == set(ROW_KEYS)
    for m in METHODS:
        assert set(doc["summary"][m]) == set(SUMMARY_KEYS)
        assert doc["summary"][m]["queries"] == 3
    assert doc["summary"]["wavewarp"]["prepare_seconds"] is None  # loaded: exploration paid elsewhere
    section = PAGE.read_text()
    for key in (*ROW_KEYS, *SUMMARY_KEYS, *METHODS):
        assert f"`{key}`" in section, key


def test_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text((DATA / "tiny.toml").read_text() + "\n[navigate]\nno_such_key = 1\n")
    assert main(["compare", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert main(["compare", str(DATA / "tiny.toml"), "--out", str(tmp_path / "out"), "--pairs", "-1"]) == 2
    other = tmp_path / "other.npz"
    wavewarp.build(DATA / "two-rooms.toml").save(other)
    assert main(["compare", str(DATA / "tiny.toml"), "--out", str(tmp_path / "out"), "--network", str(other)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 3 and all(line.startswith("wavewarp: ") for line in lines)
    assert not (tmp_path / "out" / "compare.json").exists()


def test_the_table_says_which_reference_its_ratios_are_over_and_which_clock():
    from wavewarp.compare import table

    row = {"queries": 1, "reached": 1, "unreachable": 0, "median_ratio": 1.01, "worst_ratio": 1.02,
           "median_plan_seconds": 0.3, "prepare_seconds": None}
    head, columns, line = table({"wavewarp": row}).splitlines()
    assert "over the exact geodesic" in head and "accuracy.path_ratio" in head and "wall" in head
    assert "wall s/plan" in columns and line.split()[:5] == ["wavewarp", "1/1", "1.010", "1.020", "0.3000"]
