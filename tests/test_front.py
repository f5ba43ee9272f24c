"""Front diagnostics (wavewarp/phases/front.py): extra sources and extinct cells, on spike sets built
here with a known answer, then on real T-maze waves without and with strong noise."""

import numpy as np
import pytest

from wavewarp.world.arena import Arena
from wavewarp.phases.basins import front_speed
from wavewarp.world.cells import PlaceCells, place_cells
from wavewarp.phases.explore import knn_connectivity
from wavewarp.phases.front import CLEARANCE, front_diagnostics, wave_front
from wavewarp.world.scenario import load_scenario
from wavewarp.model.sheet import Sheet
from wavewarp.phases.wave import run_wave

from sheet_helpers import SpikeRecorder

H = 1.0 / 60
"""Grid spacing of the synthetic sheets."""
SPEED = 0.5 * H
"""Synthetic front speed, arena units per ms (about the model's 0.5 spacings per ms)."""
DT = 0.2


def rect(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def grid(arena: Arena) -> np.ndarray:
    x0, y0, x1, y1 = arena.bounds
    xs, ys = np.arange(x0 + H / 2, x1, H), np.arange(y0 + H / 2, y1, H)
    pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return pts[arena.contains(pts)]


ROOM = Arena.from_lists([rect(0.0, 0.0, 1.0, 0.5)])
TARGET = np.array([0.05, 0.25])


class Front:
    """A clean front over a grid: each cell fires once, at start + DT + distance / SPEED (rounded
    to whole steps); the exciter cells (within 2.5 spacings) fire in the first step."""

    def __init__(self, arena=ROOM, target=TARGET, start_ms=0.0, pre=None):
        self.arena, self.target, self.start_ms, self.pre = arena, np.asarray(target, float), start_ms, pre
        self.positions = grid(arena)
        self.distance = np.linalg.norm(self.positions - self.target, axis=1)
        self.sources = np.flatnonzero(self.distance <= 2.5 * H)
        self.cells = np.arange(len(self.positions))
        self.ms = self.arrival(self.cells)

    def arrival(self, cells) -> np.ndarray:
        t = self.start_ms + DT + np.where(np.isin(cells, self.sources), 0.0, self.distance[cells] / SPEED)
        return np.round(t / DT) * DT

    def keep(self, mask) -> None:
        self.cells, self.ms = self.cells[mask], self.ms[mask]

    def plant(self, centre, t_ms, count, step=0.6 * H):
        """`count` spikes at the cells nearest to points `step` apart along x from `centre`,
        within one ms; returns those cells."""
        pts = np.asarray(centre, float) + np.outer(np.arange(count), [step, 0.0])
        cells = np.array([int(np.argmin(np.linalg.norm(self.positions - p, axis=1))) for p in pts])
        self.cells = np.concatenate([self.cells, cells])
        self.ms = np.concatenate([self.ms, t_ms + DT * (np.arange(count) % 5)])
        return cells

    def diagnose(self, speed=SPEED):
        order = np.argsort(self.ms, kind="stable")
        return front_diagnostics(spike_cell=self.cells[order], spike_ms=self.ms[order], positions=self.positions,
                                 spacing=H, arena=self.arena, targets=self.target[None],
                                 start_ms=np.array([self.start_ms]), exciter_ms=2.0, sources=[self.sources],
                                 speed=speed, pre=self.pre)


FAR = np.array([0.7, 0.25])
"""39 spacings from the target: the front comes at about 78 ms."""


def test_a_clean_front_has_no_extra_source_and_no_extinct_cell():
    front = Front()
    d = front.diagnose()
    assert d.extra_sources == 0 and d.extinct_cells == 0
    assert d.reachable.all() and len(front.ms) == len(front.positions)


def test_an_early_cluster_far_from_the_target_is_one_extra_source():
    front = Front()
    cells = front.plant(FAR, 10.0, 4)
    assert front.arrival(cells).min() > 10.0 + 0.8 + 2.0  # guard: every planted spike is early
    d = front.diagnose()
    assert d.extra_sources == 1
    assert d.source_spikes.tolist() == [4]
    assert d.source_ms[0] == pytest.approx(10.0)
    np.testing.assert_allclose(d.source_xy[0], front.positions[cells[0]])


def test_two_early_clusters_are_two_sources_and_spikes_too_far_apart_are_none():
    front = Front()
    front.plant(FAR, 10.0, 3)
    front.plant(FAR + [0.0, 0.15], 20.0, 3)  # 9 spacings away
    front.plant(FAR - [0.0, 0.15], 20.0, 3, step=2.5 * H)  # three spikes, but no two within 2 spacings
    assert front.diagnose().extra_sources == 2


def test_two_early_spikes_are_not_a_source():
    front = Front()
    front.plant(FAR, 10.0, 2)
    assert front.diagnose().extra_sources == 0


def test_a_cluster_after_the_front_is_not_a_source():
    front = Front()
    cells = front.plant(FAR, 0.0, 4)
    front.ms[-4:] = front.arrival(cells).max() + 10.0 + DT * np.arange(4)
    assert front.diagnose().extra_sources == 0


@pytest.mark.parametrize("spacings, expected", [(CLEARANCE - 1.5, 0), (CLEARANCE + 3.0, 1)])
def test_a_cluster_near_the_target_is_not_a_source(spacings, expected):
    """The target starts at 40 ms, so a cluster at 10 ms is before the front at either distance;
    only the one beyond CLEARANCE counts."""
    front = Front(start_ms=40.0)
    cells = front.plant(TARGET + [spacings * H, 0.0], 10.0, 3, step=0.4 * H)
    d = np.linalg.norm(front.positions[cells] - TARGET, axis=1) / H
    assert (d.max() < CLEARANCE) if expected == 0 else (d.min() > CLEARANCE)  # guard: the planted side
    assert front.diagnose().extra_sources == expected


def test_a_spurious_wave_that_meets_the_front_is_one_source():
    """A circular wave started at FAR at 20 ms: cells fire at whichever front comes first."""
    front = Front()
    extra = 20.0 + np.linalg.norm(front.positions - FAR, axis=1) / SPEED
    taken = extra + 2.0 < front.ms
    assert taken.sum() > 200  # guard: the spurious wave covers a large part of the room
    front.ms = np.where(taken, np.round(extra / DT) * DT, front.ms)
    d = front.diagnose()
    assert d.extra_sources == 1
    first = int(np.argmin(extra))  # the cell nearest FAR
    assert d.source_ms[0] == pytest.approx(front.ms[first])
    np.testing.assert_allclose(d.source_xy[0], front.positions[first])
    assert d.source_spikes[0] >= 50


def test_where_the_front_never_came_the_prediction_decides():
    """The front stops halfway (extinction); a cluster beyond counts only before the time the
    front would have come (distance / speed)."""
    front = Front()
    front.keep(front.positions[front.cells, 0] < 0.5)
    silent = int(np.sum(front.positions[:, 0] >= 0.5))
    late = Front()
    late.keep(late.positions[late.cells, 0] < 0.5)
    early_cells = front.plant(FAR, 10.0, 3)
    late_cells = late.plant(FAR, 0.0, 3)
    late.ms[-3:] = late.arrival(late_cells).max() + 10.0
    d, d_late = front.diagnose(), late.diagnose()
    assert d.extra_sources == 1 and d_late.extra_sources == 0
    assert d.extinct_cells == silent - len(set(early_cells.tolist()))
    assert d_late.extinct_cells == silent - len(set(late_cells.tolist()))


def test_without_a_speed_extra_sources_are_unknown():
    front = Front()
    front.plant(FAR, 10.0, 4)
    d = front.diagnose(speed=float("nan"))
    assert d.extra_sources is None and d.extinct_cells == 0


TWO_ROOMS = Arena.from_lists([rect(0.0, 0.0, 0.5, 0.5), rect(0.6, 0.0, 1.0, 0.5)])


def test_extinct_cells_are_the_silent_ones_a_front_could_reach():
    """Room two is not connected to the target: its silent cells are not extinct. A silent
    disc in room one is."""
    front = Front(arena=TWO_ROOMS)
    room_two = front.positions[:, 0] > 0.55
    hole = np.linalg.norm(front.positions - [0.3, 0.25], axis=1) < 4 * H
    front.keep(~room_two[front.cells] & ~hole[front.cells])
    d = front.diagnose()
    assert room_two.sum() > 100 and hole.sum() > 20  # guards
    assert d.extinct_cells == hole.sum()
    np.testing.assert_array_equal(d.extinct, hole)
    assert not d.reachable[room_two].any()


def test_cells_beyond_the_synapses_reach_are_not_extinct():
    """The same room with and without synapses into its right end: silent there, the cells are
    extinct only while synapses lead to them."""
    positions = grid(ROOM)
    pre = knn_connectivity(ROOM, PlaceCells(positions.astype(np.float32), H), 8).pre
    end = positions[:, 0] > 0.8
    cut = pre.copy()
    into_end = end[:, None] & (pre >= 0) & ~end[np.maximum(pre, 0)]
    cut[into_end] = -1
    assert into_end.sum() > 0  # guard: the cut removed synapses
    results = []
    for p in (pre, cut):
        front = Front(pre=p)
        front.keep(~end[front.cells])
        results.append(front.diagnose())
    assert results[0].extinct_cells == end.sum()
    assert results[1].extinct_cells == 0


# ---- real waves on the T-maze (knn synapses: no exploration) -----------------------------------

def tmaze_wave(noise_std: float | None):
    sc = load_scenario("t-maze")
    wave = {"noise": noise_std is not None, "max_duration": 400.0}
    params = sc.params.replace(wave=wave, neuron={"noise_std": noise_std or 0.0})
    cells = place_cells(sc.arena, params.cells, np.random.default_rng(sc.seed))
    sheet = Sheet(cells.positions, params, "cpu", sc.seed, cells.spacing)
    pre = knn_connectivity(sc.arena, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    sink = SpikeRecorder(sheet)
    res = run_wave(sheet, cells, sc.target_positions, params, keep_spikes=True)
    visible = sc.arena.visible_from(sc.target_positions[0], cells.positions)
    diag = wave_front(res, cells, sc.arena, sc.target_positions, front_speed(cells, res, 0, visible), pre)
    return sheet, sink, res, diag


def test_a_clean_t_maze_wave_has_no_extra_source_and_no_extinct_cell():
    sheet, sink, res, diag = tmaze_wave(None)
    assert sheet.stepper.lazy  # keeping the spikes left the wave lazy
    assert res.fired_fraction == 1.0
    assert diag.extra_sources == 0 and diag.extinct_cells == 0
    # the kept spikes are the wave's: the same first spikes and counts, and the sheet's own sink
    # heard them all too
    assert sheet.spike_sink is sink
    np.testing.assert_array_equal(np.bincount(res.spike_cell, minlength=len(res.spike_total)), res.spike_total)
    first = np.full(len(res.spike_total), np.nan)
    np.fmin.at(first, res.spike_cell, res.spike_ms)
    np.testing.assert_array_equal(first, res.first_spike_ms)
    assert len(sink.events()) == len(res.spike_cell)


def test_strong_noise_makes_extra_sources():
    _, _, res, diag = tmaze_wave(5.0)
    assert diag.extra_sources > 0
    assert (diag.source_ms > 0).all() and len(diag.source_xy) == diag.extra_sources


def test_a_planners_diagnostics_agree_with_a_fresh_search_in_every_environment():
    """The planner makes the diagnostics' raster graph once per arena and reuses it; each wave's
    diagnostics are still those of a search built from scratch for that wave's arena, also after
    switching environments and back."""
    import dataclasses
    from pathlib import Path

    from wavewarp.planner import Planner

    sc = load_scenario(Path(__file__).parent / "data" / "two-rooms-envs.toml")
    planner = Planner(dataclasses.replace(sc, params=sc.params.replace(explore={"connectivity": "knn"})))
    planner.explore()
    for name in [*sc.environment_names, sc.environment_names[0]]:
        planner.use_environment(name)
        res = planner.wave()
        active = planner.scenario
        fresh = wave_front(res, planner.cells, active.arena, active.target_positions, planner.wave_speed,
                           planner.exploration.inputs_in(planner.active))
        for field in ("extra_sources", "extinct", "reachable", "source_ms"):
            np.testing.assert_array_equal(getattr(planner.front, field), getattr(fresh, field), err_msg=name)
