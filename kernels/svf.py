"""The synaptic vector field (Eq. 9) on the device: one thread per synapse, then one per cell.

For each cell i, r_i = sum_j w_ji (x_j - x_i) / sum_j w_ji over the cells j it projects to.
With `use_change` the weights are the wave's change w(after) - w(before), normalised by
sum_j |change| (see wavewarp/phases/svf.py). Sums are fixed point in units of the cell spacing, so they
do not depend on thread order.
"""

import warp as wp

from .fixed_point import FIXED_TO_FLOAT, to_fixed
from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.kernel
def accumulate_svf(
    pre: wp.array(dtype=wp.int32),
    w_after: wp.array(dtype=float),
    w_before: wp.array(dtype=float),
    inputs_per_cell: int,
    use_change: int,
    position: wp.array(dtype=wp.vec2),
    inv_spacing: float,
    num: wp.array(dtype=wp.int64),
    den: wp.array(dtype=wp.int64),
):
    s = wp.tid()
    i = pre[s]
    if i < 0:
        return
    j = s // inputs_per_cell
    w = w_after[s]
    norm = w
    if use_change != 0:
        w = w - w_before[s]
        norm = wp.abs(w)
    if norm == 0.0:
        return
    d = (position[j] - position[i]) * inv_spacing
    wp.atomic_add(num, 2 * i, to_fixed(w * d[0]))
    wp.atomic_add(num, 2 * i + 1, to_fixed(w * d[1]))
    wp.atomic_add(den, i, to_fixed(norm))


@wp.kernel
def finish_svf(num: wp.array(dtype=wp.int64), den: wp.array(dtype=wp.int64), spacing: float,
               out: wp.array(dtype=wp.vec2)):
    i = wp.tid()
    d = den[i]
    if d > wp.int64(0):
        scale = spacing / float(d)
        out[i] = wp.vec2(float(num[2 * i]) * scale, float(num[2 * i + 1]) * scale)
    else:
        out[i] = wp.vec2(0.0, 0.0)
