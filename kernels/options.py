"""Compile options every kernel module of wavewarp shares.

`fuse_fp` off: no floating-point contraction (a * b + c as one fused multiply-add). NVRTC
contracts by default, and whether it does for a given expression depends on the code around it,
so the same `@wp.func` inlined into two kernels (a step's own launch, and a phase of the fused
`run_steps`) could round differently and, once in many thousand spikes, cross threshold a step
apart. Warp's CPU compiler emits no fused multiply-adds, so with contraction off the CPU and
CUDA also round the same arithmetic alike.
"""

MODULE_OPTIONS = {"enable_backward": False, "fuse_fp": False}
"""For `wp.set_module_options` in every kernel module, and for kernels in a module of their own."""
