"""Cost regions: the front slows by the factor, the path goes around a costly band when the
detour is cheaper and through it otherwise (judged by a cost-weighted Dijkstra), and costs are
part of the explored state that every plan starts from."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import wavewarp
from wavewarp.world.arena import points_in_polygon
from wavewarp.world.cost import CostMap, CostRegion, SpeedTable
from wavewarp.phases.cost_calibration import SURVIVAL, measure, speed_table
from wavewarp.planner import Planner
from wavewarp.errors import PlanningError
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.outputs.run_dir import summary_dict
from wavewarp.model.params import CostParameters, ModelParameters
from wavewarp.model.ranges import ranges_of
from wavewarp.world.scenario import ScenarioError, load_scenario, parse_scenario

TINY = Path(__file__).parent / "data" / "tiny.toml"
DEAREST = ranges_of(CostParameters)["factor"].hi
"""The largest factor a scenario may give: the detour round the built-in band is cheaper."""
CHEAP = 1.2
"""A factor at which the way through the band is cheaper."""


@pytest.fixture(scope="module")
def band():
    """The built-in cost-band room with 1000 cells, explored once."""
    sc = load_scenario("cost-band")
    sc = dataclasses.replace(sc, params=sc.params.replace(cells={"cell_count": 1000}))
    return wavewarp.build(sc)


def band_costs(net, factor):
    return [{"polygon": net.scenario.costs.regions[0].polygon.tolist(), "factor": factor}]


def inside(path, polygon) -> float:
    """Fraction of a polyline's samples inside `polygon`, the polyline resampled every 0.005."""
    p = np.asarray(path, float)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    at = np.linspace(0.0, s[-1], max(2, int(s[-1] / 0.005)))
    pts = np.stack([np.interp(at, s, p[:, 0]), np.interp(at, s, p[:, 1])], axis=1)
    return float(points_in_polygon(pts, polygon).mean())


def judged(net, factor):
    """The plan under `factor`, and for each start: the trajectory's cost (to the target), the
    optimal cost and the optimal path's share inside the band."""
    plan = net.plan(costs=band_costs(net, factor))
    sc = plan.result.scenario
    field = geodesic_field(sc.arena, sc.target_positions, cost=sc.costs.factor_at, cell=sc.arena.size / 200)
    polygon = sc.costs.regions[0].polygon
    rows = []
    for start, traj in zip(sc.starts, plan.trajectories):
        to_target = np.vstack([traj, sc.target_positions[:1]])
        rows.append(dict(cost=sc.costs.path_cost(to_target), optimal=float(field.at(start[None])[0]),
                         optimal_inside=inside(field.path(start), polygon), inside=inside(traj, polygon)))
    return plan, rows


def test_the_path_goes_around_a_costly_band_when_the_detour_is_cheaper_and_through_it_otherwise(band):
    dear, dear_rows = judged(band, DEAREST)
    cheap, cheap_rows = judged(band, CHEAP)
    assert dear.outcomes == cheap.outcomes == ["reached"] * len(band.scenario.starts)
    for d, c in zip(dear_rows, cheap_rows):
        assert d["optimal_inside"] < 0.02 and c["optimal_inside"] > 0.2  # guard: the reference goes round, then through
        assert d["inside"] < 0.02, d  # around
        assert c["inside"] > 0.2, c  # through
        assert d["cost"] <= 1.25 * d["optimal"] and c["cost"] <= 1.25 * c["optimal"]
    # under the dear band, the way through (the cheap plan's paths) would have cost more
    costs = CostMap((CostRegion(band.scenario.costs.regions[0].polygon, DEAREST),))
    for d, traj in zip(dear_rows, cheap.trajectories):
        assert d["cost"] < costs.path_cost(np.vstack([traj, band.scenario.target_positions[:1]]))


def test_the_front_slows_by_the_factor_in_a_costly_band(band):
    """A band across the whole room: the first spikes in its middle are spread out by the factor."""
    x, y = band.positions.T
    across = [[0.55, 0.0], [1.05, 0.0], [1.05, 1.0], [0.55, 1.0]]
    middle = (x > 0.65) & (x < 0.95) & (np.abs(y - 0.65) < 0.2)

    def ms_per_unit(factor):
        first = band.plan(starts=[[0.2, 0.65]], costs=[{"polygon": across, "factor": factor}]).first_spike_ms
        ok = middle & np.isfinite(first)
        assert ok.sum() > 50
        return -np.polyfit(x[ok], first[ok], 1)[0]

    free = ms_per_unit(1.0)
    for factor in (1.6, DEAREST):
        assert 0.85 * factor <= ms_per_unit(factor) / free <= 1.1 * factor


def test_the_stored_calibration_matches_a_fresh_measurement():
    table = speed_table(ModelParameters())
    scales = (1.0, 0.7, table.scale[-1])
    fresh = measure(ModelParameters(), scales=scales, seeds=(1,), make_planner=Planner)
    stored = np.interp(scales[1:], table.scale[::-1], table.speed[::-1])
    np.testing.assert_allclose(fresh.speed[0, 1:], stored, atol=0.06)
    assert (fresh.reached[0] >= SURVIVAL).all()  # the weakest scale of the table still carries a front


def test_weight_scale_inverts_the_speed_table():
    table = speed_table(ModelParameters())
    assert isinstance(table, SpeedTable) and table.max_factor >= DEAREST
    for s, v in zip(table.scale, table.speed):
        assert np.isclose(table.weight_scale(1.0 / v), s)
    scales = table.weight_scale(np.linspace(1.0, DEAREST, 20))
    assert np.all(np.diff(scales) < 0) and scales[0] == 1.0
    with pytest.raises(PlanningError, match="cost factor"):
        table.weight_scale(table.max_factor * 1.01)


def test_costs_are_the_state_every_plan_starts_from(band):
    explored = band.explored_weights
    plan = band.plan(costs=band_costs(band, DEAREST))
    w = band._planner.sheet.network.synapses.w_explored.numpy().reshape(explored.shape)
    inside_band = band.scenario.costs.factor_at(band.positions) > 1
    s = speed_table(band.scenario.params).weight_scale(DEAREST)
    np.testing.assert_allclose(w[inside_band], explored[inside_band] * s, rtol=1e-6)
    np.testing.assert_array_equal(w[~inside_band], explored[~inside_band])
    assert inside_band.sum() > 100  # guard: the band holds cells
    again = (band.plan(costs=band_costs(band, CHEAP)), band.plan(costs=band_costs(band, DEAREST)))[1]
    for a, b in zip(plan.trajectories, again.trajectories):
        np.testing.assert_array_equal(a, b)


CORNER = "\n[[costs]]\npolygon = [[0.0, 0.0], [0.3, 0.0], [0.3, 0.3], [0.0, 0.3]]\nfactor = 2.0\n"
"""A costly corner of the tiny room, off the route from its start to its target."""


def test_a_costly_region_off_the_route_leaves_navigation_alone():
    free = wavewarp.build(TINY)
    plan = free.plan()
    costly = free.plan(costs=parse_scenario(TINY.read_text() + CORNER).costs)
    assert plan.outcomes == costly.outcomes == ["reached"]
    lengths = [np.linalg.norm(np.diff(t, axis=0), axis=1).sum() for t in (plan.trajectories[0], costly.trajectories[0])]
    assert abs(lengths[1] - lengths[0]) <= 0.05 * lengths[0]


def test_a_saved_network_keeps_or_re_derives_its_costs(tmp_path):
    text = TINY.read_text()
    costly = parse_scenario(text + CORNER, str(TINY))
    net = wavewarp.build(costly)
    net.save(tmp_path / "net.npz")
    first = net.plan()
    loaded = wavewarp.load(tmp_path / "net.npz")
    np.testing.assert_array_equal(loaded.plan().trajectories[0], first.trajectories[0])
    # costs come after exploration: a network explored without them takes a scenario's costs
    wavewarp.build(parse_scenario(text, str(TINY))).save(tmp_path / "free.npz")
    reused = wavewarp.load(tmp_path / "free.npz", scenario=costly)
    np.testing.assert_array_equal(reused.plan().trajectories[0], first.trajectories[0])
    np.testing.assert_array_equal(reused.plan().first_spike_ms, first.first_spike_ms)


def test_the_summary_lists_the_costs(band):
    plan = band.plan(costs=band_costs(band, CHEAP))
    (entry,) = summary_dict(plan.result)["arena"]["costs"]
    assert entry["factor"] == CHEAP and entry["polygon"] == band_costs(band, CHEAP)[0]["polygon"]
    assert 0 < entry["weight_scale"] < 1
    assert summary_dict(wavewarp.build(TINY).plan().result)["arena"]["costs"] == []


@pytest.mark.parametrize("entry, key, words", [
    ("polygon = [[0, 0], [1, 0], [1, 1]]\nfactor = 9.0", "costs[0].factor", "at most"),
    ("polygon = [[0, 0], [1, 0], [1, 1]]\nfactor = 0.5", "costs[0].factor", "at least 1"),
    ('polygon = [[0, 0], [1, 0], [1, 1]]\nfactor = "dear"', "costs[0].factor", "number"),
    ("polygon = [[0, 0], [1, 0], [1, 1]]", "costs[0].factor", "missing"),
    ("factor = 2.0", "costs[0].polygon", "missing"),
    ("polygon = [[0, 0], [1, 1], [1, 0], [0, 1]]\nfactor = 2.0", "costs[0].polygon", "intersects itself"),
    ("polygon = [[0, 0], [1, 0]]\nfactor = 2.0", "costs[0].polygon", "at least 3"),
    ("polygon = [[0, 0], [1, 0], [1, 1]]\nfactor = 2.0\ncolour = 1", "costs[0].colour", "unknown key"),
])
def test_bad_costs_name_the_key(entry, key, words):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(TINY.read_text() + "\n[[costs]]\n" + entry + "\n", "x.toml")
    assert e.value.key == key and words in e.value.problem


def test_costs_must_be_tables():
    with pytest.raises(ScenarioError, match="costs"):
        parse_scenario('costs = [1]\n' + TINY.read_text(), "x.toml")


def test_a_run_records_and_draws_its_costs(tmp_path):
    import json

    from rerun.chunk import RrdReader

    from wavewarp.cli import main

    scenario = tmp_path / "corner.toml"
    scenario.write_text(TINY.read_text() + CORNER)
    assert main(["run", str(scenario), "--out", str(tmp_path / "run"), "--figures", "--quiet"]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert [c["factor"] for c in summary["arena"]["costs"]] == [2.0]
    strips = [c for c in RrdReader(str(tmp_path / "run" / "recording.rrd")).stream().collect().stream()
              if str(c.entity_path) == "/arena/costs"]
    assert len(strips) == 1
    assert (tmp_path / "run" / "figures" / "trajectories.png").is_file()


def test_figures_hatch_the_costly_regions():
    from wavewarp.outputs.drawing import draw_costs, pyplot

    plt = pyplot()
    fig, ax = plt.subplots()
    draw_costs(ax, [{"polygon": [[0, 0], [0.3, 0], [0.3, 0.3]], "factor": 2.0}, {"image": "c.pgm", "max_factor": 2.0}])
    assert len(ax.patches) == 1 and ax.patches[0].get_hatch() == "//"
    assert [t.get_text() for t in ax.texts] == ["x2"]
    plt.close(fig)


# ---- a map's cost image ----------------------------------------------------------------------
def map_with_cost_image(folder: Path, grey: np.ndarray, extra: str = "") -> Path:
    """A walled 16 x 10 room as a .map, the cost image `grey` beside it, and a scenario."""
    from wavewarp.world.maps import write_movingai

    free = np.ones((10, 16), bool)
    free[0], free[-1], free[:, 0], free[:, -1] = False, False, False, False
    write_movingai(folder / "room.map", free)
    h, w = grey.shape
    (folder / "cost.pgm").write_text(f"P2\n{w} {h}\n255\n" + "\n".join(" ".join(str(int(v)) for v in r) for r in grey))
    text = (f'name = "m"\nseed = 2\n[arena]\nmap = "room.map"\ncost = "cost.pgm"\n{extra}\n[[targets]]\n'
            'position = [13.5, 5.0]\n[[starts]]\nposition = [2.5, 5.0]\n[cells]\ncell_count = 400\n')
    (folder / "s.toml").write_text(text)
    return folder / "s.toml"


def stripe() -> np.ndarray:
    grey = np.full((10, 16), 255)
    grey[:, 7:9] = 0  # the dearest
    grey[1, 2] = 51  # one pixel of 4/5 the darkness, in the second row from the top
    return grey


def test_a_cost_image_maps_grey_to_factors_cell_by_cell(tmp_path):
    from wavewarp.world.cost_image import grey_to_factor

    sc = load_scenario(map_with_cost_image(tmp_path, stripe()))
    rows, cols = np.mgrid[0:10, 0:16]
    centres = np.stack([cols.ravel() + 0.5, 10 - 1 - rows.ravel() + 0.5], axis=1)  # the map convention
    np.testing.assert_allclose(sc.costs.factor_at(centres), grey_to_factor(stripe(), DEAREST).ravel())
    assert sc.costs.factor_at([[2.5, 8.5]])[0] == pytest.approx(1 + 0.8 * (DEAREST - 1))
    half = load_scenario(map_with_cost_image(tmp_path, stripe(), "cost_max = 2.0"))
    assert half.costs.factor_at([[7.5, 5.0]])[0] == pytest.approx(2.0)


def test_a_cost_image_weakens_its_cells_and_travels_with_a_saved_network(tmp_path):
    source = map_with_cost_image(tmp_path, stripe())
    net = wavewarp.build(source)
    w = net._planner.sheet.network.synapses.w_explored.numpy().reshape(net.explored_weights.shape)
    dark = (net.positions[:, 0] > 7.05) & (net.positions[:, 0] < 8.95)
    assert dark.sum() > 10 and (net.explored_weights[dark] > 0).any()  # guard: the stripe holds cells
    s = speed_table(net.scenario.params).weight_scale(DEAREST)
    np.testing.assert_allclose(w[dark], net.explored_weights[dark] * s, rtol=1e-6)
    first = net.plan()
    net.save(tmp_path / "net.npz")
    (tmp_path / "cost.pgm").unlink()  # the saved network holds the image
    loaded = wavewarp.load(tmp_path / "net.npz")
    np.testing.assert_array_equal(loaded.plan().first_spike_ms, first.first_spike_ms)
    assert summary_dict(first.result)["arena"]["costs"] == [{"image": "cost.pgm", "max_factor": DEAREST,
                                                             "weight_scale": pytest.approx(s)}]


@pytest.mark.parametrize("grey, extra, key, words", [
    (np.full((9, 16), 255), "", "arena.cost", "the map has 10 rows of 16 cells"),
    (None, "", "arena.cost", "no such cost image"),
    (np.full((10, 16), 255), "cost_max = 9.0", "arena.cost_max", "at most"),
    (np.full((10, 16), 255), "cost_mx = 2.0", "arena.cost_mx", "did you mean"),
])
def test_bad_cost_images_name_the_key(tmp_path, grey, extra, key, words):
    source = map_with_cost_image(tmp_path, np.full((10, 16), 255) if grey is None else grey, extra)
    if grey is None:
        (tmp_path / "cost.pgm").unlink()
    with pytest.raises(ScenarioError) as e:
        load_scenario(source)
    assert e.value.key == key and words in e.value.problem


def test_a_cost_image_needs_a_map():
    with pytest.raises(ScenarioError) as e:
        parse_scenario(TINY.read_text().replace("[arena]\n", '[arena]\ncost = "c.pgm"\n'), "x.toml")
    assert e.value.key == "arena.cost" and "unknown key" in e.value.problem
