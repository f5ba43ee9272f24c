"""Place-cell update, one neuron per thread (paper Eq. 1-3 and 6).

Each step integrates the adapting leaky integrate-and-fire membrane with exponential Euler
(exact for inputs held constant over the step), applies the supralinear dendritic summation of
Eq. 3 to the event-driven synaptic state, and appends the cells that cross threshold to the
spike log. A spike also counts towards its trial's inhibition (Eq. 4) and, while navigating,
adds its pull on the agent (Eq. 10).

`integrate_cells` is a grid-stride loop over either every slot (dense) or the active set (lazy).
A quiet cell (no active input, not refractory, not driven, no noise of either kind) changes only by exact
exponential decays, so the lazy path skips it and `catch_up` applies the closed form of those
decays when an input next reaches it.
"""

import warp as wp

from .fixed_point import FIXED_TO_FLOAT, to_fixed
from .navigation import FreeSpace
from .noise import INJECTION_STREAM, cell_noise_bits, trial_noise_key, unit_normal, unit_uniform
from .options import MODULE_OPTIONS
from .sight import in_sight
from .state import ActiveSet, CellState, SpikeLog, Trials, append_spike, list_slot, trial_of
from .work import INTEGRATE, WorkCounters, add_work

wp.set_module_options(MODULE_OPTIONS)

MEMBRANE_LIMIT = wp.constant(1.0e4)  # mV: far beyond any physiological drive; signals a blow-up


@wp.struct
class NeuronParams:
    """Per-phase constants of the neuron model; decay factors are precomputed for the step dt."""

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
    gain_table: wp.array(dtype=float)  # [m + 1] a_syn tanh(b_syn k) for k active inputs (Eq. 3)
    stdp_decay: float  # exp(-dt / tau_stdp), spike-trace decay for Eq. 7-8
    noise_std: float  # nA, standard deviation of i_ns drawn each step (0: off)
    noise_generator: int  # see noise.py
    injected_spike_probability: float  # per cell and step: Fig. 5's injected spike currents (0: off)
    synaptic: int  # 0: the phase transmits nothing, synaptic state stays untouched
    silenced: wp.array(dtype=wp.int32)  # [N] 1: the cell lies inside an obstacle added after exploration; it never fires
    silencing: int  # 1: some cell is silenced (`silenced` is read)
    seed: int
    osc_amplitude: float  # nA, subthreshold sinusoidal drive
    osc_omega: float  # rad per ms


@wp.struct
class Drive:
    """Sensory input: a Gaussian bump around one point per trial plus per-cell timed exciters."""

    center: wp.array(dtype=wp.vec2)  # arena units: [B] (one per trial) or a path [S]
    center_on_path: int  # 1: center[trial step % S], a path the animal walks; 0: center[b]
    amplitude: float  # nA at the bump's centre (0 switches the bump off)
    inv_two_sigma2: float  # 1 / (2 sigma^2), per squared arena unit
    cutoff2: float  # squared radius beyond which the bump is zero
    cell_amplitude: wp.array(dtype=float)  # [N] nA of the exciter on each cell
    cell_on_step: wp.array(dtype=wp.int32)  # [N] first step the exciter is on
    cell_off_step: wp.array(dtype=wp.int32)  # [N] first step it is off again
    exciter_window: wp.array(dtype=wp.int32)  # [2] first step any exciter is on, first step none is
    pull: int  # 1: each spike adds x_j - center[b] to its trial's force (Eq. 10)
    sight: FreeSpace  # the raster a receptive field's line of sight is tested on
    sight_gate: int  # 1: the bump drives a cell only in line of sight of the bump's centre
    bump_steps: int  # the bump is on while its trial has run fewer steps than this (a cue that ends)


@wp.func
def bump_current(amplitude: float, inv_two_sigma2: float, cutoff2: float, d: wp.vec2):
    """The Gaussian receptive field's drive at offset d from the bump's centre."""
    r2 = wp.dot(d, d)
    if r2 < cutoff2:
        return amplitude * wp.exp(-r2 * inv_two_sigma2)
    return 0.0


@wp.func
def catch_up(p: NeuronParams, cells: CellState, c: int, k: int):
    """Advance a quiet cell by k steps at once: the closed form of the step recursion with no input
    but its own adaptation, u_{n+1} - u_r = a (u_n - u_r) - (1 - a) R ca_n, ca_{n+1} = b ca_n:
    u_k - u_r = a^k (u_0 - u_r) - (1 - a) R ca_0 (a^k - b^k) / (a - b). Float64 inside."""
    kf = wp.float64(k)
    a = wp.float64(p.membrane_decay)
    bd = wp.float64(p.ca_decay)
    ak = wp.pow(a, kf)
    bk = wp.pow(bd, kf)
    ca0 = wp.float64(cells.ca[c])
    ur = wp.float64(p.u_rest)
    g = kf * wp.pow(a, kf - wp.float64(1.0))
    if wp.abs(a - bd) > wp.float64(1.0e-12):
        g = (ak - bk) / (a - bd)
    u = ur + ak * (wp.float64(cells.u[c]) - ur) - (wp.float64(1.0) - a) * wp.float64(p.r_m) * ca0 * g
    cells.u[c] = float(u)
    cells.ca[c] = float(ca0 * bk)
    ks = float(k)
    cells.syn_sum[c] = cells.syn_sum[c] * wp.pow(p.syn_decay, ks)
    cells.syn_trace[c] = cells.syn_trace[c] * wp.pow(p.syn_decay, ks)
    cells.stdp_trace[c] = cells.stdp_trace[c] * wp.pow(p.stdp_decay, ks)


@wp.func
def integrate_share(
    p: NeuronParams,
    drive: Drive,
    cells: CellState,
    trials: Trials,
    act: ActiveSet,
    step: int,
    cell_position: wp.array(dtype=wp.vec2),
    log: SpikeLog,
    health: wp.array(dtype=wp.int32),
    tid: int,
    threads: int,
    work: WorkCounters,
):
    """Step `step` of thread `tid`'s share of the slots (dense) or of the active set (lazy), out
    of `threads`: the whole of a step's integration, whether one launch or one phase of
    `run_steps` runs it. The loop over cells is inside, so the structs are passed once. `work`
    counts what it touches (kernels/work.py)."""
    n = cells.cell_count
    inv_n = wp.float64(1.0) / wp.float64(n)
    lazy = act.enabled != 0
    cur = step % 2
    nxt = (step + 1) % 2
    exciters_on = step >= drive.exciter_window[0] and step < drive.exciter_window[1]
    # which sub-lists this thread serves, and its stride within them: with at least as many
    # threads as sub-lists, one sub-list and a share of it; with fewer, whole sub-lists
    lists = int(1)
    if lazy:
        lists = act.lists
    j_first = tid
    j_step = threads
    k_first = int(0)
    k_stride = int(1)
    if threads >= lists:
        j_first = tid % lists
        j_step = lists
        k_first = tid / lists
        k_stride = threads / lists
    known_b = int(-1)
    trial_step = int(0)
    inhibition = float(0.0)
    key = wp.uint64(0)
    done = int(0)
    centre = wp.vec2(0.0, 0.0)  # the trial's sensory bump, read once per trial
    n_cells = int(0)  # work counted (kernels/work.py)
    n_spikes = int(0)
    n_catch_ups = int(0)
    n_atomics = int(0)
    n_bytes = wp.int64(0)
    for j in range(j_first, lists, j_step):
        r = cur * lists + j
        total = trials.count * n
        if lazy:
            total = act.count[r]
            n_bytes += wp.int64(4)
        for k in range(k_first, total, k_stride):
            c = k
            if lazy:
                c = act.cells[r * act.sub_capacity + k]
                n_bytes += wp.int64(4)
            b = trial_of(c, n, inv_n)
            if b != known_b:
                known_b = b
                done = trials.done[b]
                trial_step = trials.steps[b]
                inhibition = trials.inhibition_current[b]
                n_bytes += wp.int64(12)
                if p.noise_std > 0.0 or p.injected_spike_probability > 0.0:
                    key = trial_noise_key(p.seed, trials.key[b], trial_step)
                    n_bytes += wp.int64(4)
                if drive.amplitude != 0.0:
                    on = b
                    if drive.center_on_path != 0:
                        on = trial_step % drive.center.shape[0]
                    centre = drive.center[on]
                    n_bytes += wp.int64(8)
            if done != 0:
                continue
            i = c - b * n
            n_cells += 1
            n_bytes += wp.int64(24)
            if lazy:
                last = cells.last_update[c]
                if last < step - 1:
                    catch_up(p, cells, c, step - 1 - last)
                    n_catch_ups += 1
                    n_bytes += wp.int64(40)
                cells.last_update[c] = step
                n_bytes += wp.int64(8)

            current = float(0.0)
            if p.synaptic != 0:
                # Synaptic state: weights delivered during the previous step arrive now (one-step delay).
                s = cells.syn_sum[c] * p.syn_decay + float(cells.syn_arrival[c]) * FIXED_TO_FLOAT
                cells.syn_arrival[c] = wp.int64(0)
                cells.syn_sum[c] = s
                n_bytes += wp.int64(44)
                if s != 0.0:  # Eq. 3: a_syn tanh(b_syn #active inputs) sum_j w_j i_j
                    if p.supralinear != 0:
                        current = p.gain_table[wp.min(cells.active_inputs[c], p.gain_table.shape[0] - 1)] * s
                        n_bytes += wp.int64(8)
                    else:
                        current = p.a_syn * s
                # Traces of this cell's own spikes before this step. syn_trace is the current i_j its
                # synapses carry now (a spike in step n is felt from step n + 1); stdp_trace is the
                # exp(-lag / tau_stdp) sum that Eq. 7 integrates.
                y = cells.syn_trace[c] * p.syn_decay
                z = cells.stdp_trace[c]
                if cells.last_spike_step[c] == step - 1:
                    y += 1.0
                    z += 1.0
                cells.syn_trace[c] = y
                cells.stdp_trace[c] = z * p.stdp_decay

            if drive.amplitude != 0.0 and trial_step < drive.bump_steps:
                x = cell_position[i]
                n_bytes += wp.int64(8)
                bump = bump_current(drive.amplitude, drive.inv_two_sigma2, drive.cutoff2, x - centre)
                if bump != 0.0 and drive.sight_gate != 0:  # a field does not reach through a wall
                    if not in_sight(drive.sight, x, centre):
                        bump = 0.0
                current += bump
            if exciters_on:
                n_bytes += wp.int64(8)
                if step >= drive.cell_on_step[i] and step < drive.cell_off_step[i]:
                    current += drive.cell_amplitude[i]
                    n_bytes += wp.int64(4)
            current -= inhibition  # Eq. 6
            ca = cells.ca[c]
            current -= ca  # adaptation, Eq. 1
            if p.noise_std > 0.0:
                current += p.noise_std * unit_normal(cell_noise_bits(key, i), p.noise_generator)
            if p.osc_amplitude != 0.0:
                current += p.osc_amplitude * wp.sin(p.osc_omega * float(trial_step) * p.dt)
            ca = ca * p.ca_decay  # Eq. 2

            refractory = cells.refractory[c]
            v = p.u_reset
            if refractory > 0:
                refractory -= 1
            else:
                # Eq. 1 integrated exactly over the step for the input held constant.
                u_inf = p.u_rest + p.r_m * current
                v = u_inf + (cells.u[c] - u_inf) * p.membrane_decay
                if not wp.isfinite(v) or wp.abs(v) > MEMBRANE_LIMIT:
                    wp.atomic_cas(health, 0, 0, step + 1)  # the first bad step; the host stops the run there
                    n_atomics += 1
                    n_bytes += wp.int64(8)
                    v = p.u_reset
                injected = False
                if p.injected_spike_probability > 0.0:  # Fig. 5: a current pulse that fires the cell
                    injected = unit_uniform(cell_noise_bits(key ^ INJECTION_STREAM, i)) < p.injected_spike_probability
                if p.silencing != 0:
                    n_bytes += wp.int64(4)
                    if p.silenced[i] != 0:  # inside a new obstacle: held at reset, never fires
                        v = p.u_reset
                        injected = False
                if v >= p.threshold or injected:
                    v = p.u_reset
                    refractory = p.refractory_steps
                    ca = ca + p.ca_increment
                    cells.prev_spike_step[c] = cells.last_spike_step[c]
                    cells.last_spike_step[c] = step
                    if cells.spike_total[c] == 0:
                        cells.first_spike_step[c] = step
                        wp.atomic_add(trials.first_spikes, b, 1)
                        n_atomics += 1
                        n_bytes += wp.int64(12)
                    cells.spike_total[c] = cells.spike_total[c] + 1
                    append_spike(log, c, step)
                    wp.atomic_add(trials.spikes, b, 1)
                    n_spikes += 1
                    n_atomics += 2
                    n_bytes += wp.int64(52)
                    if drive.pull != 0:
                        d = cell_position[i] - drive.center[b]  # Eq. 10
                        wp.atomic_add(trials.force, 2 * b, to_fixed(d[0]))
                        wp.atomic_add(trials.force, 2 * b + 1, to_fixed(d[1]))
                        n_atomics += 2
                        n_bytes += wp.int64(48)
            cells.refractory[c] = refractory
            cells.ca[c] = ca
            cells.u[c] = v
            if lazy:
                # listed for the next step while refractory or with an active input; only this
                # thread lists c during integration, so no compare-and-swap is needed
                n_bytes += wp.int64(4)
                if refractory > 0 or cells.active_inputs[c] > 0:
                    list_slot(act, c, nxt)
                    n_atomics += 1
                    n_bytes += wp.int64(12)
                else:
                    act.flag[c] = 0
                    n_bytes += wp.int64(4)
    add_work(work, step, INTEGRATE, n_cells, 0, n_atomics, n_bytes, n_spikes, n_catch_ups)


@wp.kernel
def integrate_cells(
    p: NeuronParams,
    drive: Drive,
    cells: CellState,
    trials: Trials,
    act: ActiveSet,
    clock: wp.array(dtype=wp.int32),
    cell_position: wp.array(dtype=wp.vec2),
    log: SpikeLog,
    health: wp.array(dtype=wp.int32),
    running: wp.array(dtype=wp.int32),
    live: wp.array(dtype=wp.int32),
    threads: int,
    work: WorkCounters,
):
    """One step's integration as its own launch (a captured loop replays it). `running` is the
    block's loop condition; the rest of this step reads `live`, its copy, since end_step clears
    `running` while its own threads still run."""
    tid = wp.tid()
    if running[0] == 0:
        if tid == 0:
            live[0] = 0
        return  # the run ended earlier in this captured block
    if tid == 0:
        live[0] = 1
    integrate_share(p, drive, cells, trials, act, clock[0], cell_position, log, health, tid, threads, work)


@wp.kernel
def catch_up_cells(p: NeuronParams, cells: CellState, clock: wp.array(dtype=wp.int32)):
    """Bring every quiet slot up to the last completed step, so the state can be read."""
    c = wp.tid()
    done = clock[0] - 1
    last = cells.last_update[c]
    if last < done:
        catch_up(p, cells, c, done - last)
        cells.last_update[c] = done
