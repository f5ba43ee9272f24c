"""Background noise i_ns (Eq. 1): a counter-based hash gives every (trial, step, cell) its own
sample, so a trial's noise depends on the trial and its own step count, never on the order in
which threads run or on which other trials share the launch.

Two generators, chosen by `neuron.noise_generator`:
- "uniform4" (default): the sum of four 16-bit uniforms from one 64-bit hash, scaled to unit
  variance. Each step's sample has excess kurtosis -0.3 and tails cut at 3.46 sigma; the
  membrane sums ~tau_m / dt = 100 of them, so the membrane noise it makes is Gaussian to a few
  parts in a thousand. About 4 ns a sample on one CPU core.
- "box-muller": an exact Gaussian from the same hash, about 8x slower on the CPU.
Fig. 5's noise model, spike currents injected into random cells at random steps, draws from its
own stream of the same hash (`unit_uniform` against a per-step probability).
Both use only integer arithmetic and exact float conversions up to the last step, so CPU and
CUDA draw the same numbers.
"""

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)

UNIFORM4 = wp.constant(0)
BOX_MULLER = wp.constant(1)
INJECTION_STREAM = wp.constant(wp.uint64(0x5851F42D4C957F2D))
"""Mixed into a step's key for the injected spikes (Fig. 5), a stream apart from i_ns."""


@wp.func
def mix64(x: wp.uint64):
    """splitmix64's finaliser: a bijective 64-bit mix with full avalanche."""
    x = (x ^ (x >> wp.uint64(30))) * wp.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> wp.uint64(27))) * wp.uint64(0x94D049BB133111EB)
    return x ^ (x >> wp.uint64(31))


@wp.func
def trial_noise_key(seed: int, trial_key: int, trial_step: int):
    """The stream of one trial's step: computed once per trial and step."""
    k = mix64(wp.uint64(seed) * wp.uint64(0x9E3779B97F4A7C15) + wp.uint64(trial_key))
    return mix64(k ^ (wp.uint64(trial_step) * wp.uint64(0xD1B54A32D192ED03)))


@wp.func
def cell_noise_bits(stream: wp.uint64, cell: int):
    return mix64(stream ^ (wp.uint64(cell) * wp.uint64(0xAEF17502108EF2D9)))


@wp.func
def unit_uniform(bits: wp.uint64):
    """A uniform sample in [0, 1) from the top 24 bits (exact in float32)."""
    return float(wp.int64(bits >> wp.uint64(40))) * 5.9604645e-08


@wp.func
def unit_normal(bits: wp.uint64, generator: int):
    """A zero-mean, unit-variance sample from 64 random bits."""
    if generator == BOX_MULLER:
        a = float(wp.int64(bits >> wp.uint64(40)) + wp.int64(1)) * 5.9604645e-08  # (0, 1]
        b = float(wp.int64((bits >> wp.uint64(16)) & wp.uint64(0xFFFFFF))) * 5.9604645e-08
        return wp.sqrt(-2.0 * wp.log(a)) * wp.cos(6.2831853 * b)
    m = wp.uint64(0xFFFF)
    s = (bits & m) + ((bits >> wp.uint64(16)) & m) + ((bits >> wp.uint64(32)) & m) + (bits >> wp.uint64(48))
    # mean 4 * 65535 / 2, variance 4 * (65536^2 - 1) / 12
    return (float(wp.int64(s)) - 131070.0) * 2.6423622e-05
