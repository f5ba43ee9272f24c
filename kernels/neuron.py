"""Place-cell update, one neuron per thread (paper Eq. 1-3 and 6).

Each step integrates the adapting leaky integrate-and-fire membrane with exponential Euler
(exact for inputs held constant over the step), applies the supralinear dendritic summation of
Eq. 3 to the event-driven synaptic state, and appends the cells that cross threshold to the
spike log: a ring of (cell, step) events shared by every later kernel of the step.
"""

import warp as wp

from .fixed_point import FIXED_TO_FLOAT

wp.set_module_options({"enable_backward": False})

MEMBRANE_LIMIT = wp.constant(1.0e4)  # mV: far beyond any physiological drive; signals a blow-up


@wp.struct
class NeuronParams:
    """Per-run constants of the neuron model; decay factors are precomputed for the step dt."""

    dt: float  # ms
    r_m: float  # membrane resistance, MOhm (mV per nA)
    u_rest: float  # mV
    threshold: float  # mV
    u_reset: float  # mV
    membrane_decay: float  # exp(-dt / tau_m)
    refractory_steps: int  # steps held at reset after a spike
    ca_decay: float  # exp(-dt / tau_ca), Eq. 2
    ca_increment: float  # nA added to i_Ca by every spike
    syn_decay: float  # exp(-dt / tau_syn), synaptic current decay
    a_syn: float  # Eq. 3 gain (dimensionless; weights carry nA)
    b_syn: float  # Eq. 3 steepness per active input
    supralinear: int  # 1: Eq. 3, 0: linear summation a_syn * sum w i
    stdp_decay: float  # exp(-dt / tau_stdp), spike-trace decay for Eq. 7-8
    noise_std: float  # nA, standard deviation of i_ns drawn each step
    seed: int
    osc_amplitude: float  # nA, subthreshold sinusoidal drive
    osc_omega: float  # rad per ms


@wp.struct
class Drive:
    """Sensory input: a Gaussian bump around one moving point plus per-cell timed exciters."""

    center: wp.array(dtype=wp.vec2)  # position of the animal or agent, arena units: [1], or one per step
    center_follows_clock: int  # 1: center[step - center_step0] (a precomputed path), 0: center[0]
    center_step0: int
    amplitude: float  # nA at the bump's centre (0 switches the bump off)
    inv_two_sigma2: float  # 1 / (2 sigma^2), per squared arena unit
    cutoff2: float  # squared radius beyond which the bump is zero
    cell_amplitude: wp.array(dtype=float)  # [N] nA of the exciter on each cell
    cell_on_step: wp.array(dtype=wp.int32)  # [N] first step the exciter is on
    cell_off_step: wp.array(dtype=wp.int32)  # [N] first step it is off again


@wp.struct
class SpikeLog:
    """Ring of spike events; `head[0]` counts every spike ever appended.

    `step_start[s % ring_steps]` holds the head at the start of step s, so the spikes of a recent
    step s are the events [step_start[s], step_start[s + 1]) (the current step ends at `head`).
    """

    cell: wp.array(dtype=wp.int32)
    step: wp.array(dtype=wp.int32)
    head: wp.array(dtype=wp.int64)
    capacity: int
    step_start: wp.array(dtype=wp.int64)
    ring_steps: int
    overflow: wp.array(dtype=wp.int32)  # [1] set when a step had more spikes than step_capacity
    step_capacity: int  # spikes per step the fixed-size (graph) launches handle


@wp.func
def sensory_current(drive: Drive, x: wp.vec2, i: int, step: int):
    current = float(0.0)
    if drive.amplitude != 0.0:
        k = int(0)
        if drive.center_follows_clock != 0:
            k = wp.clamp(step - drive.center_step0, 0, drive.center.shape[0] - 1)
        d = x - drive.center[k]
        r2 = wp.dot(d, d)
        if r2 < drive.cutoff2:
            current = drive.amplitude * wp.exp(-r2 * drive.inv_two_sigma2)
    if step >= drive.cell_on_step[i] and step < drive.cell_off_step[i]:
        current += drive.cell_amplitude[i]
    return current


@wp.func
def synaptic_current(p: NeuronParams, syn_sum: float, active_inputs: int):
    """Eq. 3: i_syn = a_syn tanh(b_syn * #active inputs) * sum_j w_j i_j."""
    if syn_sum == 0.0:
        return 0.0
    if p.supralinear != 0:
        return p.a_syn * wp.tanh(p.b_syn * float(active_inputs)) * syn_sum
    return p.a_syn * syn_sum


@wp.func
def append_spike(log: SpikeLog, cell: int, step: int):
    slot = wp.atomic_add(log.head, 0, wp.int64(1))
    k = int(slot % wp.int64(log.capacity))
    log.cell[k] = cell
    log.step[k] = step


@wp.kernel
def integrate_neurons(
    p: NeuronParams,
    drive: Drive,
    clock: wp.array(dtype=wp.int32),
    inhibition_current: wp.array(dtype=float),
    cell_position: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=float),
    ca: wp.array(dtype=float),
    refractory: wp.array(dtype=wp.int32),
    syn_sum: wp.array(dtype=float),
    syn_arrival: wp.array(dtype=wp.int64),
    active_inputs: wp.array(dtype=wp.int32),
    syn_trace: wp.array(dtype=float),
    stdp_trace: wp.array(dtype=float),
    last_spike_step: wp.array(dtype=wp.int32),
    prev_spike_step: wp.array(dtype=wp.int32),
    first_spike_step: wp.array(dtype=wp.int32),
    spike_total: wp.array(dtype=wp.int32),
    log: SpikeLog,
    health: wp.array(dtype=wp.int32),
):
    i = wp.tid()
    step = clock[0]

    # Synaptic state: weights delivered during the previous step arrive now (one-step delay).
    s = syn_sum[i] * p.syn_decay + float(syn_arrival[i]) * FIXED_TO_FLOAT
    syn_arrival[i] = wp.int64(0)
    syn_sum[i] = s

    # Traces of this cell's own spikes before this step. syn_trace is the current i_j its
    # synapses carry now (a spike in step n is felt from step n + 1); stdp_trace is the
    # exp(-lag / tau_stdp) sum that Eq. 7 integrates.
    spiked_last_step = last_spike_step[i] == step - 1
    y = syn_trace[i] * p.syn_decay
    z = stdp_trace[i]
    if spiked_last_step:
        y += 1.0
        z += 1.0
    syn_trace[i] = y
    stdp_trace[i] = z * p.stdp_decay

    current = sensory_current(drive, cell_position[i], i, step)
    current += synaptic_current(p, s, active_inputs[i])
    current -= inhibition_current[0]  # Eq. 6
    current -= ca[i]  # adaptation, Eq. 1
    if p.noise_std > 0.0:
        rng = wp.rand_init(int(wp.rand_init(p.seed, step)), i)
        current += p.noise_std * wp.randn(rng)
    if p.osc_amplitude != 0.0:
        current += p.osc_amplitude * wp.sin(p.osc_omega * float(step) * p.dt)

    ca[i] = ca[i] * p.ca_decay  # Eq. 2

    if refractory[i] > 0:
        refractory[i] = refractory[i] - 1
        u[i] = p.u_reset
        return

    # Eq. 1 integrated exactly over the step for the input held constant.
    u_inf = p.u_rest + p.r_m * current
    v = u_inf + (u[i] - u_inf) * p.membrane_decay
    if not wp.isfinite(v) or wp.abs(v) > MEMBRANE_LIMIT:
        wp.atomic_max(health, 0, step + 1)  # the host stops the run and says where
        v = p.u_reset
    if v >= p.threshold:
        v = p.u_reset
        refractory[i] = p.refractory_steps
        ca[i] = ca[i] + p.ca_increment
        prev_spike_step[i] = last_spike_step[i]
        last_spike_step[i] = step
        if spike_total[i] == 0:
            first_spike_step[i] = step
        spike_total[i] = spike_total[i] + 1
        append_spike(log, i, step)
    u[i] = v
