"""Noise (paper Fig. 5-6): the injected-spike noise model, the oscillation's effect on trial-to-
trial reliability, supralinear against linear summation under noise, and the explored weights
restored before every wave."""

import dataclasses
from argparse import Namespace

import numpy as np
import pytest

from sheet_helpers import SpikeRecorder, empty_synapses, make_params, make_sheet, quiet_phase
from wavewarp.experiments import noise as noise_experiment
from wavewarp.experiments import reliability
from wavewarp.experiments.common import Study, variability
from wavewarp.world.scenario import Target, load_scenario


def test_injected_spikes_fire_random_cells_at_the_configured_rate(device):
    """Fig. 5's model: each step a cell that is not refractory fires with probability rate * dt,
    independently of i_ns (here off) and of every other cell and step."""
    rate_hz, n_cells, n_steps = 50.0, 400, 600
    params = make_params(neuron={"noise_std": 0.0, "injected_spike_rate": rate_hz})
    sheet = make_sheet(n_cells, params, device, seed=3)
    empty_synapses(sheet)
    sheet.begin_phase(quiet_phase(noise=True))
    rec = SpikeRecorder(sheet)
    for _ in range(n_steps):
        sheet.step()
    sheet.drain()
    cells, steps = np.concatenate(rec.cells), np.concatenate(rec.steps)
    p = rate_hz * params.neuron.dt / 1000.0
    refractory = int(round(params.neuron.refractory / params.neuron.dt))
    # a renewal process: after each spike the cell waits `refractory` steps, then fires with p per step
    expected = n_cells * n_steps / (refractory + 1.0 / p)
    assert abs(len(cells) - expected) < 5 * np.sqrt(expected)
    for c in range(n_cells):
        gaps = np.diff(np.sort(steps[cells == c]))
        assert gaps.size == 0 or gaps.min() > refractory  # never while refractory
    per_cell = np.bincount(cells, minlength=n_cells)
    assert per_cell.std() < 3 * np.sqrt(expected / n_cells)  # no cell is favoured


def test_injected_spikes_are_off_without_phase_noise(device):
    params = make_params(neuron={"noise_std": 0.0, "injected_spike_rate": 500.0})
    sheet = make_sheet(50, params, device)
    empty_synapses(sheet)
    sheet.begin_phase(quiet_phase(noise=False))
    assert sum(sheet.step() for _ in range(200)) == 0


@pytest.fixture(scope="module")
def oscillation_study():
    return Study(load_scenario("oscillation"), quiet=True)


def test_oscillation_makes_the_wave_reproducible(oscillation_study):
    """Fig. 6: with the 400 Hz oscillation the population rate profiles of 4 noisy trials agree
    much better than without it."""
    args = Namespace(trials=4, bin_ms=0.5, amplitude=None)
    reliability.check_arguments(args)
    result = reliability.run(oscillation_study, args)
    v = result["variability"]
    assert v["oscillation_on"] < 0.8 * v["oscillation_off"], v
    assert all(f >= 0.95 for runs in result["fired_fraction"].values() for f in runs)
    assert result["health"]["oscillation_on"] == [[]] * args.trials  # a front, not a sheet firing at once


def test_variability_is_zero_for_identical_profiles_and_grows_with_jitter():
    rng = np.random.default_rng(0)
    base = rng.poisson(5.0, 200).astype(float)
    assert variability(np.stack([base] * 4)) == pytest.approx(0.0, abs=1e-12)
    noisy = np.stack([base + rng.normal(0, 3.0, 200) for _ in range(4)])
    assert 0.05 < variability(noisy) < 1.0


@pytest.fixture(scope="module")
def t_maze_study():
    return Study(load_scenario("t-maze"), quiet=True)


def test_supralinear_summation_starts_fewer_extra_sources_than_linear(t_maze_study):
    """At matched front speed (< 10 % apart) and the same noise, well above the default level,
    Eq. 3's supralinear summation lets fewer noise clusters start fronts than linear summation."""
    study = t_maze_study
    gain, supra_speed, linear_speed = noise_experiment.matched_linear_gain(study)
    assert abs(linear_speed - supra_speed) < 0.1 * supra_speed
    counts = {}
    for name, synapse in (("supralinear", {}), ("linear", {"summation": "linear", "a_syn": gain})):
        counts[name] = 0
        for key in (1, 2, 3):
            study.use(synapse=synapse, neuron={"noise_std": 2.3}, wave={"noise": True})
            study.wave(noise_key=key)
            counts[name] += study.planner.front.extra_sources
    study.use()
    assert counts["linear"] > 0  # the comparison is not vacuous
    assert counts["supralinear"] < counts["linear"], counts


def test_a_second_wave_gives_the_same_svf_as_a_first(t_maze_study):
    """Noise off: a wave after another one, from another target, starts from the explored
    weights, restored exactly, so its SVF is the one a first wave from its target leaves."""
    study = t_maze_study
    planner, scenario = study.planner, study.scenario
    study.use(wave={"noise": False})
    try:
        first = planner.wave().svf.copy()
        planner.scenario = dataclasses.replace(planner.scenario, targets=(Target(np.array([0.92, 0.9])),))
        other = planner.wave().svf.copy()
        planner.scenario = dataclasses.replace(planner.scenario, targets=scenario.targets)
        again = planner.wave().svf
    finally:
        planner.scenario = scenario
        study.use()
    assert not np.allclose(first, other)  # the waves differ, so the comparison can fail
    np.testing.assert_array_equal(again, first)
