"""A run of several environments through the CLI: the outputs keep every single-environment key
and add each environment's, the recording has a layout per environment, `wavewarp figures` draws
Fig. 7 and Fig. 8, and the capacity experiment writes its table and figure."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wavewarp.cli import main

DATA = Path(__file__).parent / "data"
CHECK_RUN = Path(__file__).parents[2] / "shared" / "tools" / "check_run.py"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("envs")
    scenario = tmp / "two-rooms.toml"
    scenario.write_text((DATA / "two-rooms-envs.toml").read_text() + "[cells]\ncell_count = 400\n")
    out = tmp / "run"
    assert main(["run", str(scenario), "--out", str(out), "--quiet"]) in (0, 3)
    return out


def test_summary_has_every_environment_and_each_trial_names_its_own(run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    assert [e["name"] for e in s["environments"]] == ["A", "B"]
    assert [t["environment"] for t in s["trials"]] == ["A", "B", "B"]
    assert len(s["starts"]) == len(s["trials"]) == 3
    for e in s["environments"]:
        assert set(e["svf_coherence"]) == {"A", "B"} and isinstance(e["crosstalk_spikes"], int)
    for key in ("arena", "targets", "wave", "cell_spacing", "exploration"):  # the first environment's, as before
        assert key in s
    assert s["arena"] == s["environments"][0]["arena"]
    defaults = s["parameters"]["defaults"]  # the several-environment defaults the file left in place
    assert defaults["name"] == "several-environments" and defaults["environments"] == 2
    assert defaults["fields"]["synapse.active_fraction"] == s["parameters"]["synapse"]["active_fraction"]
    assert "cells.cell_count" not in defaults["fields"]
    health = s["wave"]["health"]
    assert set(health) == {"healthy", "problems"} and health["healthy"] == (health["problems"] == [])


def test_svf_npz_keeps_its_keys_and_adds_each_environments(run_dir):
    with np.load(run_dir / "svf.npz") as z:
        for key in ("positions", "vectors", "vectors_weights", "first_spike_ms", "basin"):
            assert key in z.files
        np.testing.assert_array_equal(z["positions"], z["positions_env_A"])
        np.testing.assert_array_equal(z["vectors"], z["vectors_env_A"])
        assert z["positions_env_B"].shape == z["vectors_env_B"].shape == (400, 2)
        assert not np.allclose(z["positions_env_A"], z["positions_env_B"])
        assert z["wave_B_first_spike_ms"].shape == (400,) and z["wave_B_vectors_env_A"].shape == (400, 2)


@pytest.mark.skipif(not CHECK_RUN.is_file(), reason="shared/tools/check_run.py is not beside the checkout")
def test_the_run_keeps_the_output_contract(run_dir):
    proc = subprocess.run([sys.executable, str(CHECK_RUN), str(run_dir)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout


def test_the_recording_has_a_layout_per_environment(run_dir):
    from rerun.chunk import RrdReader

    entities = {chunk.entity_path for chunk in RrdReader(str(run_dir / "recording.rrd")).stream().collect().stream()}
    for name in ("A", "B"):
        for part in ("outline", "cells", "targets", "starts", "spikes", "svf", "first_spike"):
            assert f"/{name}/{part}" in entities, (name, part)
    assert "/A/trajectories/0" in entities and "/B/trajectories/1" in entities
    assert "/A/trajectories/1" not in entities  # a trial is drawn in its own environment


def test_figures_draw_fig7_and_fig8(run_dir, tmp_path):
    assert main(["figures", "--run", str(run_dir), "--out", str(tmp_path), "--quiet"]) == 0
    for name in ("fig7.png", "fig8.png", "svf.png", "trajectories.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name


def test_the_capacity_experiment_writes_a_table_and_a_figure(tmp_path):
    assert main(["experiment", "capacity", "--cells", "400", "--environments", "1..2", "--knn", "--out",
                 str(tmp_path), "--quiet"]) == 0
    result = json.loads((tmp_path / "capacity.json").read_text())
    assert [(r["cells"], r["environments"]) for r in result["rows"]] == [(400, 1), (400, 2)]
    # one environment gets one environment's defaults (m = 30), two the several-environment ones
    assert [r["synapse_slots"] for r in result["rows"]] == [30, 128]
    assert [r["defaults"] for r in result["rows"]] == ["single-environment", "several-environments"]
    for r in result["rows"]:
        assert 0.0 <= r["success"] <= 1.0 and len(r["per_environment"]) == r["environments"]
    assert set(result["capacity"]) == {"400"}
    assert (tmp_path / "capacity.png").stat().st_size > 10_000


def test_capacity_rejects_bad_counts(tmp_path):
    assert main(["experiment", "capacity", "--environments", "0..2", "--out", str(tmp_path), "--quiet"]) == 2


def test_capacity_reports_k_against_n_up_to_16000_cells_on_the_defaults_for_each():
    import argparse
    from types import SimpleNamespace

    from wavewarp.experiments import capacity
    from wavewarp.model.params import INHIBITION_CELL_EXPONENT, derived_defaults
    from wavewarp.world.scenario import load_scenario

    p = argparse.ArgumentParser()
    capacity.add_arguments(p)
    args = p.parse_args([])
    capacity.check_arguments(args)
    assert args.cell_values == [2000, 4000, 8000, 16000] and args.environment_values == [1, 2, 3, 4]
    base = load_scenario(capacity.DEFAULT_SCENARIO)
    big = capacity.scenario_of(SimpleNamespace(scenario=base, seed=base.seed), 16000, 2, knn=False)
    assert big.params.cells.cell_count == 16000 and len(big.environments) == 2
    assert big.defaults.name == "several-environments"
    small = derived_defaults(big.params.replace(cells={"cell_count": 2000}), 2)["wave"]["inhibition_gain"]
    assert big.params.wave.inhibition_gain == pytest.approx(small * 8 ** -INHIBITION_CELL_EXPONENT)
