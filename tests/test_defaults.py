"""Defaults chosen by what the scenario is (wavewarp/model/params.py): one environment gets exactly
ModelParameters(), several get the several-environment defaults, and a scenario's own tables
override any single value."""

import tomllib

import pytest

from wavewarp.model.params import (GROUPS, INHIBITION_CELL_EXPONENT, INHIBITION_ENVIRONMENT_EXPONENT,
                                   SEVERAL_ENVIRONMENT_DEFAULTS, SEVERAL_ENVIRONMENTS,
                                   SINGLE_ENVIRONMENT_DEFAULTS, ModelParameters, default_parameters,
                                   derived_defaults)
from wavewarp.world.scenario import builtin_names, builtin_text, load_scenario, parse_scenario

from test_environment_scenario import AS_ENTRY, TWO


def tables(text: str) -> dict:
    data = tomllib.loads(text)
    return {g: data[g] for g in GROUPS if g in data}


@pytest.mark.parametrize("name", [n for n in builtin_names() if "[[environments]]" not in builtin_text(n)])
def test_a_single_environment_scenario_gets_exactly_the_single_environment_defaults(name):
    """The T-maze and every plain built-in scenario: the parameters are ModelParameters() with
    the file's own tables, field for field, so their runs are those of before (bit for bit: a
    run depends on the scenario only through its arena, seed and these parameters)."""
    sc = load_scenario(name)
    expected = ModelParameters().replace(**tables(sc.text))
    if "map" in tomllib.loads(sc.text).get("arena", {}):  # a map's density rule sets the count
        expected = expected.replace(cells={"cell_count": sc.params.cells.cell_count})
    assert sc.params == expected
    assert sc.defaults.name == SINGLE_ENVIRONMENT_DEFAULTS and sc.defaults.fields == ()


def test_one_environments_entry_is_a_single_environment():
    assert default_parameters(1) == ModelParameters()
    assert parse_scenario(AS_ENTRY).params == ModelParameters()


def test_two_environments_without_tables_get_the_several_environment_defaults():
    sc = parse_scenario(TWO)
    assert sc.defaults.name == SEVERAL_ENVIRONMENT_DEFAULTS and sc.defaults.environments == 2
    for group, fields in SEVERAL_ENVIRONMENTS.items():
        for name, default in fields.items():
            assert getattr(getattr(sc.params, group), name) == default.value, (group, name)
    for group, fields in derived_defaults(sc.params, 2).items():
        for name, value in fields.items():
            assert getattr(getattr(sc.params, group), name) == pytest.approx(value), (group, name)
    used = dict(sc.defaults.fields)
    assert used["synapse.active_fraction"] == 0.75 and "wave.inhibition_gain" in used
    assert sc.params.cells == ModelParameters().cells  # what several environments do not change


def test_the_derived_defaults_follow_the_environments_and_the_cells():
    two = parse_scenario(TWO).params
    three = default_parameters(3).replace(cells={"cell_count": two.cells.cell_count})
    d2, d3 = derived_defaults(two, 2), derived_defaults(three, 3)
    assert d3["neuron"]["ca_increment"] == pytest.approx(1.5 * d2["neuron"]["ca_increment"])  # 3 of 2 slot sets
    assert d3["wave"]["inhibition_gain"] == pytest.approx(2 ** INHIBITION_ENVIRONMENT_EXPONENT
                                                          * d2["wave"]["inhibition_gain"])  # 2 of 1 crosstalk sets
    for p, d in ((two, d2), (three, d3)):  # exploring and navigating keep one jump per spike
        assert d["neuron"]["ca_increment"] * d["explore"]["adaptation_scale"] == pytest.approx(0.8004)
    double = derived_defaults(two.replace(cells={"cell_count": 2 * two.cells.cell_count}), 2)
    assert double["wave"]["inhibition_gain"] == pytest.approx(d2["wave"]["inhibition_gain"]
                                                              / 2 ** INHIBITION_CELL_EXPONENT)
    assert 1 / 2 < 1 / 2 ** INHIBITION_CELL_EXPONENT < 1  # it falls with the cells, more slowly than 1 / N


def test_a_scenario_overrides_any_single_value_and_the_derived_ones_follow():
    text = TWO + "\n[synapse]\nweight = 0.4\n[wave]\ninhibition_tau = 10.0\n[navigate]\nadaptation_scale = 0.02\n"
    sc = parse_scenario(text)
    base = parse_scenario(TWO)
    assert sc.params.synapse.weight == 0.4 and sc.params.wave.inhibition_tau == 10.0
    assert sc.params.navigate.adaptation_scale == 0.02  # given, not derived
    assert sc.params.wave.inhibition_gain == pytest.approx(base.params.wave.inhibition_gain * 0.4 / 0.33)
    assert sc.params.synapse.active_fraction == 0.75  # the rest stay the several-environment defaults
    used = dict(sc.defaults.fields)
    assert "synapse.weight" not in used and "wave.inhibition_tau" not in used
    assert "navigate.adaptation_scale" not in used and "explore.adaptation_scale" in used
    given = parse_scenario(TWO + "\n[wave]\ninhibition_gain = 0.001\n")
    assert given.params.wave.inhibition_gain == 0.001


def test_the_record_of_the_defaults():
    record = parse_scenario(TWO).defaults.as_dict()
    assert record["name"] == "several-environments" and record["environments"] == 2
    assert record["fields"]["stdp.amplitude_anticausal"] == SEVERAL_ENVIRONMENTS["stdp"]["amplitude_anticausal"].value
    assert load_scenario("t-maze").defaults.as_dict() == {"name": "single-environment", "environments": 1, "fields": {}}
