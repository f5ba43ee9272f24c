"""Every model parameter in one place, with its unit and where its value comes from.

Units: time in ms, membrane potential in mV, current in nA, resistance in MOhm (1 nA x 1 MOhm
= 1 mV). Lengths that describe the sheet are in *cell spacings* h = sqrt(free area / cell count),
so one parameter set works for an arena of any size; speeds are in h per ms.

Provenance tags used below:
- [paper]  the value stated in Ponulak & Hopfield (2013), Experimental Procedures;
- [range]  the paper gives a range; the value is a choice inside it;
- [tuned]  the paper leaves it open; chosen by the experiments in `benchmarks/calibrate.py`,
           scored on the built-in mazes and on generated arenas against exact geodesics;
- [choice] an implementation decision the paper does not need (documented where used).

Each numeric field declares the values a scenario may give it, `param(default, Range(...))`
(`wavewarp.model.ranges`); the scenario checks read the ranges from the fields.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .ranges import TIME_CONSTANT_LIMIT, Range, non_negative, param, positive


@dataclass(frozen=True, kw_only=True)
class NeuronParameters:
    """Adapting leaky integrate-and-fire place cell (Eq. 1-2)."""

    dt: float = param(0.2, Range(0.001, 1.0, note="ms"))
    """Integration step, ms. [paper]"""
    capacitance: float = param(1.0, positive(1e3))
    """C_m, nF; tau_m = C_m R_m = 20 ms. [paper]"""
    resistance: float = param(20.0, positive(1e4))
    """R_m, MOhm. [paper]"""
    u_rest: float = param(0.0, Range(-1000.0, 1000.0))
    """Resting potential, mV. [paper]"""
    threshold: float = param(10.0, Range(-1000.0, 1000.0))
    """Spike threshold, mV. [paper]"""
    u_reset: float = param(0.0, Range(-1000.0, 1000.0))
    """Reset potential, mV. [paper]"""
    refractory: float = param(2.0, non_negative(1000.0, "ms"))
    """Absolute refractory period (membrane held at reset), ms. [paper]"""
    tau_ca: float = param(1000.0, positive(TIME_CONSTANT_LIMIT, "ms"))
    """Adaptation time constant tau_Ca, ms. [range: paper says 1-5 s]"""
    ca_increment: float = param(16.0, non_negative(1e4, "nA"))
    """Jump of the adaptation current i_Ca per spike, nA. [tuned: above the largest synaptic
    drive a cell sees after its spike, so a passing front cannot fire a cell twice; 8 nA let a
    few cells next to the exciters fire twice. 12 nA held with STDP amplitudes of 0.3 and 0.2
    nA; with 0.6 and 0.45 the synapses from the cells that fire after a cell about double, and
    3-17 cells of a wave fired twice at 12 nA (none at 16 or 20 nA, first spikes unchanged).
    Exploration and navigation scale it to the same 0.8004 nA as before (adaptation_scale)]"""
    noise_std: float = param(1.75, non_negative(1e3, "nA"))
    """Standard deviation of the background current i_ns, nA, drawn independently each step
    (membrane noise ~2.5 mV against a 10 mV threshold). Phases switch it on or off; the level is
    the same in every phase. [tuned, below the paper: its "variance 5 nA" (sd 2.24 nA) makes
    spontaneous fronts on the T-maze (r of first spike against geodesic 0.75-0.95, 1-4 of 5
    starts reached, noise seeds 1-3); at sd 2.0 nA the T-maze held (r >= 0.994, every start
    reached) but one of three two-bifurcation waves did not (r 0.86, no start reached); at
    1.75 nA both mazes held in every seed (r >= 0.995). A more supralinear Eq. 3 (b_syn
    0.04-0.08, weight 0.6-1.2) tolerated sd 2.24 in the wave, but navigation then wandered
    (paths up to 2-3x the geodesic). See the model notes
    (docs/model.md) and `wavewarp experiment noise`]"""
    injected_spike_rate: float = param(0.0, non_negative(1e3, "Hz"))
    """Fig. 5's noise model: spike currents injected into randomly chosen cells at random steps,
    each a pulse that fires the cell in its step (unless refractory), at this rate per cell, Hz.
    Phases with noise switch it on with i_ns. [paper: rate not given; 0 by default, the `noise`
    experiment sweeps it]"""
    noise_generator: str = "uniform4"
    """How each step's noise sample is drawn: "uniform4", the scaled sum of four uniforms (exact
    variance, tails cut at 3.5 sigma; the membrane averages ~100 samples, so its noise is
    Gaussian to a few parts in a thousand), or "box-muller", an exact Gaussian, ~8x dearer on
    the CPU. [choice: measured 4 ns against 33 ns a sample on one CPU core, where noise in every
    cell every step was most of the exploration's cost]"""

    @property
    def tau_m(self) -> float:
        """Membrane time constant, ms."""
        return self.capacitance * self.resistance


@dataclass(frozen=True, kw_only=True)
class SynapseParameters:
    """Recurrent excitation with supralinear dendritic summation (Eq. 3)."""

    tau_syn: float = param(25.0, positive(TIME_CONSTANT_LIMIT, "ms"))
    """Decay of each synaptic current i_j, ms. [paper]"""
    inputs_per_cell: int = param(30, Range(1, 256, text="must be between 1 and 256"))
    """m: incoming synapses each cell keeps after exploration. [tuned with cells.cell_count: in
    the paper's 25-50 cells of a receptive-field footprint; at 4000 cells m = 36 (reach 3.6)
    bent the two-bifurcation maze's front (SVF 10.8-11.5 deg against 9.7-10.7), m = 24 left the
    T-maze's at 10.2 (seed 1)]"""
    weight: float = param(0.36, non_negative(1e3, "nA"))
    """Weight of every synapse made by exploration, nA per unit current. [tuned: 0.45 at m = 24,
    scaled by 24 / m so that a cell's summed input is unchanged]"""
    a_syn: float = param(1.0, non_negative(1e3))
    """Eq. 3 gain. [tuned; weights carry the scale]"""
    b_syn: float = param(0.3, non_negative(1e3))
    """Eq. 3 steepness per active input. [tuned: one or two inputs give little current, a
    front's worth saturates tanh]"""
    active_fraction: float = param(0.1, Range(1e-6, 1.0, hi_open=True,
                                               text="must be between 0 and 1 (exclusive), and at least 1e-06"))
    """An input counts as active in Eq. 3 while its current i_j is above this fraction of one
    jump, i.e. for tau_syn * ln(1 / active_fraction) after its latest spike. [choice: the
    paper's H(i_j > 0) never switches off for an exponential current]"""
    summation: str = "supralinear"
    """"supralinear" (Eq. 3) or "linear" (a_syn * sum_j w_j i_j) for comparison. [choice]"""

    @property
    def active_ms(self) -> float:
        return self.tau_syn * math.log(1.0 / self.active_fraction)


@dataclass(frozen=True, kw_only=True)
class StdpParameters:
    """Exponential STDP windows (Eq. 7-8); the polarity d is set by each phase."""

    amplitude_causal: float = param(0.48, non_negative(1e3, "nA"))
    """A_ji, pre before post, nA. [tuned: 0.6 at m = 24 and weight 0.45, scaled by 24 / m with the
    weight since. Above the explored weight, so a front silences the synapses it runs along
    (w_min clips them) for partners up to ~7 ms behind it; A_ji > A_ij as the paper requires.
    With 0.3 (and A_ij 0.2, tau 25 ms, at m = 24) the agent followed
    weights whose explored baseline still pulled it off the walls. `benchmarks/accuracy_options.py`,
    5 arenas x 6 seeds, with navigate.force_gain 0.0015 and damping 0.03: the SVF median 0.3-1.3
    deg closer to the geodesic, at walls 1.5-4 deg, the mean path per arena 1.047-1.116 ->
    1.026-1.069 x the geodesic (benchmarks/RESULTS.md)]"""
    amplitude_anticausal: float = param(0.36, non_negative(1e3, "nA"))
    """A_ij, post before pre, nA. [tuned with amplitude_causal (0.45 at m = 24): about the
    explored weight, so the synapses towards the target about double; with A_ji 0.6, A_ij 0.3 left the SVF of the
    change 0.4-0.9 deg further off and 0.2 1.5-2 deg (the earlier and later halves of a cell's
    partners weighted unequally)]"""
    tau: float = param(100.0, positive(TIME_CONSTANT_LIMIT, "ms"))
    """tau_ji = tau_ij, ms. [tuned; the paper only requires them equal. A window long against
    the ~10 ms a front takes across a cell's partners weights them about equally; with the other
    defaults 25 ms left the SVF median 0.1-0.5 deg further off (and one pillared-room path at
    1.13 x the geodesic), 50 ms did as well as 100 on paths; with A_ji 0.3 and A_ij 0.2, 10 ms
    was 0.6-0.9 deg worse than 25]"""
    decay: float = param(0.0, Range(-1e3, 0.0, text="must be <= 0 and >= -1000 (Eq. 7: activity-independent decay, "
                                                    "nA per ms)"))
    """a in Eq. 7, nA per ms, <= 0. [choice: 0, since phases here last seconds; set it
    negative to study forgetting]"""
    w_min: float = param(0.0, non_negative(1e3, "nA"))
    """Lower bound of a weight, nA. [choice: excitatory synapses stay excitatory]"""


@dataclass(frozen=True, kw_only=True)
class InhibitionParameters:
    """Global inhibitory population (Eq. 4-6)."""

    tau: float = param(100.0, positive(TIME_CONSTANT_LIMIT, "ms"))
    """tau_e of Eq. 4, ms. [tuned: slow enough that the inhibition is steady while a bump of
    activity lasts, so noise spikes far from the agent stay suppressed between its spikes]"""
    increment: float = param(1.0, non_negative(1e3))
    """a_e of Eq. 4, per spike. [choice: i_e then counts recent spikes]"""
    threshold: float = param(0.0, non_negative(1e6))
    """I_e0 of Eq. 5, in units of a_e. [tuned]"""
    gain: float = param(0.1, non_negative(1e3, "nA per unit of i_e"))
    """Proportionality of Eq. 5 times a_inh when on, nA per unit of i_e above threshold. [tuned]"""


@dataclass(frozen=True, kw_only=True)
class OscillationParameters:
    """Subthreshold sinusoidal drive to every cell (the paper's 400 Hz experiments, Fig. 6)."""

    amplitude: float = param(0.0, non_negative(1e3, "nA"))
    """nA; 0 switches it off. [choice: off unless a scenario asks]"""
    frequency: float = param(400.0, positive(1e5, "Hz"))
    """Hz. [paper]"""


@dataclass(frozen=True, kw_only=True)
class PlaceCellParameters:
    """The sheet: centres on a jittered grid in free space, Gaussian receptive fields."""

    cell_count: int = param(4000, Range(2, 2_000_000, text="must be between 2 and 2000000"))
    """Approximate number of place cells. [range: the paper uses 2000-4000; tuned: the upper
    end, with m = 30 partners within 3.4 spacings and jitter 0.1. Against 2000 cells with m = 24
    within 3.2 and jitter 0.25, the SVF median 7.7-9.1 deg on the T-maze (was 9.9-11.6) and
    9.7-10.7 on the two-bifurcation maze (11.9-12.2), worst paths 1.016-1.055 x the geodesic on
    six arenas (1.030-1.087), r >= 0.99 everywhere (`wavewarp experiment accuracy t-maze two-bifurcation spiral pillars corridors three-targets --seed S`, S = 1-6, benchmarks/RESULTS.md); a CPU run takes about twice as long.
    The two-bifurcation scenario sets 6000: SVF median 8.9-9.9 deg at seeds 1-6 (8000: no consistent
    gain). In the pillared room 6000 gives worst paths 1.025-1.051 at seeds 1-12 (4000: 1.031-1.055;
    5000: 1.034-1.070 at seeds 1-6); the default stays 4000: runs cost less, the T-maze's noise
    margin fell from 2000 to 4000 cells, and the generated spiral and corridor maze are 12 spacings
    wide at 4000, the top of the 8-12 their path target is set for]"""
    per_map_cell: float = param(0.0, non_negative(1e4, "place cells per map cell"))
    """Place cells per free cell of an [arena] map, instead of cell_count; 0 chooses the
    density: at least 2 cells across the map's narrowest opening, and at least cell_count
    cells in all. [choice: two cells span any gap the front must cross]"""
    jitter: float = param(0.1, non_negative(10.0, "cell spacings"))
    """Standard deviation of the Gaussian jitter of each centre, in cell spacings; the paper puts
    centres on a grid with Gaussian noise. [tuned with cell_count: at 4000 cells 0.25 left the
    two-bifurcation maze's SVF 0.1-1.3 deg further off and 0.05 did no better (6 seeds)]"""
    field_sigma: float = param(2.5, positive(20.0, "cell spacings"))
    """Receptive-field width sigma, in cell spacings. [tuned: within 1.5 sigma a field holds
    ~45 cells, inside the paper's 25-50; under global inhibition 10-16 of them fire in any
    10-20 ms of exploration (measured on the T-maze); 1.5 spacings left cells silent]"""


@dataclass(frozen=True, kw_only=True)
class ExploreParameters:
    """Phase 1 (d = +1): a wandering animal; co-active cells get synapses."""

    speed: float = param(0.2, positive(100.0, "cell spacings per ms"))
    """Animal speed, cell spacings per ms. [tuned: 0.1 gives the same connectivity in twice
    the time, 0.4 a worse one]"""
    persistence: float = param(1.0, positive(1e3, "arena sizes"))
    """Directional persistence length as a fraction of the arena's largest dimension. [paper]"""
    coverage: float = param(16.0, positive(1000.0))
    """Path length as a multiple of free area / (6 h): how many times a strip six cell
    spacings wide along the path sweeps the arena on average. [tuned]"""
    max_coverage: float = param(48.0, positive(1000.0))
    """Exploration goes on past `coverage`, up to this, while some cell has never fired or more
    than `sparse_fraction` of the cells have fired fewer than `min_spikes` times. [choice]"""
    min_spikes: int = param(5, non_negative(1000))
    """See max_coverage. [choice]"""
    sparse_fraction: float = param(0.005, non_negative(1.0, "a fraction of the cells"))
    """See max_coverage: cells right at a wall are reached rarely by a bouncing animal, and
    waiting for every one of them doubled the exploration. [choice]"""
    drive: float = param(40.0, non_negative(1e4, "nA"))
    """Peak sensory current at the animal's position, nA. [tuned: strong enough that a cell
    fires within ~1 ms of the animal's arrival despite the global inhibition]"""
    adaptation_scale: float = param(0.050025, non_negative(100.0))
    """Multiplies the adaptation jump i_Ca while exploring (see NavigateParameters): 0.8 nA
    per spike. [tuned: 0.8 nA; 0.050025 x 16 nA is the 0.8004 nA that 0.0667 x 12 nA gave
    before neuron.ca_increment rose, so explored networks are the same]"""
    pair_tau: float = param(2.5, positive(1e3, "ms"))
    """tau_e of the exploration pair window exp(-abs(t_i - t_j) / tau_e), ms. [tuned: pairs of
    near-simultaneous spikes; 20 ms favours partners far along the path]"""
    pair_window: float = param(5.0, positive(1e3))
    """Pairs further apart than pair_window * pair_tau are not counted. [choice]"""
    partner_reach: float = param(3.4, non_negative(100.0, "cell spacings"))
    """Partners farther apart than this many spacings are not chosen; 0: no limit, the m
    strongest wherever they are, as in the paper. [tuned: about the farthest of an interior
    cell's 24 strongest partners, so only cells at walls lose partners (a wall cell's m strongest
    reach ~25 % farther, along the wall, and the front led there). `wavewarp experiment
    accuracy`, 5 arenas x 3 seeds: SVF median angle error 15-19 -> 11-16 deg, within 2 spacings
    of walls 22-39 -> 15-27 deg, worst path 1.08-1.29 -> 1.05-1.13 x the geodesic; 2.9 and 3.6
    did worse (benchmarks/RESULTS.md). 3.4 since m = 30: at 4000 cells 3.2 left the
    two-bifurcation maze's SVF 10.5-11.9 deg, 3.6 the T-maze's 9.2-9.4 and 3.8 both worse]"""
    weight_exponent: float = param(0.0, non_negative(4.0))
    """Each explored synapse's weight in proportion to its pair potential to this power, each
    cell's inputs averaging synapse.weight; 0: equal weights. [paper: 0, equal weights]"""
    noise: bool = True
    """Background noise i_ns during exploration. [paper]"""
    inhibition: bool = True
    """Global inhibition gate a_inh. [paper: on]"""
    connectivity: str = "spiking"
    """"spiking" (the paper's exploration) or "knn" (each cell gets its m nearest neighbours
    in free space, a shortcut for fast experiments). [choice]"""
    partners: str = "per_environment"
    """With several environments: "per_environment", each cell keeps its m strongest partners
    of every environment (m synapse slots per environment), or "overall", its m strongest
    partners of all environments' pair potentials together (m slots in all). One environment
    is the same either way. [choice: see `wavewarp experiment capacity` and the
    measurements of the two in docs/environments.md]"""


@dataclass(frozen=True, kw_only=True)
class WaveParameters:
    """Phase 2 (d = -1): a single-spike front from the targets rewrites the weights."""

    exciter_radius: float = param(2.5, positive(100.0, "cell spacings"))
    """Cells within this many spacings of a target are excited. [tuned]"""
    exciter_current: float = param(10.0, non_negative(1e4, "nA"))
    """Exciter drive, nA. [tuned]"""
    exciter_duration: float = param(2.0, positive(1e4, "ms"))
    """How long the exciter is on, ms. [tuned: long enough for one spike, too short for two]"""
    synaptic_gain: float = param(1.0, positive(100.0))
    """Multiplies Eq. 3's a_syn while the wave runs. [choice: 1, the synapses exploration made
    and navigation uses. 2 (with adaptation_scale 2.5, so that no cell fires twice) halves the
    time per spacing and much of the delay where the front bends round an inner corner or a
    pillar: r 0.9866-0.9944 -> 0.9923-0.9950 in the pillared room at seeds 1-6, the SVF and the
    mean paths within the seeds' spread, but one corridor-maze path at 1.080 x the geodesic
    (1.068 at 1), half the tolerance of injected spikes on the T-maze (0.5 Hz against 1 Hz),
    and at 3 a spiral wave lost to noise (benchmarks/RESULTS.md, "A stronger wave")]"""
    adaptation_scale: float = param(1.0, non_negative(100.0))
    """Multiplies the adaptation jump i_Ca while the wave runs (neuron.ca_increment, 16 nA), and so
    the adaptation navigation starts with under navigate.carry_adaptation. [choice: 1; a stronger
    wave (synaptic_gain) needs a jump above its larger drive]"""
    max_duration: float = param(3000.0, positive(60_000.0, "ms: a minute of model time"))
    """Upper bound on the wave phase, ms; it ends earlier once the sheet is quiet. [choice]"""
    quiet_after: float = param(30.0, positive(60_000.0, "ms"))
    """The wave is over after this long without a cell firing for the first time (the front has
    stopped), ms. [choice: with noise on the sheet is never quite silent]"""
    lazy: bool = True
    """With noise off (or at level 0), integrate only the cells that have input (or are refractory or driven)
    and bring quiet cells up to date by the exact closed form of their decays when input next
    reaches them. false integrates every cell every step: the dense reference. [choice: the same
    spike steps for >= 99.9 % of cells, none more than one step apart (tests/test_lazy.py)]"""
    noise: bool = True
    """Background noise during the wave (i_ns and injected spikes, as the neuron parameters set
    them). [paper; benchmarks and exact comparisons (CPU = CUDA, lazy = dense) switch it off]"""
    inhibition: bool = False
    """Global inhibition gate a_inh. [paper: off during the wave]"""
    inhibition_gain: float = param(0.0, non_negative(1e3, "nA per unit of i_e; 0 uses inhibition.gain"))
    """Eq. 5's gain while the wave runs, when `inhibition` is on (0: inhibition.gain). [choice:
    with several environments the other environments' synapses drive every cell in proportion
    to the network's activity; a global inhibition, also in proportion to it, offsets much of
    that drive, which otherwise speeds the front up into a near-synchronous sweep. Tuned per
    scenario: two-environments sets 0.0055 (benchmarks/RESULTS.md, "Several environments"); the
    oscillation scenario 0.014, against the noise's random spikes at the sinusoid's peaks
    (benchmarks/RESULTS.md, "The oscillation's wave")]"""
    inhibition_tau: float = param(0.0, non_negative(TIME_CONSTANT_LIMIT, "ms; 0 uses inhibition.tau"))
    """Eq. 4's tau_e while the wave runs (0: inhibition.tau). [tuned on two-environments: 8 ms,
    near the 7.2 ms an input counts in Eq. 3 there (active_fraction 0.75), so the inhibition
    follows the crosstalk's share of Eq. 3's gain; at tau_syn (25 ms) it outlasted the front's
    largest burst and silenced the cells the front reached late]"""
    reward_cost: float = param(1.0, positive(1e6))
    """C, reward per unit path length, for delaying the fronts of lesser targets. [choice]"""
    stdp_sign: str = "anti"
    """The wave's STDP polarity: "anti" (d = -1, the paper's reverse STDP: the field points back
    to the targets) or "pro" (d = +1, ordinary STDP: every vector reversed, up to the adaptation
    the paper mentions; the agent then follows the reversed spike force). [paper: anti; the
    Discussion weighs pro]"""


TIME_LIMIT_MOST = 600_000.0
"""The longest trial any scenario may ask for, ms (ten minutes of model time)."""


@dataclass(frozen=True, kw_only=True)
class NavigateParameters:
    """Phase 3 (d = 0): tonic input at the agent; spikes pull it (Eq. 10-11)."""

    drive: float = param(24.0, non_negative(1e4, "nA"))
    """Peak tonic current at the agent's position, nA. [tuned: on the built-in and generated
    arenas the worst path ratio fell from 1.17 (12 nA) to 1.14; 36-48 nA gave no further gain]"""
    drive_sigma: float = param(1.5, positive(100.0, "cell spacings"))
    """Width of the tonic drive, cell spacings. [tuned]"""
    synaptic_gain: float = param(1.0, non_negative(100.0))
    """Multiplies a_syn during navigation. [tuned]"""
    adaptation_scale: float = param(0.050025, non_negative(100.0))
    """Multiplies the adaptation jump i_Ca during navigation: 0.8 nA per spike (0.050025 x 16
    nA, the 0.8004 nA of 0.0667 x 12 nA before neuron.ca_increment rose). [tuned: with the full jump a
    tonically driven cell fires ~1 Hz and the bump is too sparse to carry the SVF's bias;
    biologically, cholinergic modulation suppresses this calcium-activated current]"""
    force_gain: float = param(0.0015, non_negative(1e3, "per ms per spike"))
    """a_F / M: velocity gained per ms per unit displacement of one spike, per ms. [tuned with
    damping and the STDP amplitudes: 0.002 with damping 0.02 (and A_ji 0.3, A_ij 0.2) rounded
    inner corners about two spacings out (spiral 1.10-1.14 x the geodesic); 0.0015 with damping 0.03, a
    slower agent with a shorter memory, keeps closer to the field (spiral 1.067-1.087, corridor
    maze 1.045-1.068); 0.001 with 0.03 timed out in the spiral (benchmarks/RESULTS.md)]"""
    damping: float = param(0.03, non_negative(1e3, "per ms"))
    """c / M, per ms. [tuned with force_gain: the agent averages the pull of the spikes of ~33 ms]"""
    goal_radius: float = param(3.0, positive(1e3, "cell spacings"))
    """A trial has reached a target within this many spacings of it, unless goal_distance is
    set. [choice]"""
    goal_distance: float = param(0.0, non_negative(1e6, "arena units; 0 uses goal_radius"))
    """A trial has reached a target within this distance of it, in the arena's own units
    (metres on a ROS map, map cells on a Moving AI map); above 0 it wins over goal_radius.
    [choice: 0, so that the default is set in spacings and fits an arena of any size]"""
    time_limit: float = param(12000.0, positive(TIME_LIMIT_MOST, "ms: ten minutes of model time"))
    """Longest trial, ms of model time, unless `time_per_spacing` gives a start more; then the
    trial is a timeout. [choice: the agent's speed is set in cell spacings, so a denser sheet
    makes trials longer; at 4000 cells one spiral start needed 8.0 s of 8]"""
    time_per_spacing: float = param(100.0, non_negative(1e4, "ms per cell spacing"))
    """A start gets at least this many ms per cell spacing of its geodesic to the nearest
    target (as the wave's front diagnostics measure it), when that is more than `time_limit`; 0
    leaves `time_limit` alone. [choice: about three times the agent's pace on the T-maze, 35 ms
    a spacing of path at its own seed (1.049 in 3.90 s at a spacing of 0.0095), so a start 250
    spacings along a corridor is not cut off at 12 s while on its way; the T-maze's starts, at
    most ~110 spacings away, keep 12 s and their runs are unchanged]"""
    sample_every: float = param(1.0, positive(5.0, "ms: the output contract asks for a trajectory point every 5 ms "
                                                   "or less"))
    """Trajectory sampling interval, ms. [choice: the output contract asks for <= 5 ms]"""
    carry_adaptation: bool = False
    """Start navigation with the adaptation i_Ca the wave left (decaying with tau_Ca), instead of
    a rested sheet. [choice: rested; the `adaptation` experiment measures the other]"""
    noise: bool = True
    """Background noise during navigation. [paper]"""
    inhibition: bool = True
    """Global inhibition gate a_inh. [paper: weak inhibition on]"""
    pro_damping: float = param(0.05, non_negative(1e3, "per ms"))
    """c / M in place of `damping` when the field is pro-STDP's (wave.stdp_sign = "pro"), per ms.
    [tuned: the reversed pull also reverses the pull of the agent's own bump of activity, which
    lags behind a moving agent (a drag under anti, a thrust under pro) and is one-sided at a wall
    (pulling the agent off it under anti, onto it under pro). At the defaults (0.03, drive_sigma
    1.5) pro reached 2 of the T-maze's 5 starts without noise (4000 cells, kNN synapses), sliding
    along the walls past the target; 0.05 with pro_drive_sigma 2.5 reached 4 of 5 (5 of 5 at 2000
    cells), 0.07 was too slow for the 6 s allowed, drive_sigma 3.0 reached 3 of 5]"""
    pro_drive_sigma: float = param(2.5, positive(100.0, "cell spacings"))
    """drive_sigma in place of `drive_sigma` under pro-STDP, cell spacings. [tuned with pro_damping: a
    wider bump's own pull holds the agent off the walls for longer]"""
    refresh_every: float = param(0.0, non_negative(TIME_LIMIT_MOST, "ms"))
    """A new wave from the same targets every this many ms of the trials (0: none), sent while
    the trials wait and started from the explored weights, so a field that forgetting
    (stdp.decay < 0) fades is made anew; the trials go on from where the agents stand.
    [choice: the paper's Discussion, "rapidly refreshed by initiating another wavefront from the
    same targets"; see `wavewarp experiment refresh`]"""
    mode: str = "move"
    """"move": the agent follows the spikes (Eq. 10-11); "rehearse": no agent moves, a cue at the
    start makes a clump of activity that goes on by itself and drifts along the SVF, and its
    centre is read out as the rehearsed path (the paper's Discussion, after Hopfield 2010).
    [choice: move, the paper's navigation]"""
    rehearse_cue_ms: float = param(20.0, positive(10_000.0, "ms"))
    """How long the cue (the tonic drive at the start, `drive` and `drive_sigma`) is on, ms.
    [tuned: long enough for ~300 spikes (4000 cells), a clump that outlives it]"""
    rehearse_synaptic_gain: float = param(1.5, non_negative(100.0))
    """Eq. 3's a_syn multiplier while rehearsing, in place of `synaptic_gain`. [tuned on the T-maze
    (2000 cells, kNN synapses, noise off): at 1.0 the clump died within 10 ms of the cue's end,
    at 2.0 (inhibition 0.1) within 100 ms, at 3.0 within 160 ms; 1.5 with inhibition 0.01 kept it
    alive to the target; 2.0 with 0.01 did as well with 1.5 times the spikes]"""
    rehearse_inhibition_gain: float = param(0.01, non_negative(1e3, "nA per unit of i_e"))
    """Eq. 5's gain while rehearsing, in place of `inhibition.gain`. [tuned with rehearse_synaptic_gain:
    0.1 (the moving agent's) or 0.02 ended the clump within 250 ms; 0.01 let it sustain itself]"""
    rehearse_readout_ms: float = param(5.0, positive(1000.0, "ms"))
    """Window of the population vector: the clump's centre is the mean place of the spikes, each
    weighted by exp(-age / window). [choice: a few ms, against the clump's ~1 spacing per ms
    drift]"""
    rehearse_dissolve: float = param(1.0, non_negative(1e6, "spikes"))
    """The clump has dissolved once the window's weighted spike count falls below this (after the
    cue). [choice: under one spike in the last few ms]"""
    rehearse_time_limit: float = param(4000.0, positive(TIME_LIMIT_MOST, "ms"))
    """Longest rehearsal, ms. [choice: the moving agent's trials take up to 4 s on the T-maze]"""
    rehearse_stall_ms: float = param(200.0, positive(TIME_LIMIT_MOST, "ms"))
    """A rehearsal that ends alive but away from a target has stalled if its centre moved less than
    a spacing over this last stretch (else it is a timeout). [choice]"""
    push_amplitude: float = param(0.0, non_negative(1.0, "cell spacings per ms^2"))
    """An external push, part of Eq. 11's F_ext: its force over the agent's mass, cell spacings
    per ms^2; 0: none. [choice: beyond the paper, which names external forces; see `wavewarp
    experiment perturbation`]"""
    push_at: float = param(300.0, non_negative(TIME_LIMIT_MOST, "ms"))
    """Onset of the first push, ms of the trial. [choice]"""
    push_every: float = param(0.0, non_negative(TIME_LIMIT_MOST, "ms"))
    """From one push's onset to the next, ms; 0: one push. [choice]"""
    push_duration: float = param(20.0, positive(10_000.0, "ms"))
    """How long a push lasts, ms (at most push_every). [choice: short against the agent's ~33 ms
    memory of its pull, a shove]"""
    push_direction: float = param(-1.0, Range(-1.0, 360.0, hi_open=True,
                                              text="must be -1 (a direction drawn per trial and push from the "
                                                   "seed) or an angle in degrees, 0 to 360"))
    """The push's direction, degrees counter-clockwise from +x; -1: drawn for each trial and push
    from the seed and the trial's key, so a rerun pushes alike. [choice]"""

    def goal_reach(self, spacing: float) -> float:
        """The distance within which a trial has reached a target, arena units: goal_distance,
        or goal_radius spacings h where goal_distance is 0."""
        return self.goal_distance if self.goal_distance > 0 else self.goal_radius * spacing


@dataclass(frozen=True, kw_only=True)
class ModelParameters:
    neuron: NeuronParameters = field(default_factory=NeuronParameters)
    synapse: SynapseParameters = field(default_factory=SynapseParameters)
    stdp: StdpParameters = field(default_factory=StdpParameters)
    inhibition: InhibitionParameters = field(default_factory=InhibitionParameters)
    oscillation: OscillationParameters = field(default_factory=OscillationParameters)
    cells: PlaceCellParameters = field(default_factory=PlaceCellParameters)
    explore: ExploreParameters = field(default_factory=ExploreParameters)
    wave: WaveParameters = field(default_factory=WaveParameters)
    navigate: NavigateParameters = field(default_factory=NavigateParameters)

    def replace(self, **groups: dict) -> "ModelParameters":
        """A copy with some fields of some groups changed: replace(wave={"noise": True})."""
        changed = {}
        for name, values in groups.items():
            changed[name] = dataclasses.replace(getattr(self, name), **values)
        return dataclasses.replace(self, **changed)


GROUPS = tuple(f.name for f in dataclasses.fields(ModelParameters))
EXPLORATION_GROUPS = ("neuron", "inhibition", "oscillation", "cells", "explore")
"""Parameter groups a spiking exploration depends on (with synapse.inputs_per_cell and
synapse.weight, the arena, the targets and the seed): a saved network is reused only where they
match."""


SINGLE_ENVIRONMENT_DEFAULTS = "single-environment"
SEVERAL_ENVIRONMENT_DEFAULTS = "several-environments"


@dataclass(frozen=True)
class Default:
    """A field's default for one kind of scenario, and where that value came from (the field's
    unit and range are those of its dataclass field above)."""

    value: float | int | bool | str
    note: str


SEVERAL_ENVIRONMENTS: dict[str, dict[str, Default]] = {
    "synapse": {
        "inputs_per_cell": Default(64, "[tuned on two-environments at 3000 cells: m per environment "
                                       "(explore.partners = \"per_environment\"), 128 slots for two; 64 strongest "
                                       "overall (32 an environment) left the waves dead near their targets]"),
        "active_fraction": Default(0.75, "[tuned on two-environments: an input counts in Eq. 3 for 7.2 ms, not "
                                         "58, so the other environments' inputs, spread over time, rarely coincide "
                                         "with a front's; 0.70 let the '∞' wave sweep (paths timed out), 0.72 held]"),
        "b_syn": Default(0.05, "[tuned on two-environments: Eq. 3's gain keeps growing with the inputs active "
                               "together instead of saturating, so a front's near-simultaneous inputs get much more "
                               "gain than the sparse crosstalk]"),
        "weight": Default(0.33, "[tuned on two-environments: 0.31 stopped the '∞' wave at 75 % of the cells, "
                                "0.37 let it sweep the sheet in 32 ms]"),
    },
    "stdp": {
        "amplitude_causal": Default(0.3, "[tuned on two-environments with amplitude_anticausal and tau]"),
        "amplitude_anticausal": Default(0.28, "[tuned on two-environments: just below A_ji, so a wave's net "
                                              "change of a cell's synapses is near zero and the other environments' "
                                              "synapses add no pull towards their arena's centroid to Eq. 9: "
                                              "coherence in the inactive environment 0.35-0.36 against 0.56-0.58 "
                                              "with 0.2]"),
        "tau": Default(25.0, "[tuned on two-environments with the amplitudes]"),
    },
    "explore": {
        "partner_reach": Default(0.0, "[tuned on two-environments: the paper's m strongest partners wherever "
                                      "they are; the single-environment reach of 3.4 spacings holds ~36 cells, "
                                      "fewer than 64 partners, and the waves died where they started]"),
    },
    "navigate": {
        "force_gain": Default(0.002, "[tuned on two-environments; with one environment's 0.0015 and its damping "
                                     "0.03 together the agent, slower through the crosstalk spikes, timed out 4 "
                                     "of 6 starts in the halls pair. The damping is one environment's 0.03: with 0.02 (tuned with this gain "
                                     "on two-environments alone) the agent overshot a door 0.1 wide and looped "
                                     "in the room beyond, 1.54 x the geodesic, where 0.03 gave 1.06, and "
                                     "two-environments' worst path fell from 1.075 to 1.068 (benchmarks/RESULTS.md)]"),
    },
    "wave": {
        "inhibition": Default(True, "[tuned on two-environments: a global inhibition during the wave, in "
                                    "proportion to the network's activity as the crosstalk is, offsets much of "
                                    "it; without it the front sped up into a sweep of the whole sheet in ~20 ms]"),
        "inhibition_tau": Default(8.0, "[tuned on two-environments: near the 7.2 ms an input counts in Eq. 3; "
                                       "at 25 ms the inhibition of the front's largest burst outlasted it and "
                                       "left corner cells silent]"),
    },
}
"""The defaults of a scenario of several environments that differ from one environment's: a
cell's inputs from the other environments (its partners there, at random places in this one)
are crosstalk, and these make the cells coincidence detectors and cancel the mean of it
(docs/environments.md). A scenario's own tables override any of them. The fields that
follow the environment count and the cell count are in `derived_defaults`."""

ADAPTATION_PER_SPIKE = ExploreParameters().adaptation_scale * NeuronParameters().ca_increment
"""nA: the adaptation jump per spike while exploring and navigating, as the single-environment
defaults give it (0.050025 x 16 nA = 0.8004). [tuned: see ExploreParameters.adaptation_scale]"""
CA_INCREMENT_PER_SLOT = 60.0 / 128
"""nA per synapse slot: neuron.ca_increment with several environments. [tuned on
two-environments: 60 nA, above the largest drive of its 128 inputs after a cell's spike, so no
cell fires twice; the drive's bound grows with the slots]"""
INHIBITION_GAIN = 0.0055
"""wave.inhibition_gain of two environments of 3000 cells with m = 64 and weight 0.33, the values
it was tuned at. [tuned on two-environments: 0.005 let the SVF grow 1.5-3.5 degrees worse, 0.006
lost branches of 62-67 cells at seeds 2-3 (benchmarks/RESULTS.md)]"""
INHIBITION_REFERENCE = (3000, 2, 64 * 0.33)
"""(cells, environments, m x weight) of INHIBITION_GAIN."""
INHIBITION_CELL_EXPONENT = 0.75
"""The gain falls as cells^-0.75. [measured on the capacity experiment's room and maze, two
environments: of 0.7, 1, 1.5 and 2 x a 1 / N law's gain, 1 kept both waves healthy at 2000 and
4000 cells, and 1.5 at 8000, where 1 let the crosstalk start 27 fronts of its own in the room
and 2 killed both (benchmarks/RESULTS.md, "Several environments out of the box"). The mean crosstalk a cell gets is the weight x its inputs from the other
environments x the fraction of the cells active, and the inhibition counts the active cells, so
the gain that offsets the mean falls as 1 / N; a wave sweeps when the rarest excursions above
the mean start fronts of their own, and with more cells, over a longer wave, there are more of
them: the margin above the mean grows with N]"""
INHIBITION_ENVIRONMENT_EXPONENT = 1.25
"""The gain grows as (environments - 1)^1.25. [measured: three environments of 2000 cells needed
more than twice the gain of two: at twice it the crosstalk started fronts of its own in all
three waves, and no gain kept all three healthy (benchmarks/RESULTS.md, "Several environments
out of the box"); Eq. 3's gain grows with the crosstalk inputs too, so their current grows
faster than their number]"""


def derived_defaults(params: ModelParameters, environments: int) -> dict[str, dict]:
    """The several-environment defaults that follow other values: the adaptation jump above the
    drive of every synapse slot (exploration and navigation keeping ADAPTATION_PER_SPIKE), and
    the wave's inhibition following the crosstalk (INHIBITION_GAIN and its exponents)."""
    from .sizes import synapse_slots

    s = params.synapse
    slots = synapse_slots(s.inputs_per_cell, environments, params.explore.partners)
    ca = CA_INCREMENT_PER_SLOT * slots
    cells, others, drive = INHIBITION_REFERENCE
    gain = (INHIBITION_GAIN * (s.inputs_per_cell * s.weight / drive)
            * ((environments - 1) / (others - 1)) ** INHIBITION_ENVIRONMENT_EXPONENT
            * (cells / params.cells.cell_count) ** INHIBITION_CELL_EXPONENT)
    return {"neuron": {"ca_increment": ca},
            "explore": {"adaptation_scale": ADAPTATION_PER_SPIKE / ca},
            "navigate": {"adaptation_scale": ADAPTATION_PER_SPIKE / ca},
            "wave": {"inhibition_gain": gain}}


@dataclass(frozen=True)
class AppliedDefaults:
    """Which defaults a scenario's parameters started from (summary.json's `parameters.defaults`)."""

    name: str = SINGLE_ENVIRONMENT_DEFAULTS
    """SINGLE_ENVIRONMENT_DEFAULTS or SEVERAL_ENVIRONMENT_DEFAULTS."""
    environments: int = 1
    fields: tuple[tuple[str, float | int | bool | str], ...] = ()
    """("group.field", value) of every several-environment default in use (not overridden)."""

    def as_dict(self) -> dict:
        return {"name": self.name, "environments": self.environments, "fields": dict(self.fields)}


def default_parameters(environments: int = 1) -> ModelParameters:
    """The defaults of a scenario of `environments` environments before its own tables: exactly
    ModelParameters() for one, with SEVERAL_ENVIRONMENTS for more (then `complete_defaults`)."""
    if environments < 2:
        return ModelParameters()
    return ModelParameters().replace(**{g: {f: d.value for f, d in fields.items()}
                                        for g, fields in SEVERAL_ENVIRONMENTS.items()})


def complete_defaults(params: ModelParameters, environments: int,
                      overrides: dict[str, dict]) -> tuple[ModelParameters, AppliedDefaults]:
    """`params` (default_parameters(environments) with the scenario's `overrides` applied, its
    cell count settled) with each `derived_defaults` field the scenario did not set, and which
    defaults are in use. One environment: `params` unchanged."""
    if environments < 2:
        return params, AppliedDefaults()
    given = {g: set(v) for g, v in overrides.items()}
    derived = {g: {f: v for f, v in fields.items() if f not in given.get(g, ())}
               for g, fields in derived_defaults(params, environments).items()}
    params = params.replace(**derived)
    used = [(f"{g}.{f}", d.value) for g, fields in SEVERAL_ENVIRONMENTS.items() for f, d in fields.items()
            if f not in given.get(g, ())]
    used += [(f"{g}.{f}", v) for g, fields in derived.items() for f, v in fields.items()]
    return params, AppliedDefaults(SEVERAL_ENVIRONMENT_DEFAULTS, environments, tuple(sorted(used)))


FRONT_SPEED = ((1.0, 1.0), (0.9, 0.891), (0.8, 0.777), (0.7, 0.658), (0.6, 0.552), (0.55, 0.488), (0.5, 0.436),
               (0.45, 0.381))
"""(weight scale s, front speed v(s) / v(1)): the synapses onto the cells of a band 15 spacings
wide scaled by s, at the default parameters. [measured: `wavewarp.phases.cost_calibration.measure`, the
mean of seeds 1-3 on a 1000-cell room (spread +-0.03); with the whole room at s = 0.4 a front
without noise missed 3-5 % of the cells, at 0.35 it died at its start]"""


@dataclass(frozen=True, kw_only=True)
class CostParameters:
    """A costly region (a scenario's [[costs]]; beyond the paper, see wavewarp/world/cost.py): the
    synapses onto its cells are weakened until the front there runs at 1 / factor of its speed."""

    factor: float = param(1.0, Range(1.0, math.floor(10.0 / FRONT_SPEED[-1][1]) / 10.0,
                                     note="the dearest cost the front can carry"))
    """Cost per unit length relative to free ground. [choice: >= 1, ground no cheaper than free
    space; the top is 1 / the slowest speed of front_speed, rounded down]"""
    front_speed: tuple[tuple[float, float], ...] = FRONT_SPEED
    """The calibration the factor is mapped by, from `wavewarp.phases.cost_calibration.measure`."""
