"""Scenario files: the built-ins load, and every kind of bad input is one clear error."""

import pytest

from wavewarp.world.scenario import ScenarioError, builtin_names, load_scenario, parse_scenario

GOOD = """
name = "box"
seed = 3
[arena]
free = [[[0, 0], [1, 0], [1, 1], [0, 1]]]
obstacles = [[[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]]]
[[targets]]
position = [0.1, 0.1]
[[starts]]
position = [0.9, 0.9]
"""


def test_builtins_load_and_are_valid():
    names = builtin_names()
    assert {"t-maze", "two-bifurcation"} <= set(names)
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name
        assert len(sc.starts) >= 1 and len(sc.targets) >= 1
        assert sc.arena.contains(sc.target_positions).all()


def test_default_is_the_t_maze():
    assert load_scenario(None).name == "t-maze"


def test_overrides_reach_the_parameters():
    sc = parse_scenario(GOOD + "\n[wave]\nnoise = false\n[cells]\ncell_count = 1234\n")
    assert sc.params.wave.noise is False  # the default is true
    assert sc.params.cells.cell_count == 1234
    assert sc.params.navigate == parse_scenario(GOOD).params.navigate


def test_obstacles_are_not_free_space():
    sc = parse_scenario(GOOD)
    assert not sc.arena.contains([[0.5, 0.5]])[0]
    assert sc.arena.contains([[0.2, 0.5]])[0]


@pytest.mark.parametrize(
    "edit, key, words",
    [
        (("seed = 3", "sede = 3"), "sede", "did you mean 'seed'"),
        (("seed = 3", 'seed = "x"'), "seed", "integer"),
        (("seed = 3", "seed = -1"), "seed", "non-negative"),
        (("position = [0.1, 0.1]", "position = [0.1]"), "targets[0].position", "pair"),
        (("position = [0.1, 0.1]", "position = [5.0, 5.0]"), "targets[0].position", "outside the arena (x 0 to 1, y 0 to 1)"),
        (("position = [0.9, 0.9]", "position = [0.5, 0.5]"), "starts[0].position", "not in free space"),
        (("[[0, 0], [1, 0], [1, 1], [0, 1]]", "[[0, 0], [1, 1], [1, 0], [0, 1]]"), "arena.free[0]", "intersects itself"),
        (("[[0, 0], [1, 0], [1, 1], [0, 1]]", "[[0, 0], [1, 0], [2, 0]]"), "arena.free[0]", "degenerate"),
        (("[[0, 0], [1, 0], [1, 1], [0, 1]]", "[[0, 0], [1, 0]]"), "arena.free[0]", "at least 3"),
        (("[[0, 0], [1, 0], [1, 1], [0, 1]]", '[[0, 0], [1, "a"], [1, 1]]'), "arena.free[0][1][1]", "number"),
        (("name = \"box\"", "name = \"\""), "name", "empty"),
        (("obstacles", "obstacle"), "arena.obstacle", "did you mean 'obstacles'"),
    ],
)
def test_bad_input_names_the_key(edit, key, words):
    text = GOOD.replace(*edit, 1)
    with pytest.raises(ScenarioError) as e:
        parse_scenario(text, "f.toml")
    assert e.value.key == key
    assert words in str(e.value)
    assert str(e.value).startswith("f.toml: ")
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    "extra, key",
    [
        ("[neuron]\ndt = 5.0\n", "neuron.dt"),
        ("[neuron]\ndt = -0.1\n", "neuron.dt"),
        ("[cells]\ncell_count = 1.5\n", "cells.cell_count"),
        ("[cells]\ncell_count = 0\n", "cells.cell_count"),
        ("[synapse]\nsummation = \"cubic\"\n", "synapse.summation"),
        ("[stdp]\namplitude_causal = 0.01\n", "stdp.amplitude_causal"),
        ("[wave]\nnoise = 1\n", "wave.noise"),
        ("[navigate]\ndrve = 3.0\n", "navigate.drve"),
        ("[explore]\nconnectivity = \"grid\"\n", "explore.connectivity"),
        ("[wave]\nmax_duration = inf\n", "wave.max_duration"),
    ],
)
def test_bad_parameters_are_rejected(extra, key):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(GOOD + extra, "f.toml")
    assert e.value.key == key


def test_not_toml_and_not_utf8(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("name = \n")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_scenario(p)
    p.write_bytes(b"name = \"\xff\xfe\"\n")
    with pytest.raises(ScenarioError, match="UTF-8"):
        load_scenario(p)


def test_unknown_builtin_suggests_a_name():
    with pytest.raises(ScenarioError, match="did you mean 't-maze'"):
        load_scenario("t-maz")


# ---- strict validation: ranges, budgets, geometry, regions -------------------------------------
import dataclasses  # noqa: E402
import math  # noqa: E402
import typing  # noqa: E402

from wavewarp.model.params import GROUPS, ModelParameters  # noqa: E402
from wavewarp.world.scenario import Scenario  # noqa: E402
from wavewarp.world.record_options import RecordOptions  # noqa: E402
from wavewarp.model.ranges import range_of  # noqa: E402
from wavewarp.world.validation import RANGES  # noqa: E402


def rejects(text, key, words, source="f.toml"):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(text, source)
    msg = str(e.value)
    assert e.value.key == key, msg
    for w in words if isinstance(words, tuple) else (words,):
        assert w in msg, msg
    assert msg.startswith(f"{source}: {key}: ") and "\n" not in msg
    return msg


def parameter_fields():
    """(table, type hint, field) of every field a scenario may set, walked from the dataclasses."""
    defaults = ModelParameters()
    tables = {**{g: type(getattr(defaults, g)) for g in GROUPS}, "record": RecordOptions}
    return [(table, typing.get_type_hints(cls)[f.name], f) for table, cls in tables.items()
            for f in dataclasses.fields(cls)]


NUMERIC = {f"{table}.{f.name}": (kind, f) for table, kind, f in parameter_fields() if kind in (int, float)}


def test_every_numeric_parameter_has_a_range_that_holds_its_default():
    for table, kind, f in parameter_fields():
        accepted = range_of(f)
        if kind not in (int, float):
            assert accepted is None, f"{table}.{f.name} is not a number but declares a range"
            continue
        assert accepted is not None, f"{table}.{f.name} has no range: declare it with param(default, Range(...))"
        assert accepted.problem(f.default) is None, f"{table}.{f.name} default out of range"
        assert math.isfinite(accepted.hi), f"{table}.{f.name} has no upper bound"
        assert RANGES[(table, f.name)] is accepted, f"{table}.{f.name}: validation does not read its range"


def just_outside(accepted, kind) -> list:
    """A value beyond each end of a range: the end itself where it is open."""
    if kind is int:
        return [accepted.lo - (0 if accepted.lo_open else 1), accepted.hi + (0 if accepted.hi_open else 1)]
    lo = accepted.lo if accepted.lo_open else math.nextafter(accepted.lo, -math.inf)
    hi = accepted.hi if accepted.hi_open else math.nextafter(accepted.hi, math.inf)
    return [float(lo), float(hi)]


@pytest.mark.parametrize("key", sorted(NUMERIC))
def test_a_value_just_outside_a_range_is_rejected_naming_its_key(key):
    kind, f = NUMERIC[key]
    accepted = range_of(f)
    assert accepted is not None, f"{key} has no range"
    table = key.split(".")[0]
    for value in just_outside(accepted, kind):
        assert accepted.problem(value) is not None, f"{key}: {value} is inside its range"
        text = repr(int(value)) if kind is int else repr(value)
        rejects(GOOD + f"\n[{table}]\n{f.name} = {text}\n", key, accepted.problem(value))


def test_record_table_sets_recording_options():
    sc = parse_scenario(GOOD + "\n[record]\nadaptation_every_ms = 2.0\nexplore_spikes = false\n")
    assert sc.record.adaptation_every_ms == 2.0 and sc.record.explore_spikes is False
    with pytest.raises(ScenarioError) as e:
        parse_scenario(GOOD + "\n[record]\nrate_bin_ms = 0.0\n", "f.toml")
    assert e.value.key == "record.rate_bin_ms"
    with pytest.raises(ScenarioError, match="did you mean 'spikes'"):
        parse_scenario(GOOD + "\n[record]\nspikez = true\n", "f.toml")


@pytest.mark.parametrize(
    "extra, key, words",
    [
        ("[explore]\ncoverage = 5000.0\n", "explore.coverage", "at most 1000"),
        ("[explore]\nmax_coverage = 4.0\n", "explore.max_coverage", "at least explore.coverage (16)"),
        ("[explore]\nmin_spikes = 1000000\n", "explore.min_spikes", "at most"),
        ("[explore]\nadaptation_scale = -1\n", "explore.adaptation_scale", "must not be negative"),
        ("[wave]\nmax_duration = 1e6\n", "wave.max_duration", ("at most 60000", "a minute")),
        ("[navigate]\ntime_limit = 1e7\n", "navigate.time_limit", ("at most 600000", "ten minutes")),
        ("[navigate]\nsample_every = 10.0\n", "navigate.sample_every", "output contract"),
        ("[inhibition]\ngain = 1e5\n", "inhibition.gain", "at most 1000"),
        ("[inhibition]\ngain = -0.5\n", "inhibition.gain", "must not be negative"),
        ("[synapse]\nactive_fraction = 1.0\n", "synapse.active_fraction", "between 0 and 1 (exclusive)"),
        ("[synapse]\nactive_fraction = 0.0\n", "synapse.active_fraction", "between 0 and 1 (exclusive)"),
        ("[synapse]\nactive_fraction = 1e-320\n", "synapse.active_fraction", "between 0 and 1 (exclusive)"),
        ("[synapse]\ntau_syn = 1e5\n", "synapse.tau_syn", "active window"),
        ("[neuron]\ndt = 1e-5\n", "neuron.dt", "at least 0.001"),
        ("[neuron]\nthreshold = -5.0\n", "neuron.threshold", "above u_rest"),
        ("[neuron]\nnoise_std = 1e300\n", "neuron.noise_std", "finite number of sensible size"),
        ("[neuron]\nnoise_std = 2000.0\n", "neuron.noise_std", "at most 1000"),
        ("[neuron]\ndt = 1" + "0" * 400 + "\n", "neuron.dt", "finite number of sensible size"),
        ("[stdp]\ndecay = 0.1\n", "stdp.decay", "<= 0"),
        ("[cells]\ncell_count = " + "9" * 30 + "\n", "cells.cell_count", "between 2 and 2000000"),
        ("[cells]\nfield_sigma = 50.0\n", "cells.field_sigma", "at most 20"),
        ("[oscillation]\nfrequency = nan\n", "oscillation.frequency", "finite"),
    ],
)
def test_parameter_ranges(extra, key, words):
    rejects(GOOD + extra, key, words)


@pytest.mark.parametrize(
    "extra, key, words",
    [
        # spiking exploration of many cells: the co-activity table, then the cell-steps
        ("[cells]\ncell_count = 300000\n", "cells.cell_count", ("co-activity table", "knn")),
        ("[cells]\ncell_count = 200000\n", "cells.cell_count", ("cell-steps", "knn")),
        # kNN memory: cells x (3 m + 1) neighbour slots
        ("[cells]\ncell_count = 2000000\n[synapse]\ninputs_per_cell = 256\n[explore]\nconnectivity = \"knn\"\n",
         "cells.cell_count", "synapses and neighbours"),
        # a fine dt with a long trial: too many steps for the run
        ("[neuron]\ndt = 0.001\n[navigate]\ntime_limit = 600000.0\n", "navigate.time_limit", "steps of dt"),
        ("[neuron]\ndt = 0.01\n[navigate]\ntime_limit = 600000.0\nsample_every = 0.05\n", "navigate.sample_every",
         "trajectory points"),
    ],
)
def test_run_budgets(extra, key, words):
    rejects(GOOD + extra, key, words)


def test_generous_settings_are_accepted():
    sc = parse_scenario(GOOD + "[navigate]\ntime_limit = 600000.0\n[explore]\ncoverage = 30.0\nmax_coverage = 30.0\n"
                        "[cells]\ncell_count = 20000\n", "f.toml")
    assert sc.params.navigate.time_limit == 600000.0 and sc.params.explore.coverage == 30.0
    knn = parse_scenario(GOOD + "[cells]\ncell_count = 2000000\n[explore]\nconnectivity = \"knn\"\n", "f.toml")
    assert knn.params.cells.cell_count == 2_000_000


def square(x0, y0, s):
    return f"[[{x0}, {y0}], [{x0 + s}, {y0}], [{x0 + s}, {y0 + s}], [{x0}, {y0 + s}]]"


def arena_text(free, obstacles="", target="[0.1, 0.1]", start="[0.9, 0.9]", extra=""):
    obs = f"obstacles = [{obstacles}]\n" if obstacles else ""
    return (f'name = "a"\nseed = 1\n[arena]\nfree = [{free}]\n{obs}[[targets]]\nposition = {target}\n'
            f"[[starts]]\nposition = {start}\n{extra}")


def circle(n, r=0.5, c=0.5):
    return "[" + ", ".join(f"[{c + r * math.cos(2 * math.pi * k / n):.9f}, {c + r * math.sin(2 * math.pi * k / n):.9f}]"
                           for k in range(n)) + "]"


@pytest.mark.parametrize(
    "free, obstacles, key, words",
    [
        (circle(600), "", "arena.free[0]", ("600 vertices", "at most 500")),
        (", ".join(circle(400, 0.1, 0.2 + 0.3 * k) for k in range(3)), "", "arena", ("1200 vertices in all", "1000")),
        # a figure 8 through one repeated vertex
        ("[[0, 0], [1, 0], [0.5, 0.5], [1, 1], [0, 1], [0.5, 0.5]]", "", "arena.free[0]", "repeats a vertex"),
        # a vertex touching a non-adjacent edge (a T-junction)
        ("[[0, 0], [1, 0], [1, 1], [0.5, 0], [0, 1]]", "", "arena.free[0]", "intersects itself"),
        # an edge running back along the previous one
        ("[[0, 0], [1, 0], [1, 1], [1, 0.5], [0, 1]]", "", "arena.free[0]", "intersects itself"),
        ("[[0, 0], [1, 0], [1, 0], [0, 1]]", "", "arena.free[0]", "repeated consecutive"),
        ("[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0], [0, 0]]", "", "arena.free[0]", "repeated consecutive"),
        (square(0, 0, 1), "[[0.2, 0.2], [0.4, 0.4], [0.2, 0.4], [0.4, 0.2]]", "arena.obstacles[0]", "intersects itself"),
        ("[[0, 0], [2000000, 0], [0, 1]]", "", "arena.free[0][1][0]", "sensible size"),
        (square(0, 0, 1), "[[-1, -1], [2, -1], [2, 2], [-1, 2]]", "arena", "free space is empty"),
        ("[[0, 0], [1, 0], [1, 1], [0, 1]], 7", "", "arena.free[1]", "must be a list of [x, y] vertices"),
        ("[[[0, 0], [1, 1]], [1, 0], [1, 1]]", "", "arena.free[0][0][0]", "must be a number, not a list"),
        ("[[[0, 0]], [1, 0], [1, 1]]", "", "arena.free[0][0]", "must be a pair"),
    ],
)
def test_polygons_and_arenas(free, obstacles, key, words):
    rejects(arena_text(free, obstacles), key, words)


def test_a_closed_polygon_and_a_120_gon_are_fine():
    sc = parse_scenario(arena_text("[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]"))
    assert len(sc.arena.free[0]) == 4
    sc = parse_scenario(arena_text(circle(120), target="[0.5, 0.5]", start="[0.6, 0.6]"))
    assert len(sc.arena.free[0]) == 120


def test_cells_must_fit_the_free_space():
    rejects(GOOD + "[cells]\ncell_count = 2\n", "cells.cell_count", "fewer than 2 place cells")
    assert parse_scenario(GOOD + "[cells]\ncell_count = 20\n").params.cells.cell_count == 20
    # an L of 5-wide arms in a 1000 x 1000 box: 100000 cells need a 10^7-point grid
    ell = "[[0, 0], [1000, 0], [1000, 5], [5, 5], [5, 1000], [0, 1000]]"
    rejects(arena_text(ell, target="[2, 2]", start="[900, 2]", extra="[cells]\ncell_count = 100000\n"),
            "cells.cell_count", "grid of")
    # far from the origin, float32 positions cannot resolve the cells
    rejects(arena_text(square(100000, 100000, 10), target="[100001, 100001]", start="[100009, 100009]"),
            "arena", "32-bit")
    # vertices closer than Arena's tolerance (1e-5 of their magnitude) count as repeated
    rejects(arena_text(square(900000, 900000, 1), target="[900000.1, 900000.1]", start="[900000.9, 900000.9]"),
            "arena.free[0]", "repeated")


def test_the_checked_grid_is_the_grid_cells_are_placed_on():
    import numpy as np

    from wavewarp.world.cells import grid_axes, grid_shape

    rng = np.random.default_rng(5)
    cases = [((0.0, 0.0, 1.0, 1.0), 0.25), ((0.0, 0.0, 1.25, 1.75), 0.5), ((-3.0, 2.0, 4.0, 2.5), 1.0)]
    for _ in range(300):
        x, y = np.sort(rng.uniform(-5, 5, 2)), np.sort(rng.uniform(-5, 5, 2))
        cases.append(((x[0], y[0], x[1], y[1]), float(rng.uniform(0.01, 3))))
    for box, h in cases:
        assert grid_shape(box, h) == tuple(len(a) for a in grid_axes(box, h)), (box, h)


def test_counts_of_targets_and_starts_and_names():
    many = GOOD + "".join(f"[[targets]]\nposition = [0.1, {0.1 + 0.001 * k:.4f}]\n" for k in range(300))
    rejects(many, "targets", "at most 256")
    rejects(GOOD.replace('name = "box"', 'name = "../../etc"'), "name", "plain name")
    rejects(GOOD.replace('name = "box"', 'name = "a\\nb"'), "name", "plain name")
    rejects(GOOD.replace("[[targets]]\nposition = [0.1, 0.1]", "[[targets]]\nposition = [0.1, 0.1]\nreward = 1e9"),
            "targets[0].reward", "sensible size")


def test_messages_stay_on_one_line():
    msg = rejects('"odd\\nkey\\u0007" = 1\n' + GOOD, "odd\\nkey\\x07", "unknown key")
    assert "\n" not in msg and "\x07" not in msg
    with pytest.raises(ScenarioError) as e:
        parse_scenario(GOOD + '[synapse]\nsummation = "a\\nb"\n', "f.toml")
    assert "\n" not in str(e.value) and e.value.key == "synapse.summation"


@pytest.mark.parametrize(
    "text, words",
    [
        ("x = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
        ("x = " + "9" * 5000 + "\n", "too many digits"),
        ("# " + "x" * 1_000_001 + "\n", "too large"),
        (b"name = 1".decode(), "must be a string"),
    ],
)
def test_hostile_text(text, words):
    with pytest.raises(ScenarioError, match=words):
        parse_scenario(text, "f.toml")


def test_hostile_paths(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read|no such"):
        load_scenario("a" * 5000 + ".toml")
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path)
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 1_000_001)
    with pytest.raises(ScenarioError, match="too large"):
        load_scenario(big)


TWO_ROOMS = arena_text(f"{square(0, 0, 1)}, {square(2, 0, 1)}", target="[0.5, 0.5]", start="[2.5, 0.5]",
                       extra="[[starts]]\nposition = [0.9, 0.1]\n[[starts]]\nposition = [2.1, 0.9]\n")


def test_starts_in_a_region_without_a_target_are_warned_about():
    sc = parse_scenario(TWO_ROOMS, "rooms.toml")
    assert sc.unreachable_starts() == [0, 2]
    warnings = sc.warnings()
    assert warnings == [f"starts[{k}] is not connected to any target (it will be reported as unreachable)" for k in (0, 2)]
    # a target in the second room as well connects them all
    both = TWO_ROOMS.replace("[[starts]]", "[[targets]]\nposition = [2.9, 0.9]\n[[starts]]", 1)
    assert parse_scenario(both).unreachable_starts() == []


def test_a_wall_splits_a_room_into_regions():
    wall = "[[0.45, -0.1], [0.55, -0.1], [0.55, 1.1], [0.45, 1.1]]"
    sc = parse_scenario(arena_text(square(0, 0, 1), wall, target="[0.1, 0.5]", start="[0.9, 0.5]"))
    assert sc.unreachable_starts() == [0]
    gap = "[[0.45, 0.2], [0.55, 0.2], [0.55, 1.1], [0.45, 1.1]]"
    sc = parse_scenario(arena_text(square(0, 0, 1), gap, target="[0.1, 0.5]", start="[0.9, 0.5]"))
    assert sc.unreachable_starts() == [] and sc.warnings() == []


def test_a_point_next_to_a_wall_gets_its_neighbours_region():
    # the start is free by the exact test but the centre of its raster cell is not
    sc = parse_scenario(arena_text(square(0, 0, 1), target="[0.5, 0.5]", start="[0.9999999, 0.0000001]"))
    assert sc.unreachable_starts() == []


def test_builtins_have_no_warnings():
    for name in builtin_names():
        sc = load_scenario(name)
        assert isinstance(sc, Scenario) and sc.warnings() == []


def test_subnormal_coordinates_are_zero_and_raise_no_warning():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sc = parse_scenario(arena_text("[[0, 1e-320], [1, 0], [1, 1], [0, 1]]", target="[1e-310, 0.5]"))
    assert sc.arena.free[0][0][1] == 0.0 and sc.targets[0].position[0] == 0.0
