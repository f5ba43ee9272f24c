"""The experiments of plans that go on working, end to end on a small room: `experiment
perturbation` (anti against pro under pushes), `experiment refresh` (forgetting against a timed
refresh) and `experiment rehearsal` (the rehearsed path against the moving agent's). Each writes
its JSON and figure; the numbers in them follow from what the model did."""

import json
from pathlib import Path

import pytest

from wavewarp.cli import main

TINY = Path(__file__).parent / "data" / "tiny.toml"


@pytest.fixture(scope="module")
def tiny_knn(tmp_path_factory) -> Path:
    """tests/data/tiny.toml (500 cells) with kNN synapses and noise off."""
    path = tmp_path_factory.mktemp("scenario") / "tiny-knn.toml"
    path.write_text(TINY.read_text() + '\n[explore]\nconnectivity = "knn"\n[wave]\nnoise = false\n'
                    "[navigate]\nnoise = false\n")
    return path


def experiment(name: str, scenario: Path, out: Path, *options: str) -> dict:
    assert main(["experiment", name, str(scenario), "--out", str(out), "--quiet", "--device", "cpu", *options]) == 0
    assert (out / f"{name}.png").stat().st_size > 10_000
    return json.loads((out / f"{name}.json").read_text())


def test_perturbation_pushes_each_sign_off_its_unperturbed_path(tiny_knn, tmp_path):
    result = experiment("perturbation", tiny_knn, tmp_path, "--amplitudes", "0,0.02", "--noise-levels", "0",
                        "--repeats", "1", "--push-every", "200", "--time-limit", "3000")
    rows = {(r["sign"], r["push_amplitude"]): r for r in result["rows"]}
    assert set(rows) == {(s, a) for s in ("anti", "pro") for a in (0.0, 0.02)}
    for sign in ("anti", "pro"):
        still, pushed = rows[sign, 0.0], rows[sign, 0.02]
        assert still["trials"] == pushed["trials"] == 1
        assert still["distance_from_unperturbed"] == 0.0  # no push, no noise: the unperturbed trial again
        assert pushed["distance_from_unperturbed"] > 0.5, sign  # in spacings
    (halving,) = result["halving"]
    assert halving["noise_std"] == 0.0 and halving["pro_unpushed_success"] == rows["pro", 0.0]["success"]
    if halving["push_amplitude"] is not None:
        assert halving["anti_success"] == rows["anti", halving["push_amplitude"]]["success"]


def test_perturbation_refuses_a_negative_amplitude(tiny_knn, tmp_path, capsys):
    assert main(["experiment", "perturbation", str(tiny_knn), "--out", str(tmp_path), "--quiet",
                 "--amplitudes", "0,-0.01"]) == 2
    assert "--amplitudes" in capsys.readouterr().err
    assert not (tmp_path / "perturbation.json").exists()


def test_refresh_keeps_a_field_that_decay_takes_away(tiny_knn, tmp_path):
    result = experiment("refresh", tiny_knn, tmp_path, "--decays", "0,-0.003", "--refresh-every", "200",
                        "--time-limit", "3000")
    rows = {(r["decay"], r["refresh_every_ms"]): r for r in result["rows"]}
    assert set(rows) == {(d, e) for d in (0.0, -0.003) for e in (0.0, 200.0)}
    kept = rows[0.0, 0.0]
    assert kept["success"] == 1.0 and kept["refresh_waves"] == 0
    assert kept["field_left_fraction"] == pytest.approx(1.0, abs=0.05)  # no decay: the field stays
    faded = rows[-0.003, 0.0]
    assert faded["field_left_fraction"] < 0.2  # ~0.4 nA fades in ~130 ms at 3e-3 nA/ms
    refreshed = rows[-0.003, 200.0]
    assert refreshed["refresh_waves"] >= 1 and refreshed["refresh_wave_ms"] > 0
    assert faded["success"] < refreshed["success"] == 1.0  # the refreshed field still leads there


def test_rehearsal_experiment_compares_the_three_runs(tiny_knn, tmp_path):
    result = experiment("rehearsal", tiny_knn, tmp_path)
    (row,) = result["rows"]
    assert row["move_outcome"] == "reached"
    assert row["rehearse_outcome"] == "reached" and row["rehearse_end_from_target"] <= 3.0 + 1e-6
    assert row["rehearse_time_ms"] < row["move_time_ms"]  # the clump outruns the agent
    assert row["rehearse_from_moving_median"] <= 2.0  # spacings: it rehearses the route the agent drives
    assert row["zeroed_outcome"] != "reached" and row["zeroed_net_towards"] < 3.0  # without the SVF
    assert len(result["paths"]["moving"]) == len(result["paths"]["rehearsed"]) == len(result["paths"]["zeroed"]) == 1
    assert result["all_reached"] and result["faster_than_moving"]
