"""Adapting LIF place cell (Eq. 1-2) on a sheet without synapses, against analytic solutions.

Step n integrates [n dt, (n + 1) dt] with exponential Euler, which is exact for a current held
constant over the step, so after step n the membrane of a cell at rest under a constant current I
is u((n + 1) dt) = u_rest + R I (1 - exp(-(n + 1) dt / tau_m)); a spike during step n is stamped
at (n + 1) dt, i.e. the first spike is in step ceil(t* / dt) - 1 with
t* = tau_m ln(R I / (R I - threshold)).
"""

import math

import numpy as np
import pytest

from sheet_helpers import constant_exciters, empty_synapses, make_params, make_sheet, quiet_phase

ALT_NEURON = {"capacitance": 1.5, "resistance": 10.0, "threshold": 8.0, "dt": 0.1}  # tau_m = 15 ms


def _sheet(device, currents, neuron=None, phase=None, seed=1):
    params = make_params(neuron=neuron or {})
    sheet = make_sheet(len(currents), params, device, seed)
    empty_synapses(sheet)
    constant_exciters(sheet, currents)
    sheet.begin_phase(phase or quiet_phase())
    return sheet, params


def _reference_lif(current, n_steps, nrn, ca_increment, u0=0.0):
    """float64 step loop with the documented order: the step's input uses i_Ca at the start of the
    step; i_Ca decays; a refractory cell is held at reset; otherwise exact exponential step, spike
    when u >= threshold (reset, refractory, i_Ca += increment). Returns u, ca after each step, the
    spike steps, and the smallest |u - threshold| met (a guard against float32 ties)."""
    dt, tau_m = nrn.dt, nrn.tau_m
    md, cd = math.exp(-dt / tau_m), math.exp(-dt / nrn.tau_ca)
    refr_steps = int(round(nrn.refractory / dt))
    u, ca, refr = u0, 0.0, 0
    us, cas, spikes, margin = [], [], [], math.inf
    for n in range(n_steps):
        i = current - ca
        ca *= cd
        if refr > 0:
            refr -= 1
            u = nrn.u_reset
        else:
            u_inf = nrn.u_rest + nrn.resistance * i
            v = u_inf + (u - u_inf) * md
            margin = min(margin, abs(v - nrn.threshold))
            if v >= nrn.threshold:
                v = nrn.u_reset
                refr = refr_steps
                ca += ca_increment
                spikes.append(n)
            u = v
        us.append(u)
        cas.append(ca)
    return np.array(us), np.array(cas), spikes, margin


@pytest.mark.parametrize("neuron", [{}, ALT_NEURON], ids=["paper", "alt"])
def test_membrane_trace_matches_analytic_solution(device, neuron):
    currents = np.array([0.0, 0.1, 0.3, 0.45, 0.7, 1.2], np.float32)  # nA; the last two spike
    sheet, params = _sheet(device, currents, neuron)
    nrn = params.neuron
    n_steps = 400
    trace = np.empty((n_steps, len(currents)))
    for n in range(n_steps):
        sheet.step()
        trace[n] = sheet.u.numpy()
    t = (np.arange(n_steps) + 1) * nrn.dt
    ri = nrn.resistance * currents.astype(np.float64)
    analytic = nrn.u_rest + ri[None, :] * (1.0 - np.exp(-t[:, None] / nrn.tau_m))
    first = sheet.first_spike_step.numpy()
    for c in range(len(currents)):
        upto = n_steps if first[c] < 0 else first[c]  # the trace before the first spike
        assert upto > 20
        np.testing.assert_allclose(trace[:upto, c], analytic[:upto, c], rtol=1e-5, atol=1e-5)
    subthreshold = ri < nrn.threshold
    assert np.all(first[subthreshold] == -1)
    assert np.all(first[~subthreshold] >= 0)


@pytest.mark.parametrize("neuron", [{}, ALT_NEURON], ids=["paper", "alt"])
def test_first_spike_step_matches_threshold_crossing_time(device, neuron):
    params = make_params(neuron=neuron)
    nrn = params.neuron
    ratio = np.array([1.04, 1.1, 1.2, 1.5, 2.0, 4.0, 10.0, 40.0])  # R I / threshold
    currents = (ratio * nrn.threshold / nrn.resistance).astype(np.float32)
    ri = nrn.resistance * currents.astype(np.float64)
    t_star = nrn.tau_m * np.log(ri / (ri - nrn.threshold))
    k = t_star / nrn.dt
    # guard: the crossing must not fall within float32 noise of a step boundary
    assert np.all(np.abs(k - np.round(k)) > 1e-3), k
    expected = np.ceil(k).astype(int) - 1
    sheet, _ = _sheet(device, currents, neuron)
    for _ in range(int(expected.max()) + 5):
        sheet.step()
    np.testing.assert_array_equal(sheet.first_spike_step.numpy(), expected)
    assert np.all(sheet.last_spike_step.numpy() >= expected)


@pytest.mark.parametrize(
    "neuron",
    [{}, {"u_reset": -4.0, "refractory": 3.0}, {"refractory": 0.6, "dt": 0.1}],
    ids=["paper", "reset-4mV-3ms", "0.6ms"],
)
def test_refractory_period_holds_membrane_at_reset(device, neuron):
    params = make_params(neuron=neuron)
    nrn = params.neuron
    refr_steps = int(round(nrn.refractory / nrn.dt))
    current = 5.0  # R I = 100 mV: the cell fires as soon as it is released
    ri = nrn.resistance * current
    k_first = math.ceil(nrn.tau_m * math.log((ri - nrn.u_rest) / (ri - nrn.threshold)) / nrn.dt)
    k_again = math.ceil(nrn.tau_m * math.log((ri - nrn.u_reset) / (ri - nrn.threshold)) / nrn.dt)
    sheet, _ = _sheet(device, [current], neuron)
    n_steps = 200
    u = np.empty(n_steps)
    spiked = np.zeros(n_steps, bool)
    for n in range(n_steps):
        spiked[n] = sheet.step() == 1
        u[n] = sheet.u.numpy()[0]
    spikes = np.flatnonzero(spiked)
    assert spikes[0] == k_first - 1
    isi = np.diff(spikes)
    assert len(isi) >= 3
    # released after refr_steps steps held at reset, then k_again integrating steps to threshold
    assert np.all(isi == refr_steps + k_again), (isi, refr_steps, k_again)
    md = math.exp(-nrn.dt / nrn.tau_m)
    u_inf = nrn.u_rest + ri
    for s in spikes[:-1]:
        assert u[s] == np.float32(nrn.u_reset)  # reset in the spike step
        np.testing.assert_array_equal(u[s + 1 : s + 1 + refr_steps], np.float32(nrn.u_reset))
        # first free step integrates from the reset potential
        expected = u_inf + (nrn.u_reset - u_inf) * md
        assert u[s + 1 + refr_steps] == pytest.approx(expected, rel=1e-5, abs=1e-5)
    assert sheet.spike_total.numpy()[0] == len(spikes)


@pytest.mark.parametrize("scale", [1.0, 0.25])
def test_adaptation_current_jumps_by_increment_then_decays(device, scale):
    params = make_params()
    nrn = params.neuron
    inc = nrn.ca_increment * scale
    current = 2.0  # fires once at step 28; afterwards 2 - i_Ca keeps it silent for a while
    sheet, _ = _sheet(device, [current], phase=quiet_phase(adaptation_scale=scale))
    n_steps = 400
    ca = np.empty(n_steps)
    spikes = []
    for n in range(n_steps):
        if sheet.step():
            spikes.append(n)
        ca[n] = sheet.ca.numpy()[0]
    assert spikes and spikes[0] == 28
    s = spikes[0]
    assert np.all(ca[:s] == 0.0)
    assert ca[s] == pytest.approx(inc, rel=1e-6)
    upto = spikes[1] if len(spikes) > 1 else n_steps
    k = np.arange(upto - s)
    np.testing.assert_allclose(ca[s:upto], inc * np.exp(-k * nrn.dt / nrn.tau_ca), rtol=2e-5)
    if scale == 1.0:
        assert len(spikes) == 1  # 8 nA of adaptation against 2 nA of drive


def test_adaptation_shapes_spike_train_like_reference(device):
    """Tonic drive with a small adaptation jump: ISIs lengthen as i_Ca builds up; spike steps and the
    i_Ca trace match a float64 reference of Eq. 1-2 with the same step order."""
    neuron = {"ca_increment": 0.15, "tau_ca": 300.0}
    params = make_params(neuron=neuron)
    nrn = params.neuron
    currents = [1.2, 1.7, 2.0]
    sheet, _ = _sheet(device, currents, neuron, phase=quiet_phase(adaptation_scale=1.0))
    n_steps = 3000
    ca = np.empty((n_steps, len(currents)))
    u = np.empty((n_steps, len(currents)))
    fired = [[] for _ in currents]
    for n in range(n_steps):
        if sheet.step():
            for c in np.flatnonzero(sheet.last_spike_step.numpy() == n):
                fired[c].append(n)
        ca[n] = sheet.ca.numpy()
        u[n] = sheet.u.numpy()
    for c, current in enumerate(currents):
        u_ref, ca_ref, spikes_ref, margin = _reference_lif(current, n_steps, nrn, nrn.ca_increment)
        assert margin > 3e-4, "reference crossing too close to threshold for a float32 comparison"
        assert len(spikes_ref) >= 5
        isi_ref = np.diff(spikes_ref)
        assert isi_ref[-1] > isi_ref[0]  # adaptation is visible
        assert fired[c] == spikes_ref
        np.testing.assert_allclose(ca[:, c], ca_ref, rtol=1e-4, atol=1e-6)
        np.testing.assert_allclose(u[:, c], u_ref, rtol=1e-4, atol=2e-4)
    np.testing.assert_array_equal(sheet.spike_total.numpy(), [len(f) for f in fired])
    np.testing.assert_array_equal(sheet.first_spike_step.numpy(), [f[0] for f in fired])
    np.testing.assert_array_equal(sheet.last_spike_step.numpy(), [f[-1] for f in fired])
    np.testing.assert_array_equal(sheet.prev_spike_step.numpy(), [f[-2] for f in fired])


def test_subthreshold_current_never_spikes(device):
    params = make_params()
    nrn = params.neuron
    currents = np.array([0.0, 0.25, 0.49, 0.4995], np.float32)  # R I up to 9.99 mV < 10 mV
    assert np.all(nrn.resistance * currents.astype(np.float64) < nrn.threshold)
    sheet, _ = _sheet(device, currents)
    total = 0
    for _ in range(4000):  # 800 ms = 40 tau_m: the membrane has converged
        total += sheet.step()
    assert total == 0
    np.testing.assert_array_equal(sheet.spike_total.numpy(), 0)
    np.testing.assert_array_equal(sheet.first_spike_step.numpy(), -1)
    np.testing.assert_allclose(sheet.u.numpy(), nrn.resistance * currents, rtol=1e-5, atol=1e-6)


def test_background_noise_is_white_with_configured_std(device):
    """i_ns: with the threshold out of reach, u_{n+1} - u_n e^{-dt/tau} = R (1 - e^{-dt/tau}) i_ns(n),
    so each step's noise sample can be read back from the membrane."""
    params = make_params(neuron={"threshold": 1e9})
    nrn = params.neuron
    n_cells, n_steps = 64, 200
    sheet, _ = _sheet(device, np.zeros(n_cells, np.float32), {"threshold": 1e9},
                      phase=quiet_phase(noise=True), seed=7)
    u = np.zeros((n_steps + 1, n_cells))
    for n in range(n_steps):
        sheet.step()
        u[n + 1] = sheet.u.numpy()
    md = math.exp(-nrn.dt / nrn.tau_m)
    xi = (u[1:] - u[:-1] * md) / (nrn.resistance * (1.0 - md))
    assert abs(xi.mean()) < 0.05 * nrn.noise_std
    assert xi.std() == pytest.approx(nrn.noise_std, rel=0.03)
    lag1 = np.mean(xi[1:] * xi[:-1]) / xi.var()
    assert abs(lag1) < 0.05
    cross = np.mean(xi[:, 1:] * xi[:, :-1]) / xi.var()
    assert abs(cross) < 0.05


def test_cells_start_and_reset_at_rest_potential(device):
    """With u_rest != 0 a fresh or reset sheet should sit at u_rest, where it stays without input."""
    neuron = {"u_rest": -5.0, "u_reset": -5.0}
    sheet, params = _sheet(device, [0.0, 0.0], neuron)
    fresh = sheet.u.numpy().copy()
    for _ in range(50):
        sheet.step()
    sheet.reset()
    np.testing.assert_allclose(sheet.u.numpy(), params.neuron.u_rest)
    np.testing.assert_allclose(fresh, params.neuron.u_rest)
