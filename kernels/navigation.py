"""The agent (Eq. 10-11): every spike of the step pulls it towards that cell's place-field centre.

One thread: the spikes of a step are few. Eq. 11 with inertia M and linear damping c,
M x'' + c x' = F, where Eq. 10's delta pulses of force give velocity kicks a_F (x_j - x_a) / M.
Walls are the external force of Eq. 11: a move into an obstacle keeps only the component along
the wall (or stops). Forces are summed in fixed point so the order of spikes does not matter.
"""

import warp as wp

from .events import event_cell, step_event_range
from .fixed_point import FIXED_TO_FLOAT, to_fixed
from .neuron import SpikeLog

wp.set_module_options({"enable_backward": False})


@wp.struct
class FreeSpace:
    """Free space rasterised on a fine grid: free[iy, ix] is 1 where the agent may stand."""

    free: wp.array2d(dtype=wp.uint8)
    origin: wp.vec2
    inv_cell: float


@wp.struct
class Agent:
    position: wp.array(dtype=wp.vec2)  # [1] arena units
    velocity: wp.array(dtype=wp.vec2)  # [1] arena units per ms
    kick_per_spike: float  # a_F / M, per ms, times the step: velocity gained per unit displacement
    damping_decay: float  # exp(-c dt / M)
    step_ms: float
    targets: wp.array(dtype=wp.vec2)  # [T]
    goal_radius2: float  # squared arena units
    status: wp.array(dtype=wp.int32)  # [2] reached target (-1: none yet), step reached
    trajectory: wp.array(dtype=wp.vec2)  # sampled positions
    sample_steps: int
    first_step: int  # step at which the trial began


@wp.func
def is_free(space: FreeSpace, x: wp.vec2):
    g = (x - space.origin) * space.inv_cell
    ix = int(wp.floor(g[0]))
    iy = int(wp.floor(g[1]))
    if ix < 0 or iy < 0 or iy >= space.free.shape[0] or ix >= space.free.shape[1]:
        return False
    return space.free[iy, ix] != wp.uint8(0)


@wp.kernel
def move_agent(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    cell_position: wp.array(dtype=wp.vec2),
    agent: Agent,
    space: FreeSpace,
):
    if agent.status[0] >= 0:
        return
    step = clock[0]
    x = agent.position[0]
    first, count = step_event_range(log, step, step)
    fx = wp.int64(0)
    fy = wp.int64(0)
    for k in range(count):
        d = cell_position[event_cell(log, first + wp.int64(k))] - x  # Eq. 10
        fx += to_fixed(d[0])
        fy += to_fixed(d[1])
    pull = wp.vec2(float(fx) * FIXED_TO_FLOAT, float(fy) * FIXED_TO_FLOAT)
    v = agent.velocity[0] * agent.damping_decay + pull * agent.kick_per_spike  # Eq. 11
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
    agent.position[0] = nx
    agent.velocity[0] = v
    elapsed = step - agent.first_step
    if elapsed % agent.sample_steps == 0:
        agent.trajectory[elapsed // agent.sample_steps] = nx
    for t in range(agent.targets.shape[0]):
        d = agent.targets[t] - nx
        if wp.dot(d, d) <= agent.goal_radius2:
            agent.status[0] = t
            agent.status[1] = step
            return
