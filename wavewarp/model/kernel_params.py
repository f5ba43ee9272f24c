"""What a phase switches, and the kernel-parameter structs built from `ModelParameters` for it:
one function per struct, so each derived constant (a decay factor, a step count) is computed in
one place."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from .. import kernels as K
from .params import ModelParameters

NOISE_GENERATORS = {"uniform4": 0, "box-muller": 1}


@dataclass(frozen=True)
class PhaseSettings:
    """What a phase switches: plasticity polarity, noise, inhibition gate, synaptic gain, drive."""

    name: str
    polarity: float = 0.0
    noise: bool = False
    inhibition: bool = False
    synaptic_gain: float = 1.0
    adaptation_scale: float = 1.0
    transmit: bool = True
    bump_amplitude: float = 0.0
    bump_sigma: float = 1.0
    bump_on_path: bool = False
    """The bump follows a path (one point per step of the trial) instead of one point per trial."""
    bump_steps: int | None = None
    """The bump is on for this many steps of each trial, then off (None: throughout)."""
    lazy: bool = True
    """Let quiet cells be updated lazily where the phase allows it (see `allows_lazy`)."""
    inhibition_gain: float | None = None
    """Eq. 5's gain in this phase (None: inhibition.gain)."""
    inhibition_tau: float | None = None
    """Eq. 4's tau_e in this phase (None: inhibition.tau)."""


def active_steps(params: ModelParameters) -> int:
    """Steps an input stays active (H(i_j) = 1 in Eq. 3) after its latest spike."""
    return max(1, int(round(params.synapse.active_ms / params.neuron.dt)))


def refractory_steps(params: ModelParameters) -> int:
    return int(round(params.neuron.refractory / params.neuron.dt))


def allows_lazy(phase: PhaseSettings, params: ModelParameters) -> bool:
    """A quiet cell changes only by exact decays when nothing drives every cell: no noise, no
    oscillation, no inhibition, no sensory bump, no weight decay, and Eq. 3's supralinear sum
    (which is exactly 0 without an active input). The phase must transmit: the synapse kernel
    keeps the active set's books."""
    return (
        phase.lazy
        and phase.transmit  # propagate_spikes keeps the active set's books
        and not (phase.noise and (params.neuron.noise_std > 0.0 or params.neuron.injected_spike_rate > 0.0))
        and not (phase.inhibition and params.inhibition.gain != 0.0)
        and phase.bump_amplitude == 0.0
        and params.oscillation.amplitude == 0.0
        and params.synapse.summation == "supralinear"
        and params.stdp.decay == 0.0
    )


def neuron_params(params: ModelParameters, phase: PhaseSettings, seed: int, device,
                  slots: int | None = None, silenced=None) -> K.NeuronParams:
    """`silenced` ([N] int32, or None: no cell) marks the cells that never fire (inside an
    obstacle added after exploration, `Network.silence_cells`)."""
    n, s, dt = params.neuron, params.synapse, params.neuron.dt
    p = K.NeuronParams()
    p.silencing = 1 if silenced is not None else 0
    p.silenced = silenced if silenced is not None else wp.zeros(1, dtype=wp.int32, device=device)
    # Eq. 3's gain for each possible count of active inputs (at most the cell's `slots`, m by
    # default), in float32 as the kernel would compute it
    k = np.arange((s.inputs_per_cell if slots is None else slots) + 1, dtype=np.float32)
    gain = np.float32(s.a_syn * phase.synaptic_gain) * np.tanh(np.float32(s.b_syn) * k)
    p.gain_table = wp.array(gain.astype(np.float32), dtype=float, device=device)
    p.dt = dt
    p.r_m = n.resistance
    p.u_rest = n.u_rest
    p.threshold = n.threshold
    p.u_reset = n.u_reset
    p.membrane_decay = math.exp(-dt / n.tau_m)
    p.refractory_steps = refractory_steps(params)
    p.ca_decay = math.exp(-dt / n.tau_ca)
    p.ca_increment = n.ca_increment * phase.adaptation_scale
    p.syn_decay = math.exp(-dt / s.tau_syn)
    p.a_syn = s.a_syn * phase.synaptic_gain
    p.b_syn = s.b_syn
    p.supralinear = 1 if s.summation == "supralinear" else 0
    p.stdp_decay = math.exp(-dt / params.stdp.tau)
    p.noise_std = n.noise_std if phase.noise else 0.0
    p.noise_generator = NOISE_GENERATORS[n.noise_generator]
    p.injected_spike_probability = n.injected_spike_rate * dt / 1000.0 if phase.noise else 0.0
    p.seed = seed
    p.synaptic = 1 if phase.transmit else 0
    p.osc_amplitude = params.oscillation.amplitude
    p.osc_omega = 2.0 * math.pi * params.oscillation.frequency / 1000.0
    return p


def drive_params(phase: PhaseSettings, spacing: float, center, exciter_amplitude, exciter_on, exciter_off,
                 exciter_window, pull: bool, sight: K.FreeSpace, sight_gate: bool) -> K.Drive:
    """The sensory drive; with `sight_gate` the bump reaches only cells in line of sight of its
    centre on the `sight` raster."""
    d = K.Drive()
    d.center = center
    d.center_on_path = 1 if phase.bump_on_path else 0
    d.amplitude = phase.bump_amplitude
    sigma = phase.bump_sigma * spacing
    d.inv_two_sigma2 = 1.0 / (2.0 * sigma * sigma)
    d.cutoff2 = (4.0 * sigma) ** 2
    d.cell_amplitude = exciter_amplitude
    d.cell_on_step = exciter_on
    d.cell_off_step = exciter_off
    d.exciter_window = exciter_window
    d.pull = 1 if pull else 0
    d.sight = sight
    d.sight_gate = 1 if sight_gate else 0
    d.bump_steps = (1 << 31) - 1 if phase.bump_steps is None else int(phase.bump_steps)
    return d


def inhibition_params(params: ModelParameters, phase: PhaseSettings) -> K.Inhibition:
    inh = params.inhibition
    p = K.Inhibition()
    tau = inh.tau if phase.inhibition_tau is None else phase.inhibition_tau
    gain = inh.gain if phase.inhibition_gain is None else phase.inhibition_gain
    p.decay = math.exp(-params.neuron.dt / tau)
    p.increment = inh.increment
    p.threshold = inh.threshold
    p.gain = gain if phase.inhibition else 0.0
    return p


def stdp_params(params: ModelParameters, phase: PhaseSettings) -> K.StdpParams:
    st, dt = params.stdp, params.neuron.dt
    p = K.StdpParams()
    p.polarity = phase.polarity
    p.amplitude_causal = st.amplitude_causal
    p.amplitude_anticausal = st.amplitude_anticausal
    p.w_min = st.w_min
    p.decay_per_step = st.decay * dt
    p.syn_decay = math.exp(-dt / params.synapse.tau_syn)
    p.stdp_decay = math.exp(-dt / st.tau)
    return p


def transmission_params(params: ModelParameters, phase: PhaseSettings, deliver_since: int) -> K.Transmission:
    t = K.Transmission()
    t.active_steps = active_steps(params)
    t.deliver_since = deliver_since
    t.plastic = 1 if phase.polarity != 0.0 else 0
    return t
