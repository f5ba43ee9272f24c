"""Public path of scenarios, for users: `from wavewarp.scenario import load_scenario`. It
re-exports the public names of wavewarp/world/scenario.py, where scenarios are parsed and
checked; the package itself imports them from there."""

from .world.scenario import (Environment, Scenario, ScenarioError, Target, builtin_names, builtin_text, load_scenario,
                             parse_scenario, scenario_from_data)

__all__ = ["Environment", "Scenario", "ScenarioError", "Target", "builtin_names", "builtin_text", "load_scenario",
           "parse_scenario", "scenario_from_data"]
