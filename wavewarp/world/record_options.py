"""What a recording holds: the options a scenario declares in its [record] table (or
`--record KEY=VALUE` sets). They belong to the scenario, which checks them with the ranges
declared here; the recorder (wavewarp/outputs/recorder.py) reads them."""

from __future__ import annotations

from dataclasses import dataclass

from ..model.ranges import non_negative, param, positive


@dataclass(frozen=True, kw_only=True)
class RecordOptions:
    """What a recording holds ([record] in a scenario, or --record KEY=VALUE)."""

    spikes: bool = True
    """Log every spike."""
    spikes_npz: bool = True
    """Write every spike to spikes.npz in the run directory (`wavewarp run`)."""
    network: bool = True
    """Write the explored network to network.npz in the run directory (`wavewarp run`), to plan
    on again without exploring (`wavewarp run --network`, `wavewarp.load`)."""
    explore_spikes: bool = True
    """Log the spikes of the exploration too (most of a run's spikes)."""
    adaptation_every_ms: float = param(5.0, non_negative(1e5, "ms; 0 never samples"))
    """Sample i_Ca during the wave this often, ms of model time (0: never)."""
    rate_bin_ms: float = param(1.0, positive(1e4, "ms"))
    """Bin of the population rate, ms."""
    agent_every_ms: float = param(1.0, positive(1e4, "ms"))
    """Log the agent's position this often, ms (a multiple of the trajectory's 1 ms sampling)."""
