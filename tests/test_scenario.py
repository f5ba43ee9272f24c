"""Scenario files: the built-ins load, and every kind of bad input is one clear error."""

import pytest

from wavewarp.scenario import ScenarioError, builtin_names, load_scenario, parse_scenario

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
    sc = parse_scenario(GOOD + "\n[wave]\nnoise = true\n[cells]\ncell_count = 1234\n")
    assert sc.params.wave.noise is True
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
        (("position = [0.1, 0.1]", "position = [5.0, 5.0]"), "targets[0].position", "not in free space"),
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
