"""Numerical guards: a blown-up simulation stops with a message naming the phase and step."""

import numpy as np
import pytest

from wavewarp.world.cells import PlaceCells
from wavewarp.model.device import init_warp
from wavewarp.errors import NumericalError
from wavewarp.model.sheet import Sheet
from wavewarp.model.params import ModelParameters
from wavewarp.phases.wave import run_wave


def chain_sheet(params: ModelParameters) -> tuple[Sheet, PlaceCells]:
    init_warp()
    n, m = 40, params.synapse.inputs_per_cell
    pos = np.stack([np.arange(n) * 0.01, np.zeros(n)], axis=1).astype(np.float32)
    cells = PlaceCells(pos, 0.01)
    pre = np.full((n, m), -1, np.int32)
    pre[1:, 0] = np.arange(n - 1)
    sheet = Sheet(pos, params, "cpu", 1, 0.01)
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return sheet, cells


def test_blow_up_names_phase_and_step():
    params = ModelParameters().replace(wave={"max_duration": 200.0, "exciter_current": 1e12})
    sheet, cells = chain_sheet(params)
    with pytest.raises(NumericalError) as e:
        run_wave(sheet, cells, np.array([[0.0, 0.0]]), params)
    text = str(e.value)
    assert "wave phase" in text and "step" in text and "dt too large" in text
    # the exciters blow up the first step of the wave, and the message names that step, not the
    # end of the block of steps the host ran
    assert "at step 0 (0.0 ms)" in text


def test_sane_parameters_pass_the_guard():
    params = ModelParameters().replace(wave={"max_duration": 200.0})
    sheet, cells = chain_sheet(params)
    res = run_wave(sheet, cells, np.array([[0.0, 0.0]]), params)
    assert np.isfinite(res.first_spike_ms).any()
