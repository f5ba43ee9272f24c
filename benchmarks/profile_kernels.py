"""A kernel that keeps the GPU busy for a set time (benchmarks/gpu_profile.py): while it runs,
the host queues a step's launches behind it, so that they then run back to back and the events
between them time the kernels, not the host's launch gaps."""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.func_native("""
#if defined(__CUDA_ARCH__)
long long start = clock64();
while (clock64() - start < cycles) {
}
#endif
""")
def spin_cycles(cycles: wp.int64): ...


@wp.kernel
def spin(cycles: wp.int64):
    """One thread waits `cycles` clock cycles of its multiprocessor (nothing on the CPU)."""
    spin_cycles(cycles)
