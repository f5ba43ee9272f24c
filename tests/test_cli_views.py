"""What a user sees from the CLI: figures drawn from a run's own files, --version, templates."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import wavewarp
from wavewarp.outputs import figures
from wavewarp.cli import main
from wavewarp.outputs.run_dir import SCHEMA_VERSION
from wavewarp.world.scenario import load_scenario

TINY = Path(__file__).parent / "data" / "tiny.toml"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", str(TINY), "--out", str(out), "--no-record", "--quiet", "--figures"]) == 0
    return out


def test_summary_describes_its_run(tiny_run):
    s = json.loads((tiny_run / "summary.json").read_text())
    sc = load_scenario(TINY)
    assert s["schema_version"] == SCHEMA_VERSION
    assert s["arena"]["free"] == [p.tolist() for p in sc.arena.free]
    assert s["starts"] == [list(map(float, p)) for p in sc.starts]
    assert tomllib.loads(s["source_text"])["name"] == "tiny"
    v = s["versions"]
    assert v["wavewarp"] == wavewarp.__version__ and v["python"] and v["device_name"]
    assert {"warp-lang", "numpy", "scipy", "rerun-sdk", "matplotlib"} <= set(v)
    assert int(np.load(tiny_run / "svf.npz")["schema_version"]) == SCHEMA_VERSION


def test_run_with_figures_draws_them(tiny_run):
    assert sorted(p.name for p in (tiny_run / "figures").iterdir()) == sorted(
        f"{n}.png" for n in ("wavefront", "first_spike", "adaptation", "svf", "trajectories", "overview"))


def test_figures_of_a_run_draw_its_own_arena(tiny_run, tmp_path, monkeypatch):
    drawn = []
    real = figures.draw_arena

    def spy(ax, arena):
        real(ax, arena)
        drawn.append((arena, ax.get_xlim(), ax.get_ylim()))
    monkeypatch.setattr(figures, "draw_arena", spy)
    assert main(["figures", "--run", str(tiny_run), "--out", str(tmp_path), "--quiet", "--format", "svg"]) == 0
    geometry = json.loads((tiny_run / "summary.json").read_text())["arena"]
    corners = np.concatenate([np.asarray(p) for p in geometry["free"]])
    (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
    pad = 0.03 * max(x1 - x0, y1 - y0)
    assert drawn
    for arena, xlim, ylim in drawn:  # the outline drawn is the run's, framed by its own bounds
        assert [p.tolist() for p in arena.free] == geometry["free"]
        np.testing.assert_allclose(xlim, (x0 - pad, x1 + pad))
        np.testing.assert_allclose(ylim, (y0 - pad, y1 + pad))
    tmaze = load_scenario("t-maze").arena
    assert tmaze.bounds != (x0, y0, x1, y1)  # guard: the default arena would have been framed otherwise
    assert (tmp_path / "svf.svg").read_text().lstrip().startswith("<?xml")


def test_figures_refuse_a_scenario_that_does_not_match_the_run(tiny_run, tmp_path, capsys):
    assert main(["figures", "t-maze", "--run", str(tiny_run), "--out", str(tmp_path)]) == 2
    assert "does not match" in capsys.readouterr().err
    assert main(["figures", str(TINY), "--run", str(tiny_run), "--out", str(tmp_path), "--quiet"]) == 0


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"wavewarp {wavewarp.__version__}"


@pytest.mark.parametrize("name", ["t-maze", "rewards"])
def test_show_prints_a_template_that_check_accepts(name, tmp_path, capsys):
    assert main(["show", name]) == 0
    path = tmp_path / "copy.toml"
    path.write_text(capsys.readouterr().out)
    assert main(["check", str(path)]) == 0


def test_show_refuses_an_unknown_name(capsys):
    assert main(["show", "t-maz"]) == 2
    assert "t-maze" in capsys.readouterr().err
