"""Every kernel compiles without floating-point contraction (kernels/options.py), so a step's
arithmetic rounds alike in its own launch, inside the fused `run_steps` and on either device.

With contraction on, CUDA's compiler fused multiply-adds differently in `integrate_cells` and in
`run_steps`, and one spike of 19,070 on three-targets came a step apart (issue 37). Warp's CPU
compiler emits no fused multiply-adds, so the CPU cannot show the difference itself; this test
holds every module to the option that rules it out."""

import importlib
import pkgutil

import warp as wp

import wavewarp.kernels as K
from wavewarp.model.stepper import fused_kernel


def kernel_modules() -> list[str]:
    return [f"wavewarp.kernels.{m.name}" for m in pkgutil.iter_modules(K.__path__)]


def test_every_kernel_module_compiles_without_contraction():
    names = kernel_modules()
    assert {"wavewarp.kernels.neuron", "wavewarp.kernels.synapse", "wavewarp.kernels.run_steps"} <= set(names)
    checked = 0
    for name in names:
        importlib.import_module(name)
        module = wp.get_module(name)
        if not module.kernels and not module.functions:
            continue  # options.py, fixed_point.py: no Warp code of their own
        assert module.options["fuse_fp"] is False, name
        checked += 1
    assert checked >= 10


def test_the_fused_loop_in_its_own_module_compiles_without_contraction():
    for block_dim in (1, 256):
        assert fused_kernel(block_dim).module.options["fuse_fp"] is False


def test_the_batch_of_networks_compiles_as_the_single_network_does():
    from wavewarp.model.batch import run_members_kernel

    assert run_members_kernel(64).module.options["fuse_fp"] is False
