"""Scenarios of several environments: [[environments]] entries with the checks of a plain
[arena] each, errors that name the environment, and a plain [arena] that stays one environment."""

from pathlib import Path

import numpy as np
import pytest

from wavewarp.world.scenario import ScenarioError, load_scenario, parse_scenario

TWO = (Path(__file__).parent / "data" / "two-rooms-envs.toml").read_text()
PLAIN = """
name = "box"
seed = 3
[arena]
free = [[[0, 0], [1, 0], [1, 1], [0, 1]]]
[[targets]]
position = [0.1, 0.1]
[[starts]]
position = [0.9, 0.9]
"""
AS_ENTRY = """
name = "box"
seed = 3
[[environments]]
name = "arena"
[environments.arena]
free = [[[0, 0], [1, 0], [1, 1], [0, 1]]]
[[environments.targets]]
position = [0.1, 0.1]
[[environments.starts]]
position = [0.9, 0.9]
"""


def test_each_environment_has_its_arena_targets_and_starts():
    sc = parse_scenario(TWO)
    assert sc.environment_names == ["A", "B"]
    b = sc.in_environment("B")
    assert b.active == 1 and b.arena.area == pytest.approx(1.0) and len(b.starts) == 2
    assert np.allclose(b.arena.bounds, [0, 0, 2, 0.5])
    assert sc.arena is sc.environments[0].arena  # the first is active
    assert sc.environment_index(1) == sc.environment_index("B") == 1


def test_a_plain_arena_is_one_environment():
    plain, entry = parse_scenario(PLAIN), parse_scenario(AS_ENTRY)
    assert plain.environment_names == entry.environment_names == ["arena"]
    assert np.array_equal(plain.arena.free[0], entry.arena.free[0])
    assert [s.tolist() for s in plain.starts] == [s.tolist() for s in entry.starts]
    assert load_scenario("t-maze").environment_names == ["arena"]


@pytest.mark.parametrize("edit, key, words", [
    (("[[0, 0], [2, 0], [2, 0.5], [0, 0.5]]", "[[0, 0], [2, 0], [0, 0.5], [2, 0.5]]"),
     "environments[1].arena.free[0]", "intersects itself"),
    (("position = [1.0, 0.4]", "position = [3.0, 0.4]"), "environments[1].starts[1].position", "outside the arena"),
    (("position = [1.9, 0.4]", "position = [1.9]"), "environments[1].starts[0].position", "pair"),
    (('name = "B"', 'name = "A"'), "environments[1].name", "earlier environment"),
    (('name = "B"', 'name = "B/1"'), "environments[1].name", "letters, digits"),
    (('name = "B"\n', ""), "environments[1].name", "missing"),
    (('name = "B"\n', 'name = "B"\ncolour = 1\n'), "environments[1].colour", "unknown key"),
    (('name = "B"\n', 'name = "B"\n[[environments.costs]]\npolygon = [[0, 0], [1, 0], [1, 0.4]]\nfactor = 2.0\n'),
     "environments[1].costs", "need a plain [arena]"),
    (("free = [[[0, 0], [2, 0], [2, 0.5], [0, 0.5]]]", 'map = "rooms.map"\ncost = "rooms-cost.pgm"'),
     "environments[1].arena.cost", "need a plain [arena]"),
    (("free = [[[0, 0], [2, 0], [2, 0.5], [0, 0.5]]]", "free = [[[0, 0], [2, 0], [2, 0.5], [0, 0.5]]]\ncost_max = 2.0"),
     "environments[1].arena.cost_max", "need a plain [arena]"),
])
def test_errors_name_the_environment(edit, key, words):
    text = TWO.replace(*edit)
    assert text != TWO
    with pytest.raises(ScenarioError) as e:
        parse_scenario(text)
    assert e.value.key == key and words in e.value.problem


def test_environments_and_a_plain_arena_do_not_mix():
    with pytest.raises(ScenarioError, match="not both"):
        parse_scenario(TWO + "[arena]\nfree = [[[0, 0], [1, 0], [1, 1]]]\n")


def test_a_check_on_the_cells_names_the_environment():
    far = TWO.replace("[[0, 0], [2, 0], [2, 0.5], [0, 0.5]]", "[[1e5, 0], [100002, 0], [100002, 0.5], [1e5, 0.5]]")
    far = far.replace("[1.9, 0.4]", "[100001.9, 0.4]").replace("[1.0, 0.4]", "[100001.0, 0.4]")
    far = far[:far.index('name = "B"')] + far[far.index('name = "B"'):].replace("[0.1, 0.1]", "[100000.1, 0.1]", 1)
    with pytest.raises(ScenarioError) as e:
        parse_scenario(far)
    assert e.value.key == "environments[1].arena" and "32-bit" in e.value.problem
