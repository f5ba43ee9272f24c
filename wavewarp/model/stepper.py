"""The step loop: one phase's launches over a network and a state, driven eagerly or captured.

One step, in order (the schedule every phase shares):
  1. integrate_cells       every slot (dense) or the active set (lazy): Eq. 1-3, 6; spikes go to
                           the spike log, to their trial's spike count and, navigating, its force
  2. propagate_spikes      the synapses of this step's spikes: delivery, STDP (Eq. 7-8) and
     or accumulate_coactivity   expiry of inputs; or, exploring, the spike pairs
  (2b. decay_weights       every synapse, only when Eq. 7's a != 0)
  3. end_step              per trial: inhibition (Eq. 4-6), the agent (Eq. 10-11); then the clock,
                           the log's step ring, the active set and the stop condition
Every kernel reads this step's spike count from the device, so no step needs the host.
Counting (`Stepper.count_work`, off by default) adds what each stage touches into a small
device array (kernels/work.py); the host reads it after each run of steps into a `WorkTally`.

Three drivers, the same step and bit-identical results:
- fused (the default): a block of steps runs inside one launch of `run_steps`, the three
  launches' bodies as phases of one persistent kernel with a barrier between them (one thread
  block for a small sheet, a grid of resident blocks for a large one, one thread on the CPU);
  the host reads two integers per block;
- captured (`fused = False`): a block of steps runs as one `wp.capture_while` replay of the
  three launches that stops on the device when the phase's stop condition holds or the block is
  used;
- eager (`graph_mode = False`): the launches one step at a time, bit-identical to captured;
  `step()` steps once and brings every quiet cell up to date so the state can be read (in the
  lazy path, equal to a run to rounding of the closed-form decays).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import warp as wp

from .. import kernels as K
from ..kernels.fixed_point import FIXED_SCALE
from ..kernels.run_steps import make_run_steps
from ..kernels.work import COLUMNS as WORK_COLUMNS
from ..errors import NumericalError, PlanningError
from .kernel_params import (
    PhaseSettings,
    allows_lazy,
    drive_params,
    inhibition_params,
    neuron_params,
    stdp_params,
    transmission_params,
)
from .batch import current_member
from .network import Network
from .state import SheetState
from .work import WorkTally

FAR_FUTURE = (1 << 31) - 1
CUDA_EVENT_THREADS = 1 << 16
CUDA_ACTIVE_THREADS = 1 << 18
"""Threads of the lazy integration on CUDA: a front of a 1M-cell sheet keeps ~100k cells busy."""
CUDA_UNROLL = 4
"""Steps per iteration of a captured loop on CUDA, to spread the cost of the loop's condition."""
CUDA_LISTS = 64
"""Sub-lists of the active set on CUDA, so that pushes contend for 64 counters, not one."""
CUDA_LANES = 32
"""Threads that share one spike's synapses on CUDA (a warp)."""
FUSED_BY_DEFAULT = {"cpu": True, "cuda": os.environ.get("WAVEWARP_FUSED", "1") != "0"}
"""Whether a new stepper runs blocks of steps fused (`run_steps`) or as a captured loop, by
device kind; both give the same spikes. Fused on the CPU too: no launch per phase, so on the
T-maze exploration took ~14 % and navigation ~30 % less time there (benchmarks/RESULTS.md).
`WAVEWARP_FUSED=0` in the environment makes CUDA run the captured loop: the fallback for a card
or driver on which the fused loop's grid barrier cannot hold all its blocks at once."""
NEW_STEPPER_HOOKS: list[Callable[[Stepper], None]] = []
"""Called with every new stepper once it is made: a measuring tool's way to count or time the
steppers a whole plan makes (benchmarks/gpu_profile.py); empty in normal use."""
FUSED_BLOCK_DIM = 256
"""Threads of a block of `run_steps` on CUDA."""
FUSED_BLOCKS_PER_SM = 2
"""Blocks of `run_steps` that its launch bounds guarantee to fit on one multiprocessor at once:
the grid barrier needs every block resident."""
FUSED_SLOTS_PER_BLOCK = 16384
"""Cell slots per block of `run_steps` on CUDA: a sheet of up to this many runs in one block,
whose barrier costs next to nothing; a larger one spreads over more blocks, up to every
multiprocessor's share."""


@dataclass(frozen=True)
class StopRule:
    """When a run of steps ends on its own, besides its step budget."""

    quiet_steps: int | None = None
    """End once no cell has fired for this many steps after `last_exciter` (the wave)."""
    last_exciter: int = 0
    all_trials_done: bool = False
    """End once every trial of the batch has finished (navigation)."""


@dataclass
class Coactivity:
    """Exploration's pair table and window, for `accumulate_coactivity`."""

    table: K.PairTable
    window_steps: int
    amount_by_lag: wp.array
    """[window_steps + 1] fixed-point exp(-lag dt / tau) per lag in steps, made in float64 on the
    host so that every device adds the same amounts."""

    def __post_init__(self):
        if self.amount_by_lag.shape[0] != self.window_steps + 1:
            raise ValueError(f"amount_by_lag has {self.amount_by_lag.shape[0]} lags, the window "
                             f"{self.window_steps + 1}: the kernel would read past it")

    @classmethod
    def of(cls, table: K.PairTable, window_steps: int, dt_ms: float, tau_ms: float, device) -> Coactivity:
        lags = np.arange(window_steps + 1, dtype=np.float64)
        amounts = np.rint(np.exp(-lags * dt_ms / tau_ms) * float(FIXED_SCALE)).astype(np.int64)
        return cls(table, window_steps, wp.array(amounts, dtype=wp.int64, device=device))


_FUSED_KERNELS: dict[int, wp.Kernel] = {}


def fused_kernel(block_dim: int) -> wp.Kernel:
    """The `run_steps` variant for blocks of `block_dim` threads (one module each, made once)."""
    if block_dim not in _FUSED_KERNELS:
        _FUSED_KERNELS[block_dim] = make_run_steps(block_dim, FUSED_BLOCKS_PER_SM if block_dim <= 512 else 1)
    return _FUSED_KERNELS[block_dim]


class Stepper:
    """Launches of one phase at a time over (network, state)."""

    def __init__(self, network: Network, state: SheetState, stop_check: Callable[[], None] | None = None):
        self.network = network
        self.state = state
        self.stop_check = stop_check
        """Called between blocks of steps (and before each eager step); raises to stop a run."""
        self.device = network.device
        self.params = network.params
        self.graph_mode = True
        """Replay captured blocks of steps (default) instead of launching step by step."""
        cuda = self.device.is_cuda
        self.fused = FUSED_BY_DEFAULT["cuda" if cuda else "cpu"]
        """Run a block of steps inside one `run_steps` launch rather than as a captured loop of
        three launches (default: `FUSED_BY_DEFAULT`); `graph_mode` False overrides it."""
        self.fused_block_dim = FUSED_BLOCK_DIM if cuda else 1
        """Threads of a `run_steps` block (on the CPU more than one needs wp.config.enable_cpu_blocks)."""
        self.fused_blocks: int | None = None
        """Blocks of a `run_steps` launch (None: by the sheet's size); on the CPU always one."""
        self.steps_per_iteration = CUDA_UNROLL if cuda else 1
        """Steps in one iteration of the captured loop; steps after the stop are no-ops."""
        self.threads = CUDA_EVENT_THREADS if cuda else 1
        """Threads of the grid-stride launches over events: a multiple of `lanes`."""
        self.active_threads = CUDA_ACTIVE_THREADS if cuda else 1  # read at creation
        """Threads of the grid-stride launch over the active set: a multiple of its sub-lists."""
        self.lanes = CUDA_LANES if cuda else 1
        """Threads that share one spike's synapses."""
        self.step_index = 0
        """The global step: a host copy of state.clock after the last completed step."""
        self.spike_sink: Callable[[np.ndarray, np.ndarray], None] | None = None
        """Receives (cell slots, steps) of logged spikes, sorted by step then slot."""
        self.observers: list[Callable[[int], None]] = []
        """Called with the step index after every block of steps (every step when eager)."""
        self.phase: PhaseSettings | None = None
        self.lazy = False
        self._head = 0
        self._drained = 0
        self._phase_head = 0
        self._deliver_since: int | None = 0
        self._launches: list[wp.Launch] = []
        self._graph = None
        self._graph_key = None
        self._stop_key = None
        self._head_view = None if self.device.is_cuda else state.log.head.numpy()
        self.work_tally: WorkTally | None = None
        """Where counted work goes (None: not counted); see `count_work`."""
        self.work_rows = 1
        """Rows of the device counters: steps of one run kept apart (1: the run's totals)."""
        with wp.ScopedDevice(self.device):
            ctl = K.Control()
            ctl.running = wp.zeros(1, dtype=wp.int32)
            ctl.live = wp.zeros(1, dtype=wp.int32)
            ctl.done = wp.zeros(1, dtype=wp.int32)
            ctl.block_left = wp.zeros(1, dtype=wp.int32)
            ctl.stop_at = wp.full(1, FAR_FUTURE, dtype=wp.int32)
            ctl.last_activity = wp.full(1, -1, dtype=wp.int32)
            ctl.last_front = wp.full(1, -1, dtype=wp.int32)
            ctl.finished = wp.zeros(2, dtype=wp.int32)
            ctl.finished_total = wp.zeros(1, dtype=wp.int32)
            ctl.exciter_cells = wp.zeros(network.cell_count, dtype=wp.int32)
            ctl.exciter_count = wp.zeros(1, dtype=wp.int32)
            ctl.exciter_window = wp.zeros(2, dtype=wp.int32)
            ctl.work = self._work_counters()
            self.ctl = ctl
            self._no_center = wp.zeros(1, dtype=wp.vec2)
            self._no_agent, self._no_space = self._disabled_agent()
        self._end_inputs: list | None = None
        self._fused_inputs: list | None = None
        self._barrier = wp.zeros(1, dtype=wp.int32, device=self.device)
        for hook in NEW_STEPPER_HOOKS:
            hook(self)

    # ---- counting ----------------------------------------------------------------------------
    def count_work(self, tally: WorkTally | None, rows: int = 1) -> None:
        """Count what every step touches (kernels/work.py) into `tally`, by phase; None stops.
        `rows` of device counters keep that many steps of a run apart (`tally.keep_steps` needs at
        least the steps of a run). Takes effect at the next `begin_phase`: recorded launches hold
        the flag. Counting changes no result."""
        self.work_tally = tally
        self.work_rows = max(1, int(rows))

    def _work_counters(self) -> K.WorkCounters:
        w = K.WorkCounters()
        on = self.work_tally is not None
        w.enabled = 1 if on else 0
        w.rows = self.work_rows if on else 1
        w.counts = wp.zeros((w.rows, WORK_COLUMNS), dtype=wp.int64, device=self.device)
        return w

    def _harvest_work(self, first_step: int) -> None:
        """Add the counters of the steps since `first_step` to the tally, and clear them."""
        work = self.ctl.work
        if self.work_tally is None or not work.enabled or self.phase is None:
            return
        self.work_tally.add(self.phase.name, first_step, self.step_index - first_step, work.counts.numpy())
        work.counts.zero_()

    # ---- phases ------------------------------------------------------------------------------
    def begin_phase(self, phase: PhaseSettings, *, center: wp.array | None = None,
                    agent: tuple[K.Agent, K.FreeSpace] | None = None, coactivity: Coactivity | None = None) -> None:
        """Build the launches of a phase. `center` is the sensory bump's position array (one per
        trial, or a path when the phase's bump is on a path); `agent` moves with the spikes."""
        net, st, p = self.network, self.state, self.params
        self.phase = phase
        syn = net.synapses
        transmit = phase.transmit and syn is not None
        if not transmit:
            # nothing is delivered in this phase, so nothing may expire later: drop the
            # synaptic state of earlier deliveries with it (the kernels leave it alone meanwhile)
            for a in (st.cells.active_inputs, st.cells.syn_sum, st.cells.syn_arrival, st.cells.syn_trace,
                      st.cells.stdp_trace):
                a.zero_()
            self._deliver_since = None
        elif self._deliver_since is None:
            self._deliver_since = self.step_index
        if phase.polarity != 0.0 and st.batch != 1:
            raise ValueError("plasticity needs a single trial: trials of a batch share the weights")
        lists = st.active.lists
        if self.threads % self.lanes or (self.active_threads >= lists and self.active_threads % lists):
            raise ValueError("threads must be a multiple of lanes, and active_threads of the active set's sub-lists")
        fused_threads = self.blocks_for_fused() * self.fused_block_dim
        if self.fused and (fused_threads % self.lanes or (fused_threads >= lists and fused_threads % lists)):
            raise ValueError(f"the fused loop's {fused_threads} threads must be a multiple of lanes ({self.lanes}) "
                             f"and of the active set's {lists} sub-lists")
        self.lazy = allows_lazy(phase, p)
        st.active.enabled = 1 if self.lazy else 0
        if self.lazy:  # outside a lazy run every cell is up to date
            st.cells.last_update.fill_(self.step_index - 1)
        cuda = self.device.is_cuda
        slots = st.slot_count
        event_threads = self.threads
        drive = drive_params(phase, net.spacing, center if center is not None else self._no_center,
                             st.exciter_amplitude, st.exciter_on, st.exciter_off, self.ctl.exciter_window,
                             pull=agent is not None, sight=self._no_space if net.sight is None else net.sight,
                             sight_gate=net.sight is not None)
        ctl = self.ctl
        ctl.work = self._work_counters()
        self._list_exciters()
        if self.lazy:
            self._seed_active_set()
        d = self.device
        integrate_threads = self.active_threads if self.lazy or not cuda else slots
        nprm = neuron_params(p, phase, net.seed, self.device, net.inputs_per_cell,
                             silenced=net.cell_silenced if net.silenced_count else None)
        self._catch_up = wp.launch(K.catch_up_cells, dim=slots, inputs=[nprm, st.cells, st.clock], device=d,
                                   record_cmd=True)
        launches = [wp.launch(
            K.integrate_cells, dim=integrate_threads,
            inputs=[nprm, drive, st.cells, st.trials, st.active, st.clock,
                    net.cell_position, st.log, st.health, ctl.running, ctl.live, integrate_threads, ctl.work],
            device=d, record_cmd=True)]
        if transmit:
            sp = stdp_params(p, phase)
            launches.append(wp.launch(
                K.propagate_spikes, dim=event_threads,
                inputs=[st.clock, st.log, syn, st.cells, st.active, sp,
                        transmission_params(p, phase, self._deliver_since), ctl, st.exciter_on,
                        st.exciter_off, event_threads, self.lanes],
                device=d, record_cmd=True))
            if p.stdp.decay != 0.0:
                launches.append(wp.launch(K.decay_weights, dim=net.cell_count * net.inputs_per_cell,
                                          inputs=[st.clock, syn, st.cells, sp, ctl.live, ctl.work], device=d,
                                          record_cmd=True))
        if coactivity is not None:
            threads = min(self.threads, 1 << 12)
            launches.append(wp.launch(
                K.accumulate_coactivity, dim=threads,
                inputs=[st.clock, st.log, coactivity.table, coactivity.window_steps,
                        coactivity.amount_by_lag, self.step_index, ctl.live, threads, ctl.work],
                device=d, record_cmd=True))
        agent_struct, space = agent if agent is not None else (self._no_agent, self._no_space)
        inh = inhibition_params(p, phase)
        self._end_inputs = [st.clock, st.log, st.trials, inh, agent_struct, space]
        pairs = coactivity if coactivity is not None else self._no_coactivity()
        self._fused_inputs = [
            nprm, drive, st.cells, st.trials, st.active, st.clock, net.cell_position, st.log, st.health, ctl,
            syn if transmit else self._no_synapses(), stdp_params(p, phase),
            transmission_params(p, phase, self._deliver_since if transmit else 0), st.exciter_on, st.exciter_off,
            1 if transmit else 0, 1 if transmit and p.stdp.decay != 0.0 else 0, self.lanes,
            pairs.table, pairs.window_steps, pairs.amount_by_lag, self.step_index, 1 if coactivity is not None else 0,
            inh, agent_struct, space, self._barrier]
        self._launches = launches
        self._end = None
        self._graph = None
        ctl.last_activity.fill_(-1)
        ctl.last_front.fill_(-1)
        ctl.finished.zero_()
        ctl.finished_total.zero_()
        self._phase_head = self._head
        self._stop_key = None
        self._set_stop(None, StopRule())

    def exciters_changed(self) -> None:
        """The host set new exciters: note when they are on, and in the lazy path list the cells
        they drive."""
        self._list_exciters()
        if self.lazy:
            self._seed_active_set()

    def _list_exciters(self) -> None:
        """The exciter cells, which `end_step` lists in the active set while they are on, and the
        window of steps in which any is on."""
        st = self.state
        amp = st.exciter_amplitude.numpy()
        exc = np.flatnonzero(amp != 0).astype(np.int32)
        on_all, off_all = st.exciter_on.numpy(), st.exciter_off.numpy()
        cells_buf = np.zeros(self.network.cell_count, np.int32)
        cells_buf[:len(exc)] = exc
        self.ctl.exciter_cells.assign(cells_buf)
        self.ctl.exciter_count.assign(np.array([len(exc)], np.int32))
        window = [int(on_all[exc].min()), int(off_all[exc].max())] if len(exc) else [FAR_FUTURE, FAR_FUTURE]
        self.ctl.exciter_window.assign(np.array(window, np.int32))

    def _seed_active_set(self) -> None:
        """List the slots that are not quiet now, for the next lazy step."""
        st, step = self.state, self.step_index
        c = st.cells
        on = st.exciter_on.numpy()
        off = st.exciter_off.numpy()
        amp = st.exciter_amplitude.numpy()
        excited = np.tile((amp != 0) & (on <= step) & (step < off), st.batch)
        busy = (c.refractory.numpy() > 0) | (c.active_inputs.numpy() > 0) | (c.syn_arrival.numpy() != 0) | excited
        slots = np.flatnonzero(busy).astype(np.int32)
        a = st.active
        cells = np.zeros(2 * a.lists * a.sub_capacity, np.int32)
        count = np.zeros(2 * a.lists, np.int32)
        for j in range(a.lists):
            mine = slots[(slots & (a.lists - 1)) == j]
            r = (step % 2) * a.lists + j
            cells[r * a.sub_capacity + np.arange(len(mine))] = mine
            count[r] = len(mine)
        flag = np.zeros(st.slot_count, np.int32)
        flag[slots] = 1
        st.active.cells.assign(cells)
        st.active.count.assign(count)
        st.active.flag.assign(flag)

    def _set_stop(self, max_steps: int | None, rule: StopRule) -> None:
        ctl = self.ctl
        ctl.stop_at.fill_(FAR_FUTURE if max_steps is None else self.step_index + int(max_steps))
        if rule == self._stop_key:
            return
        ctl.wait_quiet = 1 if rule.quiet_steps is not None else 0
        ctl.quiet_steps = int(rule.quiet_steps or 0)
        ctl.last_exciter = int(rule.last_exciter)
        ctl.wait_trials = 1 if rule.all_trials_done else 0
        self._stop_key = rule
        self._end = wp.launch(K.end_step, dim=self.state.batch, inputs=self._end_inputs + [ctl],
                              device=self.device, record_cmd=True)
        self._graph = None

    def _launch_step(self) -> None:
        for launch in self._launches:
            launch.launch()
        self._end.launch()

    def _launch_steps(self) -> None:
        for _ in range(self.steps_per_iteration):
            self._launch_step()

    def _capture(self) -> None:
        with wp.ScopedCapture(device=self.device) as capture:
            wp.capture_while(self.ctl.running, self._launch_steps)
        self._graph = capture.graph

    def reset(self, keys: np.ndarray | None = None) -> None:
        """Every cell at rest (see SheetState.reset); spikes before now are never expired."""
        self.check_health()
        self.state.reset(self.step_index, keys)
        self._deliver_since = self.step_index

    def set_clock(self, step: int) -> None:
        """Continue at global `step` (e.g. after another state's phase ran meanwhile)."""
        st = self.state
        st.clock.fill_(int(step))
        k = int(step) % st.log.ring_steps
        st.log.step_start[k:k + 1].fill_(self._read_head())
        self.step_index = int(step)
        self._deliver_since = self.step_index

    # ---- running -----------------------------------------------------------------------------
    def step(self) -> int:
        """Advance one step eagerly; returns the number of spikes in it."""
        if self.stop_check is not None:
            self.stop_check()
        self.ctl.block_left.fill_(1 << 30)
        self.ctl.running.fill_(1)
        first = self.step_index
        self._launch_step()
        if self.lazy:
            self._catch_up.launch()
        head = self._read_head()
        count = head - self._head
        self._after_steps(1, head)
        self._harvest_work(first)
        return count

    def run(self, max_steps: int, *, block: int = 1000, rule: StopRule = StopRule()) -> int:
        """Advance up to `max_steps` steps, in blocks of at most `block`, ending early by `rule`.
        Returns the number of steps taken."""
        ctl = self.ctl
        ctl.done.zero_()
        first = self.step_index
        self._set_stop(max_steps, rule)
        while self.step_index - first < max_steps:
            if self.stop_check is not None:
                self.stop_check()
            steps = min(block, max_steps - (self.step_index - first))
            ctl.block_left.fill_(steps)
            ctl.running.fill_(1)
            if self.graph_mode and self.fused:
                self._launch_fused()
            elif self.graph_mode:
                if self._graph is None:
                    self._capture()
                wp.capture_launch(self._graph)
            else:
                running = ctl.running.numpy() if not self.device.is_cuda else None
                for _ in range(steps):
                    self._launch_step()
                    if int((running if running is not None else ctl.running.numpy())[0]) == 0:
                        break
            now = int(self.state.clock.numpy()[0])
            self._after_steps(now - self.step_index, self._read_head())
            if int(ctl.done.numpy()[0]):
                break
        if self.lazy:
            self._catch_up.launch()
        self._harvest_work(first)
        return self.step_index - first

    def blocks_for_fused(self) -> int:
        """Blocks of a `run_steps` launch: one on the CPU (blocks run one after another there, so
        a grid barrier could never be passed); on CUDA by the sheet's size, at most as many as
        are resident at once."""
        if not self.device.is_cuda:
            return 1
        if self.fused_blocks is not None:
            return int(self.fused_blocks)
        resident = FUSED_BLOCKS_PER_SM * max(1, self.device.sm_count)
        return int(min(resident, max(1, -(-self.state.slot_count // FUSED_SLOTS_PER_BLOCK))))

    def _launch_fused(self) -> None:
        member = current_member()
        if member is not None:  # a batch member: its block runs in the batch's shared launch
            member.batch.wait_launch(member, self)
            return
        blocks = self.blocks_for_fused()
        if self.device.is_cuda and blocks > FUSED_BLOCKS_PER_SM * max(1, self.device.sm_count):
            raise ValueError(f"{blocks} blocks of run_steps cannot all be resident: the grid barrier would hang")
        self._barrier.zero_()
        # the stop rule's fields are set on self.ctl in place (_set_stop): the launch packs them now
        wp.launch_tiled(fused_kernel(self.fused_block_dim), dim=[blocks], inputs=self._fused_inputs + [blocks],
                        block_dim=self.fused_block_dim, device=self.device)

    def _no_coactivity(self) -> Coactivity:
        if getattr(self, "_empty_pairs", None) is None:
            d = self.device
            t = K.PairTable()
            t.keys = wp.full(1, -1, dtype=wp.int64, device=d)
            t.values = wp.zeros(1, dtype=wp.int64, device=d)
            t.mask = 0
            t.cell_count = self.network.cell_count
            t.overflow = wp.zeros(1, dtype=wp.int32, device=d)
            self._empty_pairs = Coactivity(t, 0, wp.zeros(1, dtype=wp.int64, device=d))
        return self._empty_pairs

    def _no_synapses(self) -> K.Synapses:
        if getattr(self, "_empty_synapses", None) is None:
            d = self.device
            s = K.Synapses()
            s.pre = wp.zeros(0, dtype=wp.int32, device=d)
            s.w = wp.zeros(0, dtype=float, device=d)
            s.w_explored = wp.zeros(0, dtype=float, device=d)
            s.inputs_per_cell = 1
            s.out_start = wp.zeros(1, dtype=wp.int32, device=d)
            s.out_synapse = wp.zeros(0, dtype=wp.int32, device=d)
            s.max_out_degree = 0
            self._empty_synapses = s
        return self._empty_synapses

    def _read_head(self) -> int:
        if self._head_view is not None:
            return int(self._head_view[0])
        return int(self.state.log.head.numpy()[0])

    def _after_steps(self, steps: int, head: int) -> None:
        self.step_index += steps
        self._head = head
        if int(self.state.log.overflow.numpy()[0]):
            raise PlanningError("the spike log overflowed: more spikes within the active window than it holds")
        if self.spike_sink is not None and head - self._drained >= self.state.log.capacity // 4:
            self.drain()
        self.check_health()
        for observe in self.observers:
            observe(self.step_index)

    # ---- reading back ------------------------------------------------------------------------
    @property
    def spikes_so_far(self) -> int:
        """Spikes logged since the state was made (as of the last completed step)."""
        return self._head

    def last_activity_step(self) -> int:
        """Step of the most recent spike in this phase (-1: none yet)."""
        return int(self.ctl.last_activity.numpy()[0])

    def last_front_step(self) -> int:
        """Step in which a cell (of trial 0) last fired for the first time in this phase (-1: none)."""
        return int(self.ctl.last_front.numpy()[0])

    def check_health(self) -> None:
        """Raise NumericalError if a membrane went non-finite or ran away since the last check."""
        bad = int(self.state.health.numpy()[0])
        if bad:
            phase = self.phase.name if self.phase else "?"
            dt = self.params.neuron.dt
            raise NumericalError(
                f"numerical blow-up in the {phase} phase at step {bad - 1} ({(bad - 1) * dt:.1f} ms): a membrane "
                f"potential became non-finite or exceeded 1e4 mV; likely cause: dt too large for the time constants, "
                f"or weights, gains or drives too strong"
            )

    def drain(self) -> None:
        """Hand the spikes logged since the last drain to `spike_sink`."""
        if self.spike_sink is None or self._head == self._drained:
            self._drained = self._head
            return
        cap = self.state.log.capacity
        if self._head - self._drained > cap:
            raise PlanningError("the spike log overflowed before it was read: run shorter blocks of steps")
        cells = self._log_range(self.state.log.cell, self._drained, self._head)
        steps = self._log_range(self.state.log.step, self._drained, self._head)
        order = np.lexsort((cells, steps))
        self.spike_sink(cells[order], steps[order])
        self._drained = self._head

    def _log_range(self, array: wp.array, first: int, last: int) -> np.ndarray:
        """Events first..last-1 of a log array, copying only those (the ring may wrap once)."""
        cap = self.state.log.capacity
        a, b = first % cap, last % cap
        if last - first == 0:
            return np.zeros(0, np.int32)
        if a < b:
            return array[a:b].numpy()
        return np.concatenate([array[a:cap].numpy(), array[0:b].numpy()])

    def _disabled_agent(self) -> tuple[K.Agent, K.FreeSpace]:
        a = K.Agent()
        a.enabled = 0
        a.position = wp.zeros(1, dtype=wp.vec2)
        a.velocity = wp.zeros(1, dtype=wp.vec2)
        a.targets = wp.zeros(1, dtype=wp.vec2)
        a.status = wp.zeros(2, dtype=wp.int32)
        a.trajectory = wp.zeros(1, dtype=wp.vec2)
        a.anchor = wp.zeros(1, dtype=wp.vec2)
        a.readout = wp.zeros(3, dtype=float)
        a.samples = 1
        a.sample_steps = 1
        a.time_limit_steps = FAR_FUTURE
        s = K.FreeSpace()
        s.free = wp.zeros((1, 1), dtype=wp.uint8)
        s.origin = wp.vec2(0.0, 0.0)
        s.inv_cell = 1.0
        return a, s
