"""Fixed-point accumulation: integer atomics make sums independent of the order threads add in,
so a run is bit-identical from launch to launch on CUDA as it is on the CPU."""

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)

FIXED_SCALE = wp.constant(4294967296.0)  # 2^32 units per 1.0
FIXED_TO_FLOAT = wp.constant(1.0 / 4294967296.0)


@wp.func
def to_fixed(x: float):
    return wp.int64(wp.round(float(x) * FIXED_SCALE))
