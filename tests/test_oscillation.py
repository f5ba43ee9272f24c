"""The subthreshold sinusoidal drive (paper Fig. 6: 400 Hz): the membrane follows the discrete
response of Eq. 1 to it, and it stays below threshold on its own."""

import math

import numpy as np
import pytest

from sheet_helpers import empty_synapses, make_params, make_sheet
from wavewarp.model.kernel_params import PhaseSettings


@pytest.mark.parametrize("frequency", [400.0, 150.0])
def test_membrane_follows_the_oscillation(device, frequency):
    amp = 0.3  # nA: R * amp = 6 mV, below the 10 mV threshold
    params = make_params(oscillation={"amplitude": amp, "frequency": frequency})
    sheet = make_sheet(3, params, device)
    empty_synapses(sheet)
    sheet.begin_phase(PhaseSettings(name="osc"))
    dt, nrn = params.neuron.dt, params.neuron
    decay = math.exp(-dt / nrn.tau_m)
    u_ref, u = 0.0, []
    ref = []
    for n in range(600):
        assert sheet.step() == 0
        u_inf = nrn.resistance * amp * math.sin(2 * math.pi * frequency / 1000.0 * n * dt)
        u_ref = u_inf + (u_ref - u_inf) * decay
        ref.append(u_ref)
        u.append(sheet.u.numpy()[0])
    np.testing.assert_allclose(u, ref, rtol=1e-4, atol=1e-5)
    # a first-order low-pass: the steady amplitude is R A / sqrt(1 + (w tau)^2)
    w = 2 * math.pi * frequency / 1000.0
    expected = nrn.resistance * amp / math.sqrt(1 + (w * nrn.tau_m) ** 2)
    assert np.ptp(u[300:]) / 2 == pytest.approx(expected, rel=0.05)
