"""One's own map, as a new user meets it, by the README's commands: a ROS map made here gets a
scenario from `wavewarp init`, its points move to pixels, the run reaches every start and keeps
its network, which plans from a new pixel start in a tenth of the first run's time (each
process's CPU time, see `cli`), and so does the Python of docs/scenarios.md;
pixels off the image or not free are one-line errors; lengths are in the map's units in
summary.json and the figures; every key of summary.json is defined in docs/output-contract.md."""

import json
import re
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from docs_blocks import block, commands
from wavewarp.cli import main
from wavewarp.model.params import NavigateParameters
from wavewarp.world.map_generators import office
from wavewarp.world.maps import write_movingai, write_ros
from wavewarp.world.scenario import ScenarioError, load_scenario

from contract_helpers import undefined_keys

ROOT = Path(__file__).parent.parent
RING = ["@@@@@@@@", "@......@", "@.@@@@.@", "@.@..@.@", "@......@", "@@@@@@@@"]
CORRIDOR_START = (100, 64)
"""A pixel in the office's corridor, far from both rooms' far corners: the replan's new start."""


def cli(*args, cwd: Path = ROOT):
    """The command in a fresh process, as a user runs it; (result, seconds). The seconds are the
    process's CPU time, user and system: its wall time on an idle core (the kernels run on one
    CPU thread), which the load of a shared machine does not blur as it blurs the wall clock."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run([sys.executable, "-m", "wavewarp", *args], capture_output=True, text=True, cwd=cwd,
                       timeout=900)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def office_map(folder: Path) -> Path:
    free, unknown = office()
    write_ros(folder / "office.yaml", free, 0.05, (-1.0, -0.5), unknown)
    return folder / "office.yaml"


def in_pixels(text: str, starts: list[tuple[int, int]] = ()) -> str:
    """The template with each point given by its commented pixel instead of its position, and
    more starts at `starts`."""
    text = re.sub(r"^position = .*\n", "", text, flags=re.M)
    text = re.sub(r"^# (pixel = \[\d+, \d+\]).*$", r"\1", text, flags=re.M)
    return text + "".join(f"\n[[starts]]\npixel = [{c}, {r}]\n" for c, r in starts)


@pytest.fixture(scope="module")
def office_run(tmp_path_factory):
    """The README's commands (the block `own-map`) in a folder that holds the office map: init;
    the points moved to their pixels and a start added, as the README asks of the user; check;
    run. They write office.toml and runs/office there."""
    folder = tmp_path_factory.mktemp("office")
    office_map(folder)
    init, check, run = commands(block("own-map"))
    assert init[:2] == ["init", "--map"] and check[0] == "check" and run[0] == "run"
    r, _ = cli(*init, cwd=folder)
    assert r.returncode == 0, r.stderr
    template = (folder / "office.toml").read_text()
    # the template's own density, 3951 cells: the map as a user runs it (about a minute of
    # CPU); fewer cells explore faster than the replan's fixed costs shrink, and the ratio holds
    # less clearly (3000 cells: 0.10 of 24 s)
    (folder / "office.toml").write_text(in_pixels(template, [(20, 64)]))
    checked, _ = cli(*check, cwd=folder)
    assert checked.returncode == 0, checked.stderr
    ran, run_s = cli(*run, cwd=folder)
    out = folder / "runs" / "office"
    return dict(folder=folder, template=template, run=ran, run_s=run_s, out=out,
                summary=json.loads((out / "summary.json").read_text()) if ran.returncode == 0 else None)


def test_a_template_moved_to_pixels_reaches_every_start_and_replans_fast(office_run):
    folder, out, summary = office_run["folder"], office_run["out"], office_run["summary"]
    template = office_run["template"]
    assert template.count("\nposition = [") == 2 and "metres" in template and 'map = "office.yaml"' in template
    assert office_run["run"].returncode == 0, office_run["run"].stderr
    assert [t["outcome"] for t in summary["trials"]] == ["reached", "reached"]
    assert summary["network"] == "network.npz" and (out / "network.npz").is_file()
    # the README's next command (`own-map-again`): a new pixel start on the kept network, in a fresh
    # process, in a copy of the folder (the other tests read the first office.toml)
    again_folder = folder.parent / f"{folder.name}-again"
    shutil.copytree(folder, again_folder, ignore=shutil.ignore_patterns("*.rrd"))
    moved = re.sub(r"\[\[starts\]\]\npixel = .*\n", "", (folder / "office.toml").read_text())
    col, row = CORRIDOR_START
    (again_folder / "office.toml").write_text(moved + f"\n[[starts]]\npixel = [{col}, {row}]\n")
    [again_command] = commands(block("own-map-again"))
    r, replan_s = cli(*again_command, cwd=again_folder)
    assert r.returncode == 0, r.stderr
    again = json.loads((again_folder / "runs" / "office-2" / "summary.json").read_text())
    assert [t["outcome"] for t in again["trials"]] == ["reached"] and "explore" not in again["phase_seconds"]
    # the work of each run, from its own phase clock: a fresh process's fixed start (imports, Warp's
    # kernel cache), the same for both, would swamp the replan's second of work on a loaded machine
    first_s, planning_s = sum(summary["phase_seconds"].values()), sum(again["phase_seconds"].values())
    assert planning_s <= 0.1 * first_s, (planning_s, first_s, replan_s, office_run["run_s"])


def test_check_prints_both_forms_and_the_cells_the_run_places(office_run, capsys):
    assert main(["check", str(office_run["folder"] / "office.toml")]) == 0
    printed = capsys.readouterr().out
    assert f"{office_run['summary']['cell_count']} place cells" in printed
    start = office_run["summary"]["trials"][1]["start"]
    assert f"start 1: position [{start[0]:.6g}, {start[1]:.6g}] m = pixel [20, 64]" in printed


def test_the_python_api_replans_on_the_network_of_a_run(office_run, monkeypatch):
    """docs/scenarios.md's example (`own-map-api`), in the folder of the README's run."""
    monkeypatch.chdir(office_run["folder"])
    scope: dict = {}
    exec(compile(block("own-map-api"), "docs/scenarios.md", "exec"), scope)
    assert scope["net"].scenario.arena.units == "m"
    assert scope["plan"].outcomes == ["reached"]


def test_a_ros_run_is_in_metres_in_its_summary_and_figures(office_run, monkeypatch, tmp_path):
    import wavewarp.outputs.figures as figures
    from wavewarp.outputs.run_dir import arena_from_summary

    summary = office_run["summary"]
    assert summary["arena"]["units"] == "m" and summary["environments"][0]["arena"]["units"] == "m"
    labels = []
    keep = figures.save

    def save(fig, path):
        labels.extend(label for ax in fig.axes for label in (ax.get_xlabel(), ax.get_ylabel()) if label)
        keep(fig, path)

    monkeypatch.setattr(figures, "save", save)
    written = figures.render_run(arena_from_summary(summary), office_run["out"], tmp_path)
    assert len(written) >= 5 and labels
    assert {"x (m)", "y (m)"} <= set(labels) and all(label in ("x (m)", "y (m)") for label in labels
                                                       if label[:2] in ("x ", "y ")), labels


def test_every_key_of_the_summary_is_defined_in_the_docs(office_run):
    missing = undefined_keys(office_run["summary"])
    assert not missing, missing
    wave = office_run["summary"]["wave"]
    assert wave["never_reached"] == round((1 - wave["fired_fraction"]) * office_run["summary"]["cell_count"])
    assert wave["unlabelled_cells"] == wave["never_reached"] + wave["fired_without_basin"]


# ---- pixels: errors ----------------------------------------------------------------------------
def pixel_scenario(folder: Path, target: str, start: str = "pixel = [100, 64]", extra: str = "") -> Path:
    office_map(folder)
    p = folder / "s.toml"
    p.write_text(f'name = "o"\nseed = 1\n[arena]\nmap = "office.yaml"\n{extra}\n[[targets]]\n{target}\n'
                 f"[[starts]]\n{start}\n")
    return p


@pytest.mark.parametrize("target, words", [
    ("pixel = [130, 20]", ["targets[0].pixel", "[130, 20]", "outside the 120 x 80 image", "world [5.525, 2.475] m",
                           "map row 20, column 130: off the map"]),
    ("pixel = [60, 20]", ["targets[0].pixel", "[60, 20]", "not in free space", "world [2.025, 2.475] m",
                          "map row 20, column 60: blocked"]),
    ("pixel = [1, 1]", ["targets[0].pixel", "[1, 1]", "world [-0.925, 3.425] m", "map row 1, column 1: unknown"]),
    ("position = [-0.925, 3.425]", ["targets[0].position", "not in free space", "map row 1, column 1: unknown"]),
    ("position = [10.0, 1.0]", ["targets[0].position", "[10.0, 1.0] is outside the arena: off the 120 x 80 map "
                                "(x -1 to 5, y -0.5 to 3.5)"]),
    ("pixel = [20, -1]", ["targets[0].pixel", "[20, -1]", "outside the 120 x 80 image", "off the map"]),
    ("pixel = [20.5, 10]", ["targets[0].pixel", "two whole numbers"]),
    ("pixel = [45, 16]\nposition = [1.275, 2.675]", ["targets[0]", "give position or pixel, not both"]),
])
def test_a_bad_pixel_is_one_line_exit_2(tmp_path, capsys, target, words):
    path = pixel_scenario(tmp_path, target)
    assert main(["check", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), lines


def test_pixels_and_positions_name_the_same_point(tmp_path):
    by_pixel = load_scenario(pixel_scenario(tmp_path, "pixel = [45, 16]"))
    assert np.allclose(by_pixel.targets[0].position, [-1.0 + 45.5 * 0.05, -0.5 + (80 - 16.5) * 0.05])
    assert by_pixel.arena.pixel_of(by_pixel.targets[0].position) == (45, 16)
    by_position = load_scenario(pixel_scenario(tmp_path, "position = [1.275, 2.675]"))
    assert np.allclose(by_position.targets[0].position, by_pixel.targets[0].position)


def test_a_pixel_needs_a_map(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('name = "p"\nseed = 1\n[arena]\nfree = [[[0, 0], [1, 0], [1, 1], [0, 1]]]\n'
                 "[[targets]]\npixel = [1, 1]\n[[starts]]\nposition = [0.5, 0.5]\n")
    with pytest.raises(ScenarioError, match=r"targets\[0\]\.pixel: a pixel needs an \[arena\] map"):
        load_scenario(p)


def test_init_keeps_an_existing_scenario_and_refuses_a_bad_map(tmp_path, capsys):
    yaml = office_map(tmp_path)
    out = tmp_path / "office.toml"
    out.write_text("mine")
    assert main(["init", "--map", str(yaml), "--out", str(out)]) == 2
    assert out.read_text() == "mine" and "--force" in capsys.readouterr().err
    assert main(["init", "--map", str(tmp_path / "nowhere.yaml"), "--out", str(tmp_path / "n.toml")]) == 2
    assert "no such map file" in capsys.readouterr().err and not (tmp_path / "n.toml").exists()


# ---- Moving AI: cells as the unit; the network can be left out ---------------------------------
@pytest.fixture
def ring(tmp_path) -> Path:
    write_movingai(tmp_path / "ring.map", np.array([[c == "." for c in row] for row in RING]))
    return tmp_path / "ring.map"


def test_a_moving_ai_run_is_in_map_cells_and_can_leave_its_network_out(ring, tmp_path, capsys):
    out = tmp_path / "ring.toml"
    assert main(["init", "--map", str(ring), "--out", str(out)]) == 0
    assert "map cells" in out.read_text()
    out.write_text(out.read_text() + '\n[cells]\ncell_count = 300\n[explore]\nconnectivity = "knn"\n')
    sc = load_scenario(out)
    assert all(sc.arena.contains(np.array([sc.targets[0].position, sc.starts[0]])))
    assert main(["run", str(out), "--out", str(tmp_path / "run"), "--quiet", "--no-record",
                 "--record", "network=false"]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["arena"]["units"] == "cells" and summary["network"] is None
    assert not (tmp_path / "run" / "network.npz").exists()
    # a run into its own folder plans on the network it wrote there
    assert main(["run", str(out), "--out", str(tmp_path / "run"), "--quiet", "--no-record"]) == 0
    assert main(["run", str(out), "--network", str(tmp_path / "run" / "network.npz"), "--out",
                 str(tmp_path / "run"), "--quiet", "--no-record"]) == 0
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["network"] == "network.npz"


def test_goal_distance_in_arena_units_wins_over_goal_radius(tmp_path):
    assert NavigateParameters().goal_reach(0.1) == pytest.approx(0.3)
    assert NavigateParameters(goal_distance=0.2).goal_reach(0.1) == 0.2
    path = pixel_scenario(tmp_path, "pixel = [45, 16]", extra="")
    path.write_text(path.read_text() + "[navigate]\ngoal_distance = -0.2\n")
    with pytest.raises(ScenarioError, match=r"navigate\.goal_distance: must not be negative"):
        load_scenario(path)


def test_unknown_pixels_round_trip_through_the_network_file(tmp_path):
    """A ROS map's pixels of unknown occupancy travel in network.npz: a loaded network still
    tells them from occupied ones, in its grid and in its messages."""
    import wavewarp

    path = pixel_scenario(tmp_path, "pixel = [45, 16]", extra='[cells]\ncell_count = 400\n[explore]\n'
                                                                'connectivity = "knn"\n')
    sc = load_scenario(path)
    unknown = sc.arena.grid.unknown
    assert unknown is not None and unknown.any() and (~sc.arena.grid.free & ~unknown).any()  # guard: both kinds
    wavewarp.build(sc).save(tmp_path / "net.npz")
    with np.load(tmp_path / "net.npz") as z:
        np.testing.assert_array_equal(z["map_unknown"], unknown)
    loaded = wavewarp.load(tmp_path / "net.npz")
    grid = loaded.scenario.arena.grid
    np.testing.assert_array_equal(grid.unknown, unknown)
    np.testing.assert_array_equal(grid.free, sc.arena.grid.free)
    assert grid.state(1, 1) == "unknown" and grid.state(20, 60) == "blocked"
    with pytest.raises(ValueError, match="map row 1, column 1: unknown"):
        loaded.plan(starts=[sc.arena.pixel_position(1, 1)])
