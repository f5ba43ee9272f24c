"""wavewarp's wave against Brian2's, spike for spike, on the same cells, synapses, weights and
exciters (noise off, the bench's kNN synapses; Brian2's numpy runtime, the model of
benchmarks/baselines.py).

Compared: each cell's first-spike step and spike count, each synapse's weight change, the SVF
(Eq. 9) drawn from each side's weight change, and each cell's adaptation current at the end
(`wavewarp.phases.wave_agreement`). One difference is by design: wavewarp adds dw * i_j to the
target's summed current the moment a weight changes, where Brian2's way lets a changed weight act
from the synapse's next spike on. It changes no spike here, since every cell it touches has
already fired and is held below threshold by its adaptation, but it shows in the summed currents
and membranes at the end; Brian2 with `correct_current` does what wavewarp does, and then the two
agree to float precision. The mutation tests change one of wavewarp's parameters in a copy (the
STDP sign, the summation rule, tau_syn, the adaptation jump) and see the check fail.

Brian2 2.9 needs numpy < 2.4: constraints.txt pins numpy 2.3.5 and the test extra brings Brian2,
so the suite's environment runs it directly. Where this environment lacks Brian2 (or has a numpy
it cannot use), the test makes an environment of its own once, in the user's cache, with the
versions of constraints.txt; it skips only where that cannot be installed, and says why.
"""

from __future__ import annotations

import fcntl
import importlib.util
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from wavewarp.model.params import ModelParameters
from wavewarp.phases.explore import knn_connectivity
from wavewarp.phases.wave import WaveResult
from wavewarp.phases.wave_agreement import WaveRecord, agreement_failures, checked_wave, compare_waves, mutations
from wavewarp.world.cells import PlaceCells, place_cells
from wavewarp.world.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"tiny": str(ROOT / "tests" / "data" / "tiny.toml"), "t-maze": "t-maze"}


def _load_baselines():
    """benchmarks/baselines.py of this checkout (the baselines are not part of the package)."""
    spec = importlib.util.spec_from_file_location("wavewarp_baselines", ROOT / "benchmarks" / "baselines.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


baselines = _load_baselines()


def _usable_here() -> bool:
    if importlib.util.find_spec("brian2") is None:
        return False
    return tuple(int(x) for x in np.__version__.split(".")[:2]) < (2, 4)


@pytest.fixture(scope="module")
def brian2_python() -> str:
    """An interpreter with Brian2: this one, or one made once in the cache with constraints.txt's
    Brian2 and numpy."""
    if _usable_here():
        return sys.executable
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    env = cache / "wavewarp" / f"brian2-py{sys.version_info.major}{sys.version_info.minor}"
    python = env / "bin" / "python"
    env.parent.mkdir(parents=True, exist_ok=True)
    with open(env.parent / f"{env.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one maker at a time: the suite's workers, or two suites
        if not (env / "ready").exists():
            steps = [[sys.executable, "-m", "venv", "--clear", str(env)],
                     [str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", "brian2", "numpy",
                      "-c", str(ROOT / "constraints.txt")]]
            for cmd in steps:
                proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode != 0:
                    tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
                    pytest.skip(f"Brian2 cannot be installed here ({' '.join(cmd[:3])}...: {tail[0]})")
            (env / "ready").write_text("brian2 and numpy from constraints.txt\n")
    return str(python)


@dataclass
class Case:
    params: ModelParameters
    cells: PlaceCells
    pre: np.ndarray
    targets: np.ndarray
    seed: int
    wave: WaveResult
    wavewarp: WaveRecord
    brian2: dict[bool, WaveRecord]
    """Brian2's record without and with `correct_current`."""


@pytest.fixture(scope="module", params=list(SCENARIOS))
def case(request, brian2_python) -> Case:
    sc = load_scenario(SCENARIOS[request.param])
    params = sc.params.replace(wave={"noise": False})
    cells = place_cells(sc.arena, params.cells, np.random.default_rng(sc.seed))
    pre = knn_connectivity(sc.arena, cells, params.synapse.inputs_per_cell).pre
    res, rec = checked_wave(cells, pre, params, sc.target_positions, sc.seed)

    # one Brian2 process and network for the sheet: the wave as Brian2 runs it, then with the
    # current corrected, the correction's switch set between the runs (the bench's C++ waves share
    # their build so); the difference-by-design test below sees the switch work
    runs = baselines.brian2_waves(res, pre, res.weights_before, params, "numpy", runs=[(False, 1), (True, 1)],
                                  python=brian2_python)
    records = {corrected: record for corrected, (record, _) in zip((False, True), runs)}
    return Case(params, cells, pre, sc.target_positions, sc.seed, res, rec, records)


def test_the_wave_crossed_the_sheet_and_rewrote_the_weights(case):
    """Guards: the comparison covers a whole wave that changed most synapses."""
    assert case.wave.fired_fraction == 1.0
    valid = case.pre >= 0
    assert (np.abs(case.wavewarp.dw[valid]) > 1e-3).mean() > 0.5
    assert (np.abs(case.brian2[False].dw[valid]) > 1e-3).mean() > 0.5


def test_waves_agree_with_brian2(case):
    """The issue's targets against Brian2 as it runs the model: first spikes within a step for
    >= 99.5 % of cells, every cell once on both sides, dw correlation >= 0.999, SVF angle median
    <= 1 deg, and the adaptation at the end."""
    ag = compare_waves(case.wavewarp, case.brian2[False], case.cells.positions, case.pre)
    assert agreement_failures(ag) == []


def test_waves_agree_exactly_with_the_current_corrected(case):
    """With Brian2 adding dw * i_j to the current as wavewarp does: identical first-spike steps
    for >= 99.9 % of cells, and the end state to float precision."""
    ag = compare_waves(case.wavewarp, case.brian2[True], case.cells.positions, case.pre)
    assert agreement_failures(ag, exact=True) == []
    assert ag.syn_sum_max_relative_difference < 1e-4
    assert ag.membrane_max_difference_mv < 0.01


def test_the_difference_by_design_shows_in_the_currents_and_the_switch_removes_it(case):
    """Without the correction, Brian2's summed currents keep the weights the synapses had at
    their last spike: behind the front they differ by a large part of the largest current, and
    the membranes by tens of mV, yet no spike changes (the cells behind the front are adapted)."""
    plain = compare_waves(case.wavewarp, case.brian2[False], case.cells.positions, case.pre)
    corrected = compare_waves(case.wavewarp, case.brian2[True], case.cells.positions, case.pre)
    assert plain.syn_sum_max_relative_difference > 0.1
    assert plain.membrane_max_difference_mv > 1.0
    assert corrected.syn_sum_max_relative_difference < 1e-3 * plain.syn_sum_max_relative_difference
    np.testing.assert_array_equal(case.brian2[False].spike_count, case.brian2[True].spike_count)


@pytest.mark.parametrize("mutation", list(mutations(ModelParameters())))
def test_the_check_fails_when_wavewarp_changes(case, mutation):
    """A mutation test of the check: one of wavewarp's parameters changed in a copy, Brian2 left
    as it was; the check must then fail, with and without the correction."""
    mutated = mutations(case.params)[mutation]
    _, rec = checked_wave(case.cells, case.pre, mutated, case.targets, case.seed)
    for corrected in (False, True):
        ag = compare_waves(rec, case.brian2[corrected], case.cells.positions, case.pre)
        assert agreement_failures(ag, exact=corrected), (mutation, corrected, ag)
