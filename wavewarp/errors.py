"""Errors a run reports to its user (not bugs)."""


class PlanningError(RuntimeError):
    """The run cannot go on for a reason its message explains (not a bug)."""


class NumericalError(PlanningError):
    """The simulation left the range where its numbers mean anything."""
