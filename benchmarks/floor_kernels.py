"""A trivial kernel for measuring the cost of one captured launch (benchmarks/gpu_check.py)."""

import warp as wp


@wp.kernel
def touch(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = a[i] + 1.0
