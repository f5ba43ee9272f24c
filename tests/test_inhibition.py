"""Global inhibition (Eq. 4-6) driven by known spike counts per step.

After step n: i_e <- i_e exp(-dt / tau_e) + a_e * (spikes of step n)      (Eq. 4)
              i_inh = gain * max(i_e - I_e0, 0) with the phase's gate on, 0 off   (Eq. 5-6)
and every cell feels -i_inh during step n + 1.
"""

import math

import numpy as np
import pytest

from sheet_helpers import SpikeRecorder, empty_synapses, make_params, make_sheet, quiet_phase, random_trains, run_forced, schedule_from_trains

N_FORCED = 30
PROBE = N_FORCED  # an unforced cell with a constant subthreshold drive
PROBE_NA = 0.45
CUSTOM = {"tau": 50.0, "increment": 0.5, "threshold": 2.0, "gain": 0.3}


def _trains(n_steps):
    rng = np.random.default_rng(9)
    trains = random_trains(rng, N_FORCED, n_steps, rate=0.01, min_gap=12)
    burst = n_steps // 3  # most cells at once, then silence: i_e must decay
    for c in range(20):
        trains[c] = sorted({s for s in trains[c] if abs(s - burst) >= 12} | {burst})
    quiet = range(2 * n_steps // 3, 2 * n_steps // 3 + 150)
    return [[s for s in t if s not in quiet] for t in trains] + [[]]


def _run(device, inhibition_params, gate, n_steps):
    params = make_params(inhibition=inhibition_params)
    sheet = make_sheet(N_FORCED + 1, params, device)
    empty_synapses(sheet)
    sheet.begin_phase(quiet_phase(inhibition=gate))
    rec = SpikeRecorder(sheet)
    trains = _trains(n_steps)
    bias = np.zeros(N_FORCED + 1, np.float32)
    bias[PROBE] = PROBE_NA
    drive, current, u = [], [], []

    def observe(n, count):
        drive.append(float(sheet.inhibition_drive.numpy()[0]))
        current.append(float(sheet.inhibition_current.numpy()[0]))
        u.append(float(sheet.u.numpy()[PROBE]))

    counts = run_forced(sheet, schedule_from_trains(trains), n_steps, bias=bias, after_step=observe)
    assert rec.trains(N_FORCED + 1) == trains, "spikes differ from the forced ones"
    expected_counts = np.zeros(n_steps, np.int64)
    for t in trains:
        expected_counts[t] += 1
    np.testing.assert_array_equal(counts, expected_counts)
    return params, np.array(counts), np.array(drive), np.array(current), np.array(u)


def _reference(params, counts, gate):
    inh = params.inhibition
    decay = math.exp(-params.neuron.dt / inh.tau)
    i_e, drive, current = 0.0, [], []
    for c in counts:
        i_e = i_e * decay + inh.increment * c
        drive.append(i_e)
        current.append(inh.gain * max(i_e - inh.threshold, 0.0) if gate else 0.0)
    return np.array(drive), np.array(current)


def _probe_membrane(params, i_inh_seen):
    nrn = params.neuron
    md = math.exp(-nrn.dt / nrn.tau_m)
    u, out = 0.0, []
    for i in i_inh_seen:
        u_inf = nrn.u_rest + nrn.resistance * (PROBE_NA - i)
        u = u_inf + (u - u_inf) * md
        out.append(u)
    return np.array(out)


@pytest.mark.parametrize("inhibition_params", [{}, CUSTOM], ids=["defaults", "custom"])
def test_inhibition_drive_and_current_follow_eq_4_to_6(device, inhibition_params):
    n_steps = 900
    params, counts, drive, current, u = _run(device, inhibition_params, True, n_steps)
    assert counts.max() >= 20 and np.count_nonzero(counts) > 50
    drive_ref, current_ref = _reference(params, counts, True)
    np.testing.assert_allclose(drive, drive_ref, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(current, current_ref, rtol=1e-5, atol=1e-6)
    if params.inhibition.threshold > 0:
        # the threshold I_e0 is crossed both ways during the run
        above = drive_ref > params.inhibition.threshold
        assert above.any() and (~above[1:]).any()
        assert np.all(current[~above] == 0.0)
    # Eq. 6: the probe cell feels the current left by the previous step
    seen = np.concatenate([[0.0], current_ref[:-1]])
    u_ref = _probe_membrane(params, seen)
    assert np.abs(u_ref - _probe_membrane(params, np.zeros(n_steps))).max() > 1.0
    assert np.abs(u_ref - _probe_membrane(params, current_ref)).max() > 1e-2  # the delay matters
    np.testing.assert_allclose(u, u_ref, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("inhibition_params", [{}, CUSTOM], ids=["defaults", "custom"])
def test_inhibition_gated_off_gives_no_current(device, inhibition_params):
    n_steps = 600
    params, counts, drive, current, u = _run(device, inhibition_params, False, n_steps)
    assert counts.max() >= 20
    np.testing.assert_array_equal(current, 0.0)
    # with no inhibition the probe relaxes towards R * PROBE_NA undisturbed
    np.testing.assert_allclose(u, _probe_membrane(params, np.zeros(n_steps)), rtol=1e-5, atol=1e-5)


def test_reset_clears_inhibition_and_eq_4_restarts_from_zero(device):
    params = make_params(inhibition=CUSTOM)
    sheet = make_sheet(N_FORCED + 1, params, device)
    empty_synapses(sheet)
    sheet.begin_phase(quiet_phase(inhibition=True))
    run_forced(sheet, {5: list(range(N_FORCED))}, 10)
    assert sheet.inhibition_current.numpy()[0] > 0.0
    sheet.reset()
    assert sheet.inhibition_drive.numpy()[0] == 0.0 and sheet.inhibition_current.numpy()[0] == 0.0
    start = sheet.step_index
    schedule = {start + 3: list(range(10)), start + 40: list(range(10, 25))}
    drive, current = [], []
    counts = run_forced(sheet, schedule, 80, after_step=lambda n, c: (
        drive.append(float(sheet.inhibition_drive.numpy()[0])),
        current.append(float(sheet.inhibition_current.numpy()[0]))))
    assert counts[3] == 10 and counts[40] == 15 and sum(counts) == 25
    drive_ref, current_ref = _reference(params, counts, True)
    np.testing.assert_allclose(drive, drive_ref, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(current, current_ref, rtol=1e-5, atol=1e-6)
