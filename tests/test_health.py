"""The wave's health (wavewarp/phases/health.py): a clean front says nothing, a swept sheet, a dead
front and extra sources each say so in one line. First on fronts built here with a known
answer, then on real waves: a network of two environments run on one environment's parameters
sweeps, a synaptic gain too low dies, and the built-in scenarios stay healthy."""

import dataclasses
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from wavewarp.model.params import ModelParameters
from wavewarp.phases.front import front_diagnostics
from wavewarp.phases.health import SWEEP_SPEED, wave_health
from wavewarp.phases.wave import WaveResult
from wavewarp.planner import Planner
from wavewarp.world.arena import Arena
from wavewarp.world.scenario import builtin_names, load_scenario, parse_scenario

from test_environment_scenario import TWO

H = 1.0 / 40
ROOM = Arena.from_lists([[[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]]])
TARGET = np.array([0.05, 0.25])


class Sheet:
    """A grid of cells in ROOM whose first spikes arrive from TARGET at `speed` spacings per ms."""

    def __init__(self, speed=0.5):
        x, y = np.meshgrid(np.arange(H / 2, 1.0, H), np.arange(H / 2, 0.5, H))
        self.positions = np.column_stack([x.ravel(), y.ravel()])
        self.distance = np.linalg.norm(self.positions - TARGET, axis=1)
        self.sources = np.flatnonzero(self.distance <= 2.5 * H)
        self.first = np.round((0.2 + np.where(np.isin(np.arange(len(self.positions)), self.sources), 0.0,
                                              self.distance / (speed * H))) / 0.2) * 0.2
        self.total = np.ones(len(self.positions), np.int32)
        self.speed = speed * H

    def problems(self, environments=1):
        fired = np.isfinite(self.first)
        cells = np.flatnonzero(fired).repeat(self.total[fired])
        ms = self.first[cells] + 5.0 * (np.arange(len(cells)) - np.searchsorted(cells, cells))  # repeats 5 ms apart
        order = np.argsort(ms, kind="stable")
        front = front_diagnostics(spike_cell=cells[order], spike_ms=ms[order], positions=self.positions, spacing=H,
                                  arena=ROOM, targets=TARGET[None], start_ms=np.zeros(1), exciter_ms=2.0,
                                  sources=[self.sources], speed=self.speed)
        wave = WaveResult(first_spike_ms=self.first, spike_total=self.total, weights_before=None,
                          weights_after=None, adaptation=np.zeros(len(self.first)),
                          duration_ms=float(np.nanmax(self.first)), source_cells=[self.sources],
                          start_ms=np.zeros(1), exciter_ms=2.0)
        return wave_health(wave, front, H, environments)


def kinds(problems):
    return [p.kind for p in problems]


def test_a_clean_front_says_nothing():
    assert Sheet().problems() == ()
    assert Sheet(speed=1.0).problems() == ()  # a fast front is still a front


def test_a_front_far_faster_than_the_geodesic_allows_swept_the_sheet():
    sheet = Sheet(speed=4 * SWEEP_SPEED)
    problems = sheet.problems()
    assert kinds(problems) == ["swept"]
    line = problems[0].line("box")
    assert line.startswith("box: the front swept the sheet: ") and "spacings per ms" in line
    assert "\n" not in line and "read docs/getting-started.md, 'Wave health'" in line


def test_most_cells_firing_twice_swept_the_sheet():
    sheet = Sheet()
    sheet.total[: len(sheet.total) * 2 // 3] = 2
    (problem,) = sheet.problems(environments=2)
    assert problem.kind == "swept" and "fired more than once" in problem.seen
    assert problem.read == "docs/environments.md, 'Several environments'"
    assert "environment 'A'" in problem.line("two", "A")


def test_cells_the_front_could_reach_but_never_did_mean_it_died():
    sheet = Sheet()
    dead = sheet.distance > 0.4
    sheet.first[dead], sheet.total[dead] = np.nan, 0
    (problem,) = sheet.problems()
    assert problem.kind == "died"
    assert f"{dead.sum()} of the {len(dead)} cells" in problem.seen


def test_a_cluster_ahead_of_the_front_is_an_extra_source():
    sheet = Sheet()
    ahead = np.flatnonzero(np.linalg.norm(sheet.positions - [0.8, 0.25], axis=1) < 1.5 * H)
    sheet.first[ahead] = 10.0 + 0.2 * np.arange(len(ahead))
    assert kinds(sheet.problems()) == ["extra_sources"]


def built_problems():
    """One front of each kind a problem names, built here: (kind, its problems)."""
    fast = Sheet(speed=4 * SWEEP_SPEED)
    dying = Sheet()
    dead = dying.distance > 0.4
    dying.first[dead], dying.total[dead] = np.nan, 0
    early = Sheet()
    ahead = np.flatnonzero(np.linalg.norm(early.positions - [0.8, 0.25], axis=1) < 1.5 * H)
    early.first[ahead] = 10.0 + 0.2 * np.arange(len(ahead))
    return [("swept", fast.problems()), ("died", dying.problems()), ("extra_sources", early.problems()),
            ("swept", fast.problems(environments=2))]


def assert_one_line(line: str, scenario: str, read: str):
    """The shape every health message has: one line, the scenario first, numbers, where to read."""
    assert "\n" not in line and line.startswith(f"{scenario}") and re.search(r"\d", line), line
    assert line.endswith(f"read {read}"), line


def test_each_place_a_message_points_to_is_a_section_of_its_page():
    from pathlib import Path

    from wavewarp.phases.health import ENVIRONMENTS_SECTION, HEALTH_SECTION

    root = Path(__file__).resolve().parents[1]
    for where in (HEALTH_SECTION, ENVIRONMENTS_SECTION):
        page, heading = where.split(", ", 1)
        assert re.search(rf"^#+ {re.escape(heading.strip(chr(39)))}$", (root / page).read_text(), re.M), where


@pytest.mark.parametrize("case", range(4))
def test_each_message_is_one_line_with_the_scenario_the_numbers_and_where_to_read(case):
    kind, problems = built_problems()[case]
    (problem,) = problems
    assert problem.kind == kind
    assert_one_line(problem.line("box"), "box: ", problem.read)
    assert_one_line(problem.line("box", "A"), "box, environment 'A': ", problem.read)
    assert problem.as_dict("box", "A")["message"] == problem.line("box", "A")


def explored(scenario, **groups):
    planner = Planner(dataclasses.replace(scenario, params=scenario.params.replace(**groups)))
    planner.explore()
    return planner


def test_two_environments_on_one_environments_parameters_sweep_the_sheet():
    """The issue's case: with the single-environment defaults the other environment's synapses
    drive the front into a sweep of the whole sheet."""
    sc = parse_scenario(TWO)
    single = dataclasses.replace(sc, params=ModelParameters().replace(cells={"cell_count": 1200}))
    planner = Planner(single)
    planner.explore()
    planner.wave()
    assert "swept" in kinds(planner.health), [p.seen for p in planner.health]
    swept = next(p for p in planner.health if p.kind == "swept")
    env = planner.environment.name
    assert_one_line(swept.line(sc.name, env), f"{sc.name}, environment '{env}': the front swept the sheet: ",
                    "docs/environments.md, 'Several environments'")


def test_a_synaptic_gain_too_low_lets_the_front_die():
    planner = explored(load_scenario("t-maze"), cells={"cell_count": 800})
    planner.wave()
    assert planner.health == (), [p.seen for p in planner.health]  # guard: healthy at the scenario's gain
    base = planner.params
    planner.set_parameters(base.replace(wave={"synaptic_gain": 0.3}))
    planner.wave()
    assert kinds(planner.health) == ["died"], [p.seen for p in planner.health]


def test_a_run_that_reaches_nothing_says_which_problems_held(tmp_path):
    """Exit status 3: one line per problem on stderr, the same in summary.json's wave.health."""
    text = load_scenario("t-maze").text + "\n[cells]\ncell_count = 600\n[wave]\nsynaptic_gain = 0.3\n"
    path = tmp_path / "weak.toml"
    path.write_text(text)
    run = subprocess.run([sys.executable, "-m", "wavewarp", "run", str(path), "--out", str(tmp_path / "run"),
                          "--no-record", "--quiet"], capture_output=True, text=True)
    assert run.returncode == 3, run.stderr
    lines = [line for line in run.stderr.splitlines() if line.startswith("wavewarp: t-maze: ")]
    assert len(lines) == 1 and "the front died" in lines[0] and "read docs/getting-started.md, 'Wave health'" in lines[0]
    health = json.loads((tmp_path / "run" / "summary.json").read_text())["wave"]["health"]
    assert not health["healthy"] and [p["kind"] for p in health["problems"]] == ["died"]
    assert health["problems"][0]["message"] in lines[0]


SEEDS = (0, 1, 2)
"""Offsets from each scenario's own seed."""


@pytest.mark.long
@pytest.mark.parametrize("name", builtin_names())
def test_no_built_in_scenario_has_a_problem_at_its_seed_or_two_others(name):
    """Exploration and the wave with noise as the scenario has it (the check follows the wave;
    the trials are not run)."""
    sc = load_scenario(name)
    for offset in SEEDS:
        planner = Planner(dataclasses.replace(sc, seed=sc.seed + offset))
        planner.explore()
        for k in range(len(sc.environments)):
            planner.use_environment(k)
            planner.wave()
            assert planner.health == (), (name, sc.seed + offset, [p.seen for p in planner.health])


def test_a_run_that_reaches_nothing_with_healthy_waves_says_so(capsys):
    from types import SimpleNamespace

    from wavewarp.cli import report_health

    healthy = SimpleNamespace(scenario=SimpleNamespace(name="box"), health_problems=lambda: [])
    report_health(healthy, reached=1)
    assert capsys.readouterr().err == ""  # a healthy wave says nothing
    report_health(healthy, reached=0)
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("wavewarp: box: no trial reached a target, though every wave was healthy")
    assert "read docs/getting-started.md, 'Wave health'" in line
