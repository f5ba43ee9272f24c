"""The agent (Eq. 10-11), one per trial: this step's spikes have pulled it towards their cells'
place-field centres (summed in fixed point by `integrate_cells`), and it moves.

Eq. 11 with inertia M and linear damping c, M x'' + c x' = F + F_ext, where Eq. 10's delta pulses
of force give velocity kicks a_F (x_j - x_a) / M (negative a_F: the reversed force a pro-STDP
field is followed with). Walls are an external force of Eq. 11: a move into an obstacle keeps
only the component along the wall (or stops). Pushes are another: timed forces of a set size,
in a set or a seeded random direction (`push_velocity`).

Rehearsal (`Agent.mode` 1) moves no agent: a cue at the start makes a clump of activity that
goes on without it, and `rehearse_step` reads the clump's centre every step instead.
"""

import warp as wp

from .fixed_point import FIXED_TO_FLOAT
from .noise import mix64, trial_noise_key, unit_uniform
from .options import MODULE_OPTIONS
from .state import Trials

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class FreeSpace:
    """Free space rasterised on a fine grid: free[iy, ix] is 1 where the agent may stand."""

    free: wp.array2d(dtype=wp.uint8)
    origin: wp.vec2
    inv_cell: float


@wp.struct
class Agent:
    enabled: int  # 0: no agent in this phase
    position: wp.array(dtype=wp.vec2)  # [B] arena units
    velocity: wp.array(dtype=wp.vec2)  # [B] arena units per ms
    kick_per_spike: float  # a_F / M, per ms, times the step: velocity gained per unit displacement (< 0: reversed)
    damping_decay: float  # exp(-c dt / M)
    step_ms: float
    targets: wp.array(dtype=wp.vec2)  # [T]
    goal_radius2: float  # squared arena units
    status: wp.array(dtype=wp.int32)  # [2B] reached target (-1: none yet), trial step reached
    trajectory: wp.array(dtype=wp.vec2)  # [B * samples] positions every sample_steps
    samples: int  # trajectory samples per trial
    sample_steps: int
    time_limit_steps: int  # a trial stops (timeout) after this many steps
    push_kick: float  # F_ext / M of a push times the step: velocity added per step while it lasts (0: none)
    push_start: int  # trial step of the first push
    push_every: int  # steps from one push's onset to the next (0: one push)
    push_steps: int  # steps a push lasts
    push_angle: float  # its direction, radians; < 0: drawn per trial and push from the seed
    push_seed: int
    mode: int  # 0: the agent moves; 1: it rehearses (stands still; `position` is the clump's centre)
    anchor: wp.array(dtype=wp.vec2)  # [B] rehearsing: the start, where the cue was and each spike's offset is from
    readout: wp.array(dtype=float)  # [3B] rehearsing: decaying sums of the spikes' offsets (x, y) and of their count
    readout_decay: float  # exp(-dt / window) of the population vector's window
    cue_steps: int  # rehearsing: steps the cue is on; the clump is judged only after
    dissolve_level: float  # rehearsing: the clump has dissolved when its decaying spike count falls below this


PUSH_STREAM = wp.constant(wp.uint64(0x2545F4914F6CDD1D))
"""Mixed into a push's key: its direction is a stream apart from the trial's noise."""


@wp.func
def push_velocity(agent: Agent, key: int, trial_step: int):
    """The velocity an external push (Eq. 11's F_ext) adds in this step of a trial: pushes start at
    `push_start` and every `push_every` steps after, each lasting `push_steps`, in a direction of
    their own (fixed, or drawn from the seed, the trial's key and the push's number)."""
    out = wp.vec2(0.0, 0.0)
    t = trial_step - agent.push_start
    if agent.push_kick == 0.0 or t < 0:
        return out
    k = int(0)
    if agent.push_every > 0:
        k = t / agent.push_every
        t = t - k * agent.push_every
    if t < agent.push_steps:
        angle = agent.push_angle
        if angle < 0.0:
            bits = mix64(trial_noise_key(agent.push_seed, key, k) ^ PUSH_STREAM)
            angle = unit_uniform(bits) * 6.2831853
        out = agent.push_kick * wp.vec2(wp.cos(angle), wp.sin(angle))
    return out


@wp.func
def is_free(space: FreeSpace, x: wp.vec2):
    g = (x - space.origin) * space.inv_cell
    ix = int(wp.floor(g[0]))
    iy = int(wp.floor(g[1]))
    if ix < 0 or iy < 0 or iy >= space.free.shape[0] or ix >= space.free.shape[1]:
        return False
    return space.free[iy, ix] != wp.uint8(0)


@wp.func
def at_target(agent: Agent, b: int, trial_step: int, x: wp.vec2):
    """Whether `x` lies within the goal radius of a target; if so trial b ends, having reached it."""
    for t in range(agent.targets.shape[0]):
        d = agent.targets[t] - x
        if wp.dot(d, d) <= agent.goal_radius2:
            agent.status[2 * b] = t
            agent.status[2 * b + 1] = trial_step
            return True
    return False


@wp.func
def out_of_time(agent: Agent, b: int, trial_step: int):
    """Whether trial b has used its time (it then ends, a timeout)."""
    if trial_step + 1 >= agent.time_limit_steps:
        agent.status[2 * b + 1] = trial_step
        return True
    return False


DISSOLVED = wp.constant(-2)
"""`status[2b]` of a rehearsal whose clump died out."""


@wp.func
def rehearse_step(agent: Agent, trials: Trials, b: int, trial_step: int):
    """Rehearsal: the agent stands still; this step's spikes (their offsets from the anchor, summed
    in fixed point by `integrate_cells`) update the population vector of recent spikes, whose
    centre is the clump's. Returns True when the trial ends: the clump within the goal radius of a
    target, or dissolved (both only once the cue is off), or the time limit."""
    f = wp.vec2(float(trials.force[2 * b]) * FIXED_TO_FLOAT, float(trials.force[2 * b + 1]) * FIXED_TO_FLOAT)
    trials.force[2 * b] = wp.int64(0)
    trials.force[2 * b + 1] = wp.int64(0)
    sx = agent.readout[3 * b] * agent.readout_decay + f[0]
    sy = agent.readout[3 * b + 1] * agent.readout_decay + f[1]
    n = agent.readout[3 * b + 2] * agent.readout_decay + float(trials.spikes[b])
    agent.readout[3 * b] = sx
    agent.readout[3 * b + 1] = sy
    agent.readout[3 * b + 2] = n
    c = agent.position[b]
    if n > 1.0e-6:
        c = agent.anchor[b] + wp.vec2(sx / n, sy / n)
    agent.position[b] = c
    if trial_step % agent.sample_steps == 0:
        agent.trajectory[b * agent.samples + trial_step // agent.sample_steps] = c
    if trial_step >= agent.cue_steps:
        if at_target(agent, b, trial_step, c):
            return True
        if n < agent.dissolve_level:
            agent.status[2 * b] = DISSOLVED
            agent.status[2 * b + 1] = trial_step
            return True
    return out_of_time(agent, b, trial_step)


@wp.func
def move_agent(agent: Agent, space: FreeSpace, trials: Trials, b: int, trial_step: int):
    """Returns True when the trial ends in this step (a target reached, or the time limit)."""
    if agent.mode != 0:
        return rehearse_step(agent, trials, b, trial_step)
    x = agent.position[b]
    pull = wp.vec2(float(trials.force[2 * b]) * FIXED_TO_FLOAT, float(trials.force[2 * b + 1]) * FIXED_TO_FLOAT)
    trials.force[2 * b] = wp.int64(0)
    trials.force[2 * b + 1] = wp.int64(0)
    v = agent.velocity[b] * agent.damping_decay + pull * agent.kick_per_spike  # Eq. 11
    if agent.push_kick != 0.0:  # Eq. 11's F_ext: a push
        v += push_velocity(agent, trials.key[b], trial_step)
    nx = x + v * agent.step_ms
    if not is_free(space, nx):
        slide_x = wp.vec2(nx[0], x[1])
        slide_y = wp.vec2(x[0], nx[1])
        if is_free(space, slide_x):
            nx = slide_x
            v = wp.vec2(v[0], 0.0)
        elif is_free(space, slide_y):
            nx = slide_y
            v = wp.vec2(0.0, v[1])
        else:
            nx = x
            v = wp.vec2(0.0, 0.0)
    agent.position[b] = nx
    agent.velocity[b] = v
    if trial_step % agent.sample_steps == 0:
        agent.trajectory[b * agent.samples + trial_step // agent.sample_steps] = nx
    if at_target(agent, b, trial_step, nx):
        return True
    return out_of_time(agent, b, trial_step)
