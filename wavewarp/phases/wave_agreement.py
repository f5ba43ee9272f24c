"""How closely two waves on the same cells, synapses, weights and exciters agree: each cell's
first-spike step, its spike count, each synapse's weight change, the SVF (Eq. 9) drawn from each
side's weight change, and each cell's adaptation current at the end.

Used to check wavewarp's wave against an independent simulator (Brian2: benchmarks/baselines.py,
`tests/test_brian2_agreement.py`, `wavewarp bench --baselines`). `agreement_failures` holds the
targets the check is judged by.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.fixed_point import FIXED_TO_FLOAT
from ..model.params import ModelParameters
from ..model.sheet import Sheet
from ..world.cells import PlaceCells
from .svf import synaptic_vector_field
from .wave import WaveResult, run_wave

SAME_FIRST_SPIKE_FRACTION = 0.995
"""Cells whose first-spike steps are at most one step apart, at least."""
IDENTICAL_FIRST_SPIKE_FRACTION = 0.999
"""Cells whose first-spike steps are identical, at least, where the two models are the same
(Brian2 with `correct_current`)."""
DW_CORRELATION = 0.999
"""Pearson correlation of the weight changes over every synapse, at least."""
SVF_ANGLE_MEDIAN_DEG = 1.0
"""Median angle between the two SVF vectors of a cell, degrees, at most."""
ADAPTATION_RELATIVE = 1e-3
"""Largest difference of a cell's i_Ca at the end, relative to the largest i_Ca: one step's
shift of a spike changes it by dt / tau_Ca = 2e-4; a different jump per spike, by its change."""


@dataclass(frozen=True)
class WaveRecord:
    """What the comparison reads of one wave."""

    first_spike_step: np.ndarray
    """[N] step of each cell's first spike after the wave began (-1: never fired)."""
    spike_count: np.ndarray
    """[N] spikes of each cell during the wave."""
    dw: np.ndarray
    """[N, m] each synapse's weight change, nA (0 in an empty slot)."""
    adaptation: np.ndarray
    """[N] i_Ca of each cell when the wave ended, nA."""
    membrane: np.ndarray | None = None
    """[N] u of each cell when the wave ended, mV (None: not read)."""
    syn_sum: np.ndarray | None = None
    """[N] sum_j w_j i_j of Eq. 3 that each cell would integrate next, nA (None: not read)."""


@dataclass(frozen=True)
class WaveAgreement:
    """The comparison of wave `a` (wavewarp's) with wave `b` (the reference's)."""

    cells: int
    same_first_spike_fraction: float
    """Cells whose first-spike steps are at most one step apart (both never fired counts)."""
    identical_first_spike_fraction: float
    max_first_spike_difference: int
    """Steps, over cells that fired on both sides (-1 where a cell fired on one side only)."""
    single_spike_a: float
    """Fraction of cells that fired exactly once in wave a."""
    single_spike_b: float
    same_spike_count_fraction: float
    dw_correlation: float
    dw_max_difference: float
    """nA, over every synapse."""
    svf_angle_median_deg: float
    svf_angle_p99_deg: float
    """Over cells with an SVF vector on both sides."""
    adaptation_max_relative_difference: float
    syn_sum_max_relative_difference: float | None = None
    """The largest difference of a cell's summed synaptic current at the end, relative to the
    largest such current (None: a side did not read it). Where a weight change acts on the
    current from the next spike on (Brian2's way), it differs by dw * i_j."""
    membrane_max_difference_mv: float | None = None


def checked_wave(cells: PlaceCells, pre: np.ndarray, params: ModelParameters, targets: np.ndarray, seed: int,
                 device: str = "cpu") -> tuple[WaveResult, WaveRecord]:
    """wavewarp's wave on `cells` with synapses `pre` at the explored weight (params.synapse.weight),
    keeping what a comparison reads."""
    sheet = Sheet(cells.positions, params, device, seed, cells.spacing)
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    res = run_wave(sheet, cells, targets, params)
    return res, wave_record(res, params.neuron.dt, sheet)


def wave_record(result: WaveResult, dt: float, sheet=None) -> WaveRecord:
    """A wavewarp wave's record; `result` must have kept its weights (`keep_weights=True`).
    With `sheet` (the wave's, not stepped since) it also reads u and the summed current the
    cells would integrate next: S decayed by a step plus what arrives."""
    if result.weights_before is None or result.weights_after is None:
        raise ValueError("the wave kept no weights: run it with keep_weights=True")
    first = result.first_spike_ms
    step = np.where(np.isnan(first), -1, np.round(np.nan_to_num(first, nan=0.0) / dt) - 1).astype(np.int64)
    dw = (result.weights_after.astype(np.float64) - result.weights_before.astype(np.float64))
    membrane = syn_sum = None
    if sheet is not None:
        membrane = sheet.u.numpy().astype(np.float64)
        decay = np.exp(-dt / sheet.network.params.synapse.tau_syn)
        syn_sum = sheet.syn_sum.numpy().astype(np.float64) * decay + sheet.syn_arrival.numpy() * float(FIXED_TO_FLOAT)
    return WaveRecord(first_spike_step=step, spike_count=result.spike_total.astype(np.int64), dw=dw,
                      adaptation=result.adaptation.astype(np.float64), membrane=membrane, syn_sum=syn_sum)


def spike_record(cell: np.ndarray, step: np.ndarray, cell_count: int, weights_before: np.ndarray,
                 weights_after: np.ndarray, adaptation: np.ndarray, membrane: np.ndarray | None = None,
                 syn_sum: np.ndarray | None = None) -> WaveRecord:
    """A record from a list of spikes (cell, step after the wave began) and the weights [N, m]
    before and after (NaN or anything in empty slots: they count as unchanged)."""
    cell = np.asarray(cell, np.int64)
    first = np.full(cell_count, np.iinfo(np.int64).max)
    np.minimum.at(first, cell, np.asarray(step, np.int64))
    first[first == np.iinfo(np.int64).max] = -1
    dw = np.nan_to_num(np.asarray(weights_after, np.float64) - np.asarray(weights_before, np.float64), nan=0.0)
    return WaveRecord(first_spike_step=first, spike_count=np.bincount(cell, minlength=cell_count), dw=dw,
                      adaptation=np.asarray(adaptation, np.float64), membrane=membrane, syn_sum=syn_sum)


def exciter_arrays(result: WaveResult, cell_count: int, current: float, dt: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(current nA, first step on, first step off) of each cell's exciter in `result`'s wave,
    steps after the wave began; a cell shared by two exciters keeps the earlier one, as
    `run_wave` gives it."""
    amp = np.zeros(cell_count)
    on = np.zeros(cell_count, np.int64)
    off = np.zeros(cell_count, np.int64)
    length = int(round(result.exciter_ms / dt))
    for chosen, start in zip(result.source_cells, result.start_ms):
        fresh = chosen[amp[chosen] == 0]
        amp[fresh] = current
        on[fresh] = int(round(start / dt))
        off[fresh] = on[fresh] + length
    return amp, on, off


def _angles_deg(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    both = (np.linalg.norm(u, axis=1) > 0) & (np.linalg.norm(v, axis=1) > 0)
    a = np.arctan2(u[both, 1], u[both, 0]) - np.arctan2(v[both, 1], v[both, 0])
    return np.degrees(np.abs((a + np.pi) % (2 * np.pi) - np.pi))


def compare_waves(a: WaveRecord, b: WaveRecord, positions: np.ndarray, pre: np.ndarray) -> WaveAgreement:
    """Wave `a` against wave `b` on the same sheet (`positions` [N, 2], `pre` [N, m])."""
    fa, fb = a.first_spike_step, b.first_spike_step
    fired = (fa >= 0) & (fb >= 0)
    gap = np.abs(fa - fb)
    same = np.where(fired, gap <= 1, fa == fb)
    one_side = (fa >= 0) != (fb >= 0)
    valid = pre >= 0
    da, db = a.dw[valid], b.dw[valid]
    corr = float(np.corrcoef(da, db)[0, 1]) if da.std() > 0 and db.std() > 0 else float("nan")
    zero = np.zeros_like(a.dw)
    svf_a = synaptic_vector_field(positions, pre, a.dw, zero)
    svf_b = synaptic_vector_field(positions, pre, b.dw, zero)
    angles = _angles_deg(svf_a, svf_b)
    scale = max(float(np.max(np.abs(b.adaptation))), 1e-12)
    syn = mem = None
    if a.syn_sum is not None and b.syn_sum is not None:
        syn = float(np.max(np.abs(a.syn_sum - b.syn_sum))) / max(float(np.max(np.abs(b.syn_sum))), 1e-12)
    if a.membrane is not None and b.membrane is not None:
        mem = float(np.max(np.abs(a.membrane - b.membrane)))
    return WaveAgreement(
        cells=len(fa),
        same_first_spike_fraction=float(same.mean()),
        identical_first_spike_fraction=float((fa == fb).mean()),
        max_first_spike_difference=-1 if one_side.any() else int(gap[fired].max(initial=0)),
        single_spike_a=float((a.spike_count == 1).mean()),
        single_spike_b=float((b.spike_count == 1).mean()),
        same_spike_count_fraction=float((a.spike_count == b.spike_count).mean()),
        dw_correlation=corr,
        dw_max_difference=float(np.max(np.abs(da - db), initial=0.0)),
        svf_angle_median_deg=float(np.median(angles)) if len(angles) else float("nan"),
        svf_angle_p99_deg=float(np.percentile(angles, 99)) if len(angles) else float("nan"),
        adaptation_max_relative_difference=float(np.max(np.abs(a.adaptation - b.adaptation))) / scale,
        syn_sum_max_relative_difference=syn, membrane_max_difference_mv=mem,
    )


def agreement_failures(ag: WaveAgreement, exact: bool = False) -> list[str]:
    """The targets `ag` misses, one line each (empty: the waves agree). `exact`: the two models
    are the same, so first-spike steps must also be identical for IDENTICAL_FIRST_SPIKE_FRACTION."""
    out = []
    if not ag.same_first_spike_fraction >= SAME_FIRST_SPIKE_FRACTION:
        out.append(f"first spike within one step for {ag.same_first_spike_fraction:.4f} of cells "
                   f"(< {SAME_FIRST_SPIKE_FRACTION})")
    if exact and not ag.identical_first_spike_fraction >= IDENTICAL_FIRST_SPIKE_FRACTION:
        out.append(f"identical first-spike step for {ag.identical_first_spike_fraction:.4f} of cells "
                   f"(< {IDENTICAL_FIRST_SPIKE_FRACTION})")
    if not (ag.single_spike_a == 1.0 and ag.single_spike_b == 1.0):
        out.append(f"cells firing exactly once: {ag.single_spike_a:.4f} and {ag.single_spike_b:.4f} (not all)")
    if not ag.dw_correlation >= DW_CORRELATION:
        out.append(f"weight-change correlation {ag.dw_correlation:.6f} (< {DW_CORRELATION})")
    if not ag.svf_angle_median_deg <= SVF_ANGLE_MEDIAN_DEG:
        out.append(f"SVF angle median {ag.svf_angle_median_deg:.3f} deg (> {SVF_ANGLE_MEDIAN_DEG})")
    if not ag.adaptation_max_relative_difference <= ADAPTATION_RELATIVE:
        out.append(f"adaptation differs by {ag.adaptation_max_relative_difference:.2e} of its largest value "
                   f"(> {ADAPTATION_RELATIVE})")
    return out


def mutations(params: ModelParameters) -> dict[str, ModelParameters]:
    """Copies of `params`, each with one change the check must catch: the STDP sign (d A -> -d A),
    linear summation in place of Eq. 3's, tau_syn and the adaptation jump 5 % up and down."""
    st, syn, n = params.stdp, params.synapse, params.neuron
    changes = {
        "stdp sign": {"stdp": {"amplitude_causal": -st.amplitude_causal,
                               "amplitude_anticausal": -st.amplitude_anticausal}},
        "linear summation": {"synapse": {"summation": "linear"}},
        "tau_syn +5%": {"synapse": {"tau_syn": syn.tau_syn * 1.05}},
        "tau_syn -5%": {"synapse": {"tau_syn": syn.tau_syn * 0.95}},
        "adaptation jump +5%": {"neuron": {"ca_increment": n.ca_increment * 1.05}},
        "adaptation jump -5%": {"neuron": {"ca_increment": n.ca_increment * 0.95}},
    }
    return {name: params.replace(**groups) for name, groups in changes.items()}
