"""Pairs of environments the defaults were not tuned on (tests/data/pairs/: corridors, rooms with
obstacles, rings, halls with side rooms), each a scenario with no parameter tables, run as a new
user would: every start reaches its target within 1.2 x its geodesic, and each wave's SVF is
ordered in its own environment (local coherence >= 0.8) and has no order in the other (<= 0.4),
as the paper's Fig. 7-8 show. The corridors run in the suite; the others are slow."""

import tomllib
from pathlib import Path

import pytest

from wavewarp.model.params import GROUPS, SEVERAL_ENVIRONMENT_DEFAULTS
from wavewarp.planner import Planner
from wavewarp.reference.evaluation import score_path
from wavewarp.world.scenario import load_scenario

PAIRS = Path(__file__).parent / "data" / "pairs"
IN_SUITE = "corridors"
"""The pair that runs by default (one exploration of two environments of 4000 cells)."""
NAMES = sorted(p.stem for p in PAIRS.glob("*.toml"))


def outcomes(name: str) -> list[str]:
    """What fails of the pair's bar, in words (empty: it holds)."""
    text = (PAIRS / f"{name}.toml").read_text()
    assert not set(tomllib.loads(text)) & set(GROUPS)  # guard: the defaults, no tables of its own
    sc = load_scenario(PAIRS / f"{name}.toml")
    assert sc.defaults.name == SEVERAL_ENVIRONMENT_DEFAULTS
    result = Planner(sc).run()
    failed = []
    for plan in result.plans:
        env = plan.environment
        for k, o in enumerate(plan.trials):
            if o.outcome != "reached":
                failed.append(f"{env} start {k}: {o.outcome}")
                continue
            ratio = score_path(plan.scenario.arena, o.trial.trajectory,
                               plan.scenario.target_positions[o.trial.reached_target]).length_ratio
            if ratio > 1.2:
                failed.append(f"{env} start {k}: {ratio:.3f} x the geodesic")
        for other, coherence in plan.svf_coherence.items():
            if (coherence < 0.8) if other == env else (coherence > 0.4):
                failed.append(f"wave in {env}: coherence {coherence:.2f} in {other}")
    return failed


def test_the_pairs_are_of_different_kinds():
    assert NAMES == ["corridors", "halls", "rings", "rooms"] and IN_SUITE in NAMES


@pytest.mark.parametrize("name", [pytest.param(n, marks=() if n == IN_SUITE else pytest.mark.long) for n in NAMES])
def test_a_pair_of_environments_runs_on_the_defaults(name):
    assert outcomes(name) == []
