"""The sheet on a device: fixed data (cells, synapses), changing state, and the step loop.

One step, in order (the schedule every phase shares):
  1. integrate_neurons   every cell (Eq. 1-3, 6); spikes are appended to the spike log
  2. deliver_spikes      outgoing synapses of this step's spikes (Eq. 3 bookkeeping)
  3. stdp_on_pre/post    synapses of this step's spikes, when the polarity d != 0 (Eq. 7-8)
  4. phase hooks         e.g. exploration pairs, the agent's move (Eq. 10-11)
  5. expire_spikes       inputs whose active window closes now
  6. decay_weights       every synapse, only when a != 0
  7. end_step            global inhibition (Eq. 4-6), clock
Kernels after the first handle only the spikes of the step, so a quiet sheet costs one launch
over the cells.

Two ways to drive it, with the same kernels and the same results:
- eager (`step`): the host reads the spike count once per step and sizes the event launches to
  it; the CPU's way, where a launch costs what its threads cost.
- graph (`run` with graph mode on): blocks of steps are captured once and replayed with the
  event launches sized to a fixed capacity of spikes per step (threads beyond the step's count
  return at once), so the host neither waits nor launches per step; CUDA's way. A step with more
  spikes than the capacity sets a flag and the run stops with an error instead of dropping any.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import warp as wp

from . import interrupt
from . import kernels as K
from .params import ModelParameters

NEVER = -(1 << 30)
HEALTH_EVERY = 500  # steps between checks of the blow-up flag
GRAPH_BLOCK_MAX = 200  # longest block of steps captured in graph mode


class PlanningError(RuntimeError):
    """The run cannot go on for a reason its message explains (not a bug)."""


class NumericalError(PlanningError):
    """The simulation left the range where its numbers mean anything."""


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
    bump_follows_clock: bool = False


def next_power_of_two(n: int) -> int:
    return 1 << max(0, int(n - 1).bit_length())


class Sheet:
    """Device arrays of one network and the step loop over them."""

    def __init__(self, positions: np.ndarray, params: ModelParameters, device: str, seed: int, spacing: float):
        self.params = params
        self.device = wp.get_device(device)
        self.seed = int(seed) & 0x7FFFFFFF
        self.spacing = float(spacing)
        self.cell_count = n = len(positions)
        self.inputs_per_cell = params.synapse.inputs_per_cell
        dt = params.neuron.dt
        self.dt = dt
        self.active_steps = max(1, int(round(params.synapse.active_ms / dt)))
        self.ring_steps = next_power_of_two(
            max(self.active_steps + 2, int(params.explore.pair_window * params.explore.pair_tau / dt) + 2)
        )
        d = self.device
        with wp.ScopedDevice(d):
            self.cell_position = wp.array(np.asarray(positions, np.float32), dtype=wp.vec2)
            self.u = wp.full(n, params.neuron.u_rest, dtype=float)
            self.ca = wp.zeros(n, dtype=float)
            self.refractory = wp.zeros(n, dtype=wp.int32)
            self.syn_sum = wp.zeros(n, dtype=float)
            self.syn_arrival = wp.zeros(n, dtype=wp.int64)
            self.active_inputs = wp.zeros(n, dtype=wp.int32)
            self.syn_trace = wp.zeros(n, dtype=float)
            self.stdp_trace = wp.zeros(n, dtype=float)
            self.last_spike_step = wp.full(n, NEVER, dtype=wp.int32)
            self.prev_spike_step = wp.full(n, NEVER, dtype=wp.int32)
            self.first_spike_step = wp.full(n, -1, dtype=wp.int32)
            self.spike_total = wp.zeros(n, dtype=wp.int32)
            self.clock = wp.zeros(1, dtype=wp.int32)
            self.health = wp.zeros(1, dtype=wp.int32)  # 1 + first step with a non-finite or runaway membrane
            self.inhibition_drive = wp.zeros(1, dtype=float)
            self.inhibition_current = wp.zeros(1, dtype=float)
            # the log holds at least two graph blocks of full steps, so nothing wraps unread
            cap = next_power_of_two(max(1 << 16, 16 * n, 2 * GRAPH_BLOCK_MAX * max(1024, n // 16)))
            self.log = K.SpikeLog()
            self.log.cell = wp.zeros(cap, dtype=wp.int32)
            self.log.step = wp.zeros(cap, dtype=wp.int32)
            self.log.head = wp.zeros(1, dtype=wp.int64)
            self.log.capacity = cap
            self.log.step_start = wp.zeros(self.ring_steps, dtype=wp.int64)
            self.log.ring_steps = self.ring_steps
            self.log.overflow = wp.zeros(1, dtype=wp.int32)
            self.log.step_capacity = n
            self.bump_center = wp.zeros(1, dtype=wp.vec2)
            self.exciter_amplitude = wp.zeros(n, dtype=float)
            self.exciter_on = wp.zeros(n, dtype=wp.int32)
            self.exciter_off = wp.zeros(n, dtype=wp.int32)
        self.synapses: K.Synapses | None = None
        self.max_out_degree = 0
        self.step_index = 0
        self._head = 0
        self._counts = np.zeros(self.ring_steps, dtype=np.int64)
        self._cmds: dict[str, wp.Launch] = {}
        self._phase: PhaseSettings | None = None
        self._events: list[tuple[wp.Launch, int]] = []  # launches sized per spike of the step
        self._fixed: list[wp.Launch] = []  # launches of fixed size run every step
        self.graph_mode = self.device.is_cuda
        """Replay captured blocks of steps (default on CUDA) instead of launching step by step."""
        self.step_capacity = max(1024, n // 16)
        """Spikes per step that graph mode can handle (an overflow stops the run)."""
        self._graph = None
        self._graph_block = 0
        self._last_active = -1
        self._phase_head = 0
        self.spike_sink: Callable[[np.ndarray, np.ndarray], None] | None = None
        self.observers: list[Callable[[int], None]] = []
        """Called with the step index after every step, in every phase (recorders, probes)."""
        self._drained = 0
        self._head_view = None if self.device.is_cuda else self.log.head.numpy()

    # ---- synapses -------------------------------------------------------------------------
    def set_synapses(self, pre: np.ndarray, weights: np.ndarray) -> None:
        """Install incoming synapses: pre[j, k] is the k-th input of cell j (-1: none)."""
        n, m = pre.shape
        assert n == self.cell_count and m == self.inputs_per_cell
        flat_pre = pre.reshape(-1).astype(np.int32)
        valid = np.flatnonzero(flat_pre >= 0)
        order = valid[np.argsort(flat_pre[valid], kind="stable")]
        degree = np.bincount(flat_pre[valid], minlength=n)
        out_start = np.concatenate([[0], np.cumsum(degree)]).astype(np.int32)
        self.max_out_degree = int(degree.max()) if len(degree) else 0
        with wp.ScopedDevice(self.device):
            s = K.Synapses()
            s.pre = wp.array(flat_pre, dtype=wp.int32)
            s.w = wp.array(np.asarray(weights, np.float32).reshape(-1), dtype=float)
            s.inputs_per_cell = m
            s.out_start = wp.array(out_start, dtype=wp.int32)
            s.out_synapse = wp.array(order.astype(np.int32) if len(order) else np.zeros(1, np.int32), dtype=wp.int32)
        self.synapses = s
        self._cmds.clear()

    def weights(self) -> np.ndarray:
        return self.synapses.w.numpy().reshape(self.cell_count, self.inputs_per_cell).copy()

    def set_weights(self, weights: np.ndarray) -> None:
        self.synapses.w.assign(np.asarray(weights, np.float32).reshape(-1))

    # ---- state -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Every cell at rest, no spikes remembered; weights and the clock are kept."""
        self.u.fill_(self.params.neuron.u_rest)
        for a in (self.ca, self.syn_sum, self.syn_trace, self.stdp_trace):
            a.zero_()
        for a in (self.refractory, self.syn_arrival, self.active_inputs, self.spike_total):
            a.zero_()
        self.last_spike_step.fill_(NEVER)
        self.prev_spike_step.fill_(NEVER)
        self.first_spike_step.fill_(-1)
        self.inhibition_drive.zero_()
        self.inhibition_current.zero_()
        self.check_health()
        self.exciter_on.zero_()
        self.exciter_off.zero_()
        self.log.overflow.zero_()
        self._counts[:] = 0
        self._last_active = -1

    def set_exciters(self, amplitude: np.ndarray, on_step: np.ndarray, off_step: np.ndarray) -> None:
        self.exciter_amplitude.assign(np.asarray(amplitude, np.float32))
        self.exciter_on.assign(np.asarray(on_step, np.int32))
        self.exciter_off.assign(np.asarray(off_step, np.int32))

    # ---- phases ------------------------------------------------------------------------------
    def begin_phase(self, phase: PhaseSettings, bump_center: wp.array | None = None) -> None:
        """Record the launches of a phase; `bump_center` is the sensory bump's position array
        ([1] for a moving agent, or one entry per step when the bump follows the clock)."""
        p = self.params
        nprm = K.NeuronParams()
        nprm.dt = self.dt
        nprm.r_m = p.neuron.resistance
        nprm.u_rest = p.neuron.u_rest
        nprm.threshold = p.neuron.threshold
        nprm.u_reset = p.neuron.u_reset
        nprm.membrane_decay = math.exp(-self.dt / p.neuron.tau_m)
        nprm.refractory_steps = int(round(p.neuron.refractory / self.dt))
        nprm.ca_decay = math.exp(-self.dt / p.neuron.tau_ca)
        nprm.ca_increment = p.neuron.ca_increment * phase.adaptation_scale
        nprm.syn_decay = math.exp(-self.dt / p.synapse.tau_syn)
        nprm.a_syn = p.synapse.a_syn * phase.synaptic_gain
        nprm.b_syn = p.synapse.b_syn
        nprm.supralinear = 1 if p.synapse.summation == "supralinear" else 0
        nprm.stdp_decay = math.exp(-self.dt / p.stdp.tau)
        nprm.noise_std = p.neuron.noise_std if phase.noise else 0.0
        nprm.seed = self.seed
        nprm.osc_amplitude = p.oscillation.amplitude
        nprm.osc_omega = 2.0 * math.pi * p.oscillation.frequency / 1000.0

        drive = K.Drive()
        drive.center = bump_center if bump_center is not None else self.bump_center
        drive.amplitude = phase.bump_amplitude
        sigma = phase.bump_sigma * self.spacing
        drive.inv_two_sigma2 = 1.0 / (2.0 * sigma * sigma)
        drive.cutoff2 = (4.0 * sigma) ** 2
        drive.center_follows_clock = 1 if phase.bump_follows_clock else 0
        drive.center_step0 = self.step_index
        drive.cell_amplitude = self.exciter_amplitude
        drive.cell_on_step = self.exciter_on
        drive.cell_off_step = self.exciter_off

        inh = K.Inhibition()
        inh.drive = self.inhibition_drive
        inh.current = self.inhibition_current
        inh.decay = math.exp(-self.dt / p.inhibition.tau)
        inh.increment = p.inhibition.increment
        inh.threshold = p.inhibition.threshold
        inh.gain = p.inhibition.gain if phase.inhibition else 0.0

        sp = K.StdpParams()
        sp.polarity = phase.polarity
        sp.amplitude_causal = p.stdp.amplitude_causal
        sp.amplitude_anticausal = p.stdp.amplitude_anticausal
        sp.w_min = p.stdp.w_min
        sp.decay_per_step = p.stdp.decay * self.dt
        sp.syn_decay = nprm.syn_decay

        self.log.step_capacity = self.step_capacity if self.graph_mode else self.cell_count
        d = self.device
        c = {}
        c["neurons"] = wp.launch(
            K.integrate_neurons,
            dim=self.cell_count,
            inputs=[nprm, drive, self.clock, self.inhibition_current, self.cell_position, self.u, self.ca,
                    self.refractory, self.syn_sum, self.syn_arrival, self.active_inputs, self.syn_trace,
                    self.stdp_trace, self.last_spike_step, self.prev_spike_step, self.first_spike_step,
                    self.spike_total, self.log, self.health],
            device=d, record_cmd=True,
        )
        c["end"] = wp.launch(K.end_step, dim=1, inputs=[self.clock, self.log, inh], device=d, record_cmd=True)
        s = self.synapses
        transmit = phase.transmit and s is not None
        if transmit:
            c["deliver"] = wp.launch(
                K.deliver_spikes, dim=1,
                inputs=[self.clock, self.log, s, self.active_steps, self.prev_spike_step, self.syn_arrival,
                        self.active_inputs],
                device=d, record_cmd=True,
            )
            c["expire"] = wp.launch(
                K.expire_spikes, dim=1,
                inputs=[self.clock, self.log, s, self.active_steps, self.last_spike_step, self.active_inputs],
                device=d, record_cmd=True,
            )
        if transmit and phase.polarity != 0.0:
            c["stdp_pre"] = wp.launch(
                K.stdp_on_pre, dim=1,
                inputs=[self.clock, self.log, s, max(self.max_out_degree, 1), sp, self.stdp_trace,
                        self.syn_trace, self.syn_arrival],
                device=d, record_cmd=True,
            )
            c["stdp_post"] = wp.launch(
                K.stdp_on_post, dim=1,
                inputs=[self.clock, self.log, s, sp, self.stdp_trace, self.syn_trace, self.last_spike_step,
                        self.syn_arrival],
                device=d, record_cmd=True,
            )
        if transmit and p.stdp.decay != 0.0:
            c["decay"] = wp.launch(
                K.decay_weights, dim=self.cell_count * self.inputs_per_cell,
                inputs=[self.clock, s, sp, self.syn_trace, self.last_spike_step, self.syn_arrival],
                device=d, record_cmd=True,
            )
        if not transmit:
            # nothing is delivered in this phase, so nothing may expire later: drop the
            # active-input bookkeeping of earlier deliveries with it
            self.active_inputs.zero_()
            self._counts[:] = 0
        self._cmds = c
        self._phase = phase
        self._events = []
        if "deliver" in c:
            self._events.append((c["deliver"], 1))
        if "stdp_pre" in c:
            self._events.append((c["stdp_pre"], max(self.max_out_degree, 1)))
            self._events.append((c["stdp_post"], self.inputs_per_cell))
        self._fixed = []
        self._graph = None
        self._phase_head = self._head

    def add_event_launch(self, launch: wp.Launch, threads_per_spike: int = 1) -> None:
        """A phase's own kernel over the spikes of each step (e.g. exploration pairs)."""
        self._events.append((launch, threads_per_spike))
        self._graph = None

    def add_step_launch(self, launch: wp.Launch) -> None:
        """A phase's own kernel of fixed size, every step (e.g. the agent's move)."""
        self._fixed.append(launch)
        self._graph = None

    @property
    def spikes_so_far(self) -> int:
        """Spikes logged since the sheet was made (as of the last completed step)."""
        return self._head

    # ---- the step ----------------------------------------------------------------------------
    def _read_head(self) -> int:
        if self._head_view is not None:
            return int(self._head_view[0])
        return int(self.log.head.numpy()[0])

    def step(self) -> int:
        """Advance one step eagerly; returns the number of spikes in it."""
        interrupt.check()
        c = self._cmds
        c["neurons"].launch()
        head = self._read_head()
        count = head - self._head
        if count:
            for launch, per_spike in self._events:
                launch.set_dim(count * per_spike)
                launch.launch()
            self._last_active = self.step_index
        for launch in self._fixed:
            launch.launch()
        if "expire" in c:
            old = self.step_index - self.active_steps
            n_old = int(self._counts[old % self.ring_steps]) if old >= 0 else 0
            if n_old:
                c["expire"].set_dim(n_old)
                c["expire"].launch()
        if "decay" in c:
            c["decay"].launch()
        c["end"].launch()
        self._counts[self.step_index % self.ring_steps] = count if "deliver" in c else 0
        self._after_steps(1, head)
        return count

    def _after_steps(self, steps: int, head: int) -> None:
        self.step_index += steps
        self._head = head
        if self.spike_sink is not None and head - self._drained >= self.log.capacity // 4:
            self.drain()
        if self.step_index % HEALTH_EVERY < steps:
            self.check_health()
        for observe in self.observers:
            observe(self.step_index)

    # ---- graph mode --------------------------------------------------------------------------
    def _launch_fixed_size_step(self) -> None:
        c = self._cmds
        cap = self.step_capacity
        c["neurons"].launch()
        for launch, per_spike in self._events:
            launch.set_dim(cap * per_spike)
            launch.launch()
        for launch in self._fixed:
            launch.launch()
        if "expire" in c:
            c["expire"].set_dim(cap)
            c["expire"].launch()
        if "decay" in c:
            c["decay"].launch()
        c["end"].launch()

    def _capture(self, block: int) -> None:
        with wp.ScopedCapture(device=self.device) as capture:
            for _ in range(block):
                self._launch_fixed_size_step()
        self._graph, self._graph_block = capture.graph, block

    def _sync_counts(self) -> None:
        """After graph steps, recover the host's per-step spike counts from the device ring."""
        starts = self.log.step_start.numpy()
        head = self._read_head()
        for k in range(1, min(self.ring_steps, self.step_index + 1)):
            s = self.step_index - k
            end = head if k == 1 else int(starts[(s + 1) % self.ring_steps])
            self._counts[s % self.ring_steps] = end - int(starts[s % self.ring_steps]) if "deliver" in self._cmds else 0

    def run(self, steps: int, until: Callable[[], bool] | None = None, block: int = GRAPH_BLOCK_MAX) -> int:
        """Advance up to `steps` steps; stop early once `until()` is true (checked after every
        step in eager mode, after every block of `block` steps in graph mode). Returns the
        number of steps taken."""
        if not self.graph_mode:
            for k in range(steps):
                self.step()
                if until is not None and until():
                    return k + 1
            return steps
        block = min(block, GRAPH_BLOCK_MAX)
        done = 0
        while steps - done >= block:
            interrupt.check()
            if self._graph is None or self._graph_block != block:
                self._capture(block)
            wp.capture_launch(self._graph)
            head = self._read_head()
            if int(self.log.overflow.numpy()[0]):
                raise PlanningError(f"more than {self.step_capacity} spikes in one step: raise Sheet.step_capacity")
            self._after_steps(block, head)
            done += block
            if until is not None and until():
                return done
        if done < steps:
            self._sync_counts()
            for _ in range(steps - done):
                self.step()
                done += 1
                if until is not None and until():
                    break
        return done

    def last_activity_step(self) -> int:
        """Step of the most recent spike in this phase (-1: none yet)."""
        if self._head == self._phase_head:
            return -1
        if not self.graph_mode:
            return self._last_active
        k = (self._head - 1) % self.log.capacity
        return int(self.log.step[k : k + 1].numpy()[0])

    def check_health(self) -> None:
        """Raise NumericalError if a membrane went non-finite or ran away since the last check."""
        bad = int(self.health.numpy()[0])
        if bad:
            phase = self._phase.name if self._phase else "?"
            raise NumericalError(
                f"numerical blow-up in the {phase} phase at step {bad - 1} ({(bad - 1) * self.dt:.1f} ms): a membrane "
                f"potential became non-finite or exceeded 1e4 mV; likely cause: dt too large for the time constants, "
                f"or weights, gains or drives too strong"
            )

    def drain(self) -> None:
        """Hand the spikes logged since the last drain to `spike_sink`."""
        if self.spike_sink is None or self._head == self._drained:
            self._drained = self._head
            return
        cap = self.log.capacity
        if self._head - self._drained > cap:
            raise PlanningError("the spike log overflowed before it was read: fewer spikes per step or a larger log")
        cells = self._log_range(self.log.cell, self._drained, self._head)
        steps = self._log_range(self.log.step, self._drained, self._head)
        order = np.lexsort((cells, steps))
        self.spike_sink(cells[order], steps[order])
        self._drained = self._head

    def _log_range(self, array: wp.array, first: int, last: int) -> np.ndarray:
        """Events first..last-1 of a log array, copying only those (the ring may wrap once)."""
        cap = self.log.capacity
        a, b = first % cap, last % cap
        if last - first == 0:
            return np.zeros(0, np.int32)
        if a < b:
            return array[a:b].numpy()
        return np.concatenate([array[a:cap].numpy(), array[0:b].numpy()])

