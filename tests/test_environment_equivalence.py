"""A plain [arena] scenario and the same scenario as one [[environments]] entry are the same
run: the same cells, synapses, wave and trials with the same seed."""

from pathlib import Path

import numpy as np

from wavewarp.planner import Planner
from wavewarp.world.scenario import parse_scenario

TINY = (Path(__file__).parent / "data" / "tiny.toml").read_text()


def as_one_environment(text: str) -> str:
    """tiny.toml with its [arena], [[targets]] and [[starts]] inside one [[environments]] entry."""
    head, rest = text.split("[arena]", 1)
    body, cells = rest.split("[cells]", 1)
    body = body.replace("[[targets]]", "[[environments.targets]]").replace("[[starts]]", "[[environments.starts]]")
    return f'{head}[[environments]]\nname = "arena"\n[environments.arena]{body}[cells]{cells}'


def test_a_single_environment_entry_runs_as_a_plain_arena():
    entry_text = as_one_environment(TINY)
    assert "[[environments]]" in entry_text and "\n[arena]" not in entry_text
    plain, entry = (Planner(parse_scenario(t)).run() for t in (TINY, entry_text))
    np.testing.assert_array_equal(plain.cells.positions, entry.cells.positions)
    np.testing.assert_array_equal(plain.exploration.pre, entry.exploration.pre)
    np.testing.assert_array_equal(plain.svf, entry.svf)
    np.testing.assert_array_equal(plain.wave.first_spike_ms, entry.wave.first_spike_ms)
    assert [t.outcome for t in plain.trials] == [t.outcome for t in entry.trials] == ["reached"]
    for a, b in zip(plain.trials, entry.trials):
        np.testing.assert_array_equal(a.trial.trajectory, b.trial.trajectory)
    assert plain.environment == entry.environment == "arena"
