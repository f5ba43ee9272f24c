"""The end of a step: per-trial inhibition and agent, then the sheet's clock, the spike log's
step ring and the phase's stop condition, all on the device.

`Control.running` is the condition of a captured `wp.capture_while` loop: it drops to 0 when the
phase's stop condition holds or the host's block of steps is used up, so a captured run needs no
host read per step.
"""

import warp as wp

from .inhibition import Inhibition, update_inhibition
from .navigation import Agent, FreeSpace, move_agent
from .options import MODULE_OPTIONS
from .state import SpikeLog, Trials
from .work import END, WorkCounters, add_work

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Control:
    running: wp.array(dtype=wp.int32)  # [1] loop condition: 1 while the block goes on
    live: wp.array(dtype=wp.int32)  # [1] running as the current step began (integrate_cells sets it)
    done: wp.array(dtype=wp.int32)  # [1] 1 once the phase's stop condition held
    block_left: wp.array(dtype=wp.int32)  # [1] steps left in the host's block
    stop_at: wp.array(dtype=wp.int32)  # [1] the run ends before this step in any case
    wait_quiet: int  # 1: end once no cell has fired for the first time for quiet_steps after last_exciter
    quiet_steps: int
    last_exciter: int
    last_activity: wp.array(dtype=wp.int32)  # [1] latest step with a spike in this phase (-1: none)
    last_front: wp.array(dtype=wp.int32)  # [1] latest step in which a cell of trial 0 fired first (-1: none)
    wait_trials: int  # 1: end once every trial has finished
    finished: wp.array(dtype=wp.int32)  # [2] trials that finished in a step of each parity
    finished_total: wp.array(dtype=wp.int32)  # [1]
    exciter_cells: wp.array(dtype=wp.int32)  # [N] cells with an exciter (propagate_spikes lists them when on)
    exciter_count: wp.array(dtype=wp.int32)  # [1] how many of exciter_cells are used
    exciter_window: wp.array(dtype=wp.int32)  # [2] first step any exciter is on, first step none is
    work: WorkCounters  # what each step touches, counted when enabled (kernels/work.py)


@wp.func
def stop_condition(ctl: Control, trials: Trials, step: int, trial_step: int):
    nxt = step + 1
    done = nxt >= ctl.stop_at[0]
    if ctl.wait_quiet != 0:
        quiet_since = wp.max(ctl.last_front[0], ctl.last_exciter)
        if nxt > ctl.last_exciter and nxt - quiet_since > ctl.quiet_steps:
            done = True
    if ctl.wait_trials != 0:
        prev = (trial_step + 1) % 2  # trials that finished last step; none writes there now
        total = ctl.finished_total[0] + ctl.finished[prev]
        ctl.finished_total[0] = total
        ctl.finished[prev] = 0
        if total >= trials.count:
            done = True
    return done


@wp.func
def end_share(
    step: int,
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    trials: Trials,
    inh: Inhibition,
    agent: Agent,
    space: FreeSpace,
    ctl: Control,
    tid: int,
    threads: int,
):
    """The end of step `step`: thread `tid` takes every `threads`-th trial, and thread 0 (which
    has trial 0) also advances the clock, the log's step ring and the stop condition. The trials
    of a batch start together and count every step (finished or not), so their step counts
    agree and give the parity."""
    trial_step0 = int(0)
    fresh = int(0)
    n_trials = int(0)  # work counted (kernels/work.py)
    n_atomics = int(0)
    n_bytes = wp.int64(0)
    for b in range(tid, trials.count, threads):
        trial_step = trials.steps[b]
        n_trials += 1
        n_bytes += wp.int64(16)
        if trials.done[b] == 0:
            update_inhibition(inh, trials, b, trials.spikes[b])
            n_bytes += wp.int64(16)
            if agent.enabled != 0:
                n_bytes += wp.int64(64 + 8 * agent.targets.shape[0])
                if move_agent(agent, space, trials, b, trial_step):
                    trials.done[b] = 1
                    wp.atomic_add(ctl.finished, trial_step % 2, 1)
                    n_atomics += 1
                    n_bytes += wp.int64(12)
        trials.steps[b] = trial_step + 1
        trials.spikes[b] = 0
        if b == 0:
            trial_step0 = trial_step
            fresh = trials.first_spikes[0]
        trials.first_spikes[b] = 0
    if tid == 0:
        n_bytes += wp.int64(56)
        head = log.head[0]
        if head > log.step_start[step % log.ring_steps]:
            ctl.last_activity[0] = step
        if fresh > 0:  # the front (of a single-trial phase, the wave) moved on
            ctl.last_front[0] = step
        # the slot of step + 1 - ring_steps is reused now: every event still needed must fit
        if head - log.step_start[(step + 2) % log.ring_steps] > wp.int64(log.capacity):
            log.overflow[0] = 1
        log.step_start[(step + 1) % log.ring_steps] = head
        if stop_condition(ctl, trials, step, trial_step0):
            ctl.done[0] = 1
            ctl.running[0] = 0
        left = ctl.block_left[0] - 1
        ctl.block_left[0] = left
        if left <= 0:
            ctl.running[0] = 0
        clock[0] = step + 1
    add_work(ctl.work, step, END, 0, 0, n_atomics, n_bytes, n_trials, 0)


@wp.kernel
def end_step(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    trials: Trials,
    inh: Inhibition,
    agent: Agent,
    space: FreeSpace,
    ctl: Control,
):
    """The end of a step as its own launch, one thread per trial."""
    if ctl.live[0] == 0:
        return  # the run ended earlier in this captured block
    end_share(clock[0], clock, log, trials, inh, agent, space, ctl, wp.tid(), trials.count)
