"""What a plan found: the result of the three phases on one scenario (`PlanResult`) and each
trial's outcome. The planner makes them; the outputs (summary.json, svf.npz, figures) and the API
read them, so they live apart from both."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..world.cells import PlaceCells
from ..world.cost import SpeedTable
from ..world.scenario import SINGLE_ENVIRONMENT, Scenario
from .explore import Exploration
from .front import FrontDiagnostics
from .health import WaveProblem
from .navigate import Trial
from .replan import ChangeReport
from .wave import WaveResult


@dataclass
class TrialOutcome:
    trial: Trial
    outcome: str
    """'reached', 'timeout', or 'unreachable' (the wave never reached the start)."""
    environment: str = SINGLE_ENVIRONMENT
    """The environment the trial ran in (its start and target are in its coordinates)."""


@dataclass
class PlanResult:
    scenario: Scenario
    device: str
    seed: int
    cells: PlaceCells
    exploration: Exploration
    wave: WaveResult
    svf: np.ndarray
    trials: list[TrialOutcome]
    phase_seconds: dict[str, float] = field(default_factory=dict)
    synapse_count: int = 0
    basin: np.ndarray | None = None
    """[N] target whose front reached each cell first (-1: none)."""
    wave_speed: float = float("nan")
    """Front speed measured on the sheet, arena units per ms."""
    probe_speed: float | None = None
    """Speed measured by the probe wave that set the reward delays (None: equal rewards)."""
    probe_spikes: int = 0
    front: FrontDiagnostics | None = None
    """Extra sources and extinct cells of the wave (wavewarp/phases/front.py)."""
    health: tuple[WaveProblem, ...] = ()
    """What went wrong with the wave (wavewarp/phases/health.py; empty: healthy)."""
    environment: str = SINGLE_ENVIRONMENT
    """The environment the wave ran in; `scenario` has it active."""
    positions_by_environment: dict[str, np.ndarray] = field(default_factory=dict)
    """[N, 2] the cells' centres in every environment, by name."""
    svf_by_environment: dict[str, np.ndarray] = field(default_factory=dict)
    """[N, 2] this wave's Δw SVF (Eq. 9) drawn at each environment's centres, by name."""
    svf_coherence: dict[str, float] = field(default_factory=dict)
    """Local coherence (wavewarp/phases/crosstalk.py) of each of those fields."""
    svf_own_synapses: dict[str, np.ndarray] = field(default_factory=dict)
    """[N, 2] the same Δw SVF over only the synapses learnt in each environment, at its centres:
    without the long-range synapses of the others, whose net Δw adds a pull towards the arena's
    centroid (docs/environments.md)."""
    svf_coherence_own_synapses: dict[str, float] = field(default_factory=dict)
    """Local coherence of each of those fields."""
    crosstalk_spikes: int = 0
    """Spikes of the wave away from every other spike (wavewarp/phases/crosstalk.py)."""
    environment_plans: list["PlanResult"] = field(default_factory=list)
    """A plan in every environment (`Planner.plan()` of several); this result is the first, its
    `trials` those of all of them in order. Empty: this plan alone."""
    speed_table: SpeedTable | None = None
    """The front-speed table the costs' factors were mapped by (wavewarp/phases/cost_calibration.py;
    None: no costs)."""

    changes: list[ChangeReport] = field(default_factory=list)
    """What each change of the world during navigation did, and the wave after it (in order)."""
    exploration_seconds: float | None = None
    """Wall time of the exploration this plan's network came from, s (None: loaded, not explored)."""

    @property
    def plans(self) -> list["PlanResult"]:
        """The plan in each environment: `environment_plans`, or this one alone."""
        return self.environment_plans or [self]

    def health_problems(self) -> list[dict]:
        """Every environment's wave problems, each naming its environment (null for one) and
        carrying its one-line `message`."""
        several = len(self.plans) > 1
        return [problem.as_dict(self.scenario.name, p.environment if several else None)
                for p in self.plans for problem in p.health]
