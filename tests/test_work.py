"""The work counters (kernels/work.py) against counts made independently in numpy from the spike
log and the synapse table, step by step: cells integrated, synapses visited, atomics, spikes.

A wave on a small kNN sheet with noise off, dense and lazy. What each step must have touched
follows from the spikes alone: the outgoing synapses of the step's spikes, the m input slots of
each spike (plastic), the outgoing synapses of the spikes whose input expires now; in the lazy
path the active set, which is every cell that fired within the refractory period, has an input
within its active window, or was reached by a spike (or an exciter) in the step before. Bytes
follow a model, so only its bounds are checked. Counting must change nothing.
"""

import numpy as np
import pytest

from conftest import DEVICES
from sheet_helpers import SpikeRecorder, make_params, make_sheet, quiet_phase, random_trains, run_forced, schedule_from_trains
from wavewarp.bench import TARGET, build_sheet
from wavewarp.model.kernel_params import refractory_steps
from wavewarp.model.sizes import pair_window_steps
from wavewarp.model.stepper import Coactivity
from wavewarp.model.work import WorkTally, column
from wavewarp.phases.explore import new_pair_table
from wavewarp.phases.wave import run_wave

N = 400
ROWS = 1 << 13


class Spikes:
    def __init__(self):
        self.cells, self.steps = [], []

    def __call__(self, cells, steps):
        self.cells.append(np.array(cells, np.int64))
        self.steps.append(np.array(steps, np.int64))

    def arrays(self):
        return np.concatenate(self.cells), np.concatenate(self.steps)


def counted_wave(lazy: bool, count: bool = True, graph_mode: bool = True, overrides: dict | None = None,
                 device: str = "cpu"):
    groups = {"wave": {"lazy": lazy}, **(overrides or {})}
    arena, cells, sheet, params, pre = build_sheet(N, device, overrides=groups)
    sheet.graph_mode = graph_mode
    tally = WorkTally(keep_steps=True)
    if count:
        sheet.stepper.count_work(tally, rows=ROWS)
    spikes = Spikes()
    sheet.spike_sink = spikes
    exciters = []  # the wave's exciters (it clears them at its end)
    set_exciters = sheet.set_exciters
    sheet.set_exciters = lambda *a: (exciters.append([np.array(x) for x in a]), set_exciters(*a))
    first = sheet.step_index
    res = run_wave(sheet, cells, TARGET, params, keep_weights=False)
    sheet.drain()
    assert sheet.stepper.lazy is lazy  # guard: the path under test ran
    return dict(sheet=sheet, params=params, pre=pre, tally=tally, spikes=spikes.arrays(), first=first, res=res,
                exciters=exciters[0])


@pytest.fixture(scope="module", params=[False, True], ids=["dense", "lazy"])
def wave(request):
    return counted_wave(request.param)


def expected(w: dict) -> dict[str, np.ndarray]:
    """Per step of the wave, from the spikes and the synapse table alone."""
    sheet, pre, params = w["sheet"], w["pre"], w["params"]
    n, m = pre.shape
    cells, steps = w["spikes"]
    first, count = w["first"], w["res"].steps
    at = np.arange(first, first + count)
    out_deg = np.bincount(pre[pre >= 0], minlength=n)
    targets = [pre_row for pre_row in np.argwhere(pre >= 0)]  # (post, slot)
    outgoing = [[] for _ in range(n)]
    for post, slot in targets:
        outgoing[pre[post, slot]].append(post)
    a_steps, r_steps = sheet.active_steps, refractory_steps(params)
    by_step = {s: cells[steps == s] for s in np.unique(steps)}
    fired_at = [set(steps[cells == c].tolist()) for c in range(n)]

    def fired_in(c, lo, hi):  # a spike of c in steps (lo, hi]
        return any(lo < s <= hi for s in fired_at[c])

    amp, on, off = w["exciters"]
    exciters = np.flatnonzero(amp != 0)
    e = {k: np.zeros(count, np.int64) for k in ("spikes", "deliveries", "post", "expiry", "newly", "arrivals",
                                                 "first", "used", "rule", "old", "expiring", "exciters_next",
                                                 "exciter_window")}
    for k, t in enumerate(at):
        s_t = by_step.get(t, np.zeros(0, np.int64))
        e["spikes"][k] = len(s_t)
        e["deliveries"][k] = out_deg[s_t].sum()
        e["post"][k] = m * len(s_t)
        e["first"][k] = sum(min(fired_at[c]) == t for c in s_t)
        e["newly"][k] = sum(out_deg[c] for c in s_t if not fired_in(c, t - a_steps - 1, t - 1))
        e["arrivals"][k] = sum(1 for c in s_t for p in pre[c] if p >= 0 and t not in fired_at[p]
                               and fired_in(p, -1, t - 1))
        e["used"][k] = sum(int((pre[c] >= 0).sum()) for c in s_t)
        e["rule"][k] = sum(1 for c in s_t for p in pre[c] if p >= 0 and t not in fired_at[p])
        old = t - a_steps
        old_spikes = by_step.get(old, []) if old >= first else []
        expiring = [c for c in old_spikes if not fired_in(c, old, t)]
        e["old"][k], e["expiring"][k] = len(old_spikes), len(expiring)
        e["expiry"][k] = out_deg[expiring].sum() if expiring else 0
        e["exciters_next"][k] = int(np.sum((on[exciters] <= t + 1) & (t + 1 < off[exciters])))
        e["exciter_window"][k] = int(on[exciters].min() <= t + 1 < off[exciters].max())
    # the lazy path's active set: listed for t + 1 by integration (refractory, or an input active)
    # or reached by a spike of t or an exciter on at t + 1; at the first step, the exciters on
    active_input = np.zeros((count + 1, n), bool)  # an input spiked in (t - 1 - A, t - 1]
    refractory = np.zeros((count + 1, n), bool)  # fired in (t - R, t]
    for c, s in zip(cells, steps):
        k = s - first
        refractory[k:k + r_steps, c] = True
        for post in outgoing[c]:
            active_input[k + 1:k + 1 + a_steps, post] = True
    listed = refractory[:count] | active_input[:count]
    active = np.zeros((count, n), bool)
    active[0, exciters[(on[exciters] <= first) & (first < off[exciters])]] = True
    for k, t in enumerate(at[:-1]):
        nxt = listed[k].copy()
        for c in by_step.get(t, []):
            nxt[outgoing[c]] = True
        nxt[exciters[(on[exciters] <= t + 1) & (t + 1 < off[exciters])]] = True
        active[k + 1] = nxt
    assert np.all(listed <= active)  # what integration lists, it integrated
    e["active"] = active.sum(axis=1)
    e["listed"] = listed.sum(axis=1)
    e["pushes"] = np.append(e["active"][1:], 0) - e["listed"]
    e["pushes"][-1] = -1  # the last step's pushes are for a step that never ran: not checked
    return e


def counted(w: dict):
    steps, rows = w["tally"].every_step("wave")
    first, count = w["first"], w["res"].steps
    np.testing.assert_array_equal(steps, np.arange(first, first + count))  # every step once, in order
    return {(s, q): rows[:, column(s, q)] for s in ("integrate", "propagate", "decay", "coactivity", "end")
            for q in ("cells", "synapses", "atomics", "bytes", "events", "extra")}


def test_the_counters_match_a_count_from_the_spikes(wave):
    e, c = expected(wave), counted(wave)
    lazy = wave["sheet"].stepper.lazy
    n, m = wave["pre"].shape
    assert e["spikes"].sum() == n and e["expiry"].sum() > 0 and e["arrivals"].sum() > 0  # guard: a whole wave
    np.testing.assert_array_equal(c["integrate", "events"], e["spikes"])
    np.testing.assert_array_equal(c["integrate", "cells"], e["active"] if lazy else np.full_like(e["spikes"], n))
    np.testing.assert_array_equal(c["propagate", "synapses"], e["deliveries"] + e["post"] + e["expiry"])
    np.testing.assert_array_equal(c["propagate", "events"], e["spikes"] + e["old"])
    np.testing.assert_array_equal(c["integrate", "atomics"], 2 * e["spikes"] + e["first"] + (e["listed"] if lazy else 0))
    propagate_atomics = e["deliveries"] + e["newly"] + e["arrivals"] + e["expiry"]
    if lazy:
        propagate_atomics += e["deliveries"] + e["exciters_next"] + e["pushes"]
        np.testing.assert_array_equal(c["propagate", "extra"][:-1], e["pushes"][:-1])
        np.testing.assert_array_equal(c["integrate", "extra"] <= c["integrate", "cells"], True)
    np.testing.assert_array_equal(c["propagate", "atomics"][:-1], propagate_atomics[:-1])
    np.testing.assert_array_equal(c["end", "events"], 1)
    for q in ("cells", "synapses", "atomics", "events"):  # no stage of this phase's runs counted
        assert not c["decay", q].any() and not c["coactivity", q].any()
    # bytes, by the model of kernels/work.py: the synapse work's exactly, the integration's within
    # what depends on the floats (a summed current of 0, a catch-up) and the exciters
    lists = wave["sheet"].state.active.lists
    syn_bytes = (24 * e["spikes"] + 40 * e["deliveries"] + 8 * e["newly"] + 4 * e["post"] + 4 * e["used"]
                 + 20 * e["rule"] + 16 * e["arrivals"] + 8 * e["old"] + 8 * e["expiring"] + 12 * e["expiry"])
    if lazy:
        syn_bytes += (8 * e["deliveries"] + 12 * e["pushes"] + 4 * lists + 12 * len(wave["res"].source_cells[0])
                      * e["exciter_window"] + 8 * e["exciters_next"])
    np.testing.assert_array_equal(c["propagate", "bytes"][:-1], syn_bytes[:-1])
    cells = c["integrate", "cells"]
    low = 12 + cells * (24 + 44) + e["spikes"] * 52 + e["first"] * 12
    high = low + cells * (8 + 8 + 4)  # Eq. 3's gain, an exciter's on and off steps and amplitude
    if lazy:
        low = low + 4 * lists + cells * (4 + 8 + 4 + 4) + e["listed"] * 8 + 40 * c["integrate", "extra"]
        high = high + 4 * lists + cells * (4 + 8 + 4 + 4) + e["listed"] * 8 + 40 * c["integrate", "extra"]
    assert np.all(c["integrate", "bytes"] >= low) and np.all(c["integrate", "bytes"] <= high)
    assert c["integrate", "bytes"].sum() > low.sum()  # guard: some summed current was not 0
    np.testing.assert_array_equal(c["end", "bytes"], 16 + 16 + 56)


def test_the_bench_row_means_are_the_steps_means(wave):
    tally, steps = wave["tally"], wave["res"].steps
    means = tally.per_step("wave")
    assert set(means) == {"cells_integrated", "synapses_visited", "atomics", "bytes_moved"}
    c = counted(wave)
    assert means["cells_integrated"] == pytest.approx(c["integrate", "cells"].sum() / steps)
    assert means["synapses_visited"] == pytest.approx(c["propagate", "synapses"].sum() / steps)
    assert means["atomics"] == pytest.approx(sum(c[s, "atomics"].sum() for s in ("integrate", "propagate", "end")) / steps)


def test_the_lazy_path_integrates_fewer_cells_than_the_dense():
    dense, lazy = counted_wave(False), counted_wave(True)
    assert lazy["tally"].per_step("wave")["cells_integrated"] < 0.9 * dense["tally"].per_step("wave")["cells_integrated"]


@pytest.mark.parametrize("lazy", [False, True], ids=["dense", "lazy"])
def test_counting_changes_no_spike_and_no_weight(lazy):
    """The fused loop with counting off and on, and the eager launches counting: the same spikes
    and weights bit for bit, and eager and fused count the same."""
    off = counted_wave(lazy, count=False)
    on = counted_wave(lazy)
    eager = counted_wave(lazy, graph_mode=False)
    assert off["tally"].steps == {} and on["tally"].steps["wave"] == on["res"].steps
    for w in (on, eager):
        for a, b in zip(off["spikes"], w["spikes"]):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(off["sheet"].weights(), w["sheet"].weights())
        np.testing.assert_array_equal(off["res"].first_spike_ms, w["res"].first_spike_ms)
    np.testing.assert_array_equal(on["tally"].counts["wave"], eager["tally"].counts["wave"])


def test_decay_visits_every_slot_every_step():
    """With Eq. 7's a != 0 the decay stage visits the whole table each step (dense path)."""
    w = counted_wave(False, overrides={"stdp": {"decay": -1e-4}})
    c = counted(w)
    n, m = w["pre"].shape
    np.testing.assert_array_equal(c["decay", "synapses"], n * m)
    assert c["decay", "events"].sum() > 0 and np.all(c["decay", "events"] <= (w["pre"] >= 0).sum())


def test_coactivity_scans_the_window_of_each_spike():
    """Exploration's pairs on forced spike trains: each spike of a step scans every spike of the
    window before it in the log (the step's own earlier ones included); each scanned spike of
    another cell is a pair added with one or more compare-and-swap probes and one add."""
    params = make_params()
    cells_n, dt, tau = 7, params.neuron.dt, params.explore.pair_tau
    window = pair_window_steps(params)
    trains = random_trains(np.random.default_rng(3), cells_n, 400, rate=0.08, min_gap=12)
    sheet = make_sheet(cells_n, params, "cpu")
    rec = SpikeRecorder(sheet)
    tally = WorkTally(keep_steps=True)
    sheet.stepper.count_work(tally, rows=ROWS)
    table = new_pair_table(sheet.device, cells_n)
    sheet.begin_phase(quiet_phase(polarity=1.0, transmit=False), coactivity=Coactivity.of(table, window, dt, tau, sheet.device))
    since = sheet.step_index
    run_forced(sheet, schedule_from_trains(trains), 400)
    assert rec.trains(cells_n) == trains  # guard: the forced spikes happened
    steps, rows = tally.every_step("test")
    events = sorted((s, c) for c, t in enumerate(trains) for s in t)
    scanned, others = np.zeros(len(steps), np.int64), np.zeros(len(steps), np.int64)
    for k, t in enumerate(steps):
        mine = [c for s, c in events if s == t]
        earlier = [c for s, c in events if max(t - window, since) <= s < t]
        for j, i in enumerate(mine):
            seen = earlier + mine[:j]
            scanned[k] += len(seen)
            others[k] += sum(x != i for x in seen)
    assert others.sum() > 100  # guard: pairs at many steps
    np.testing.assert_array_equal(rows[:, column("coactivity", "events")], scanned)
    probes = rows[:, column("coactivity", "extra")]
    assert np.all(probes >= others)
    np.testing.assert_array_equal(rows[:, column("coactivity", "atomics")], probes + others)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("lazy", [False, True], ids=["dense", "lazy"])
def test_every_device_counts_the_same_work(device, lazy):
    """The default loop of each device (fused: on CUDA a grid of blocks, lanes sharing a spike)
    counts the CPU's cells, synapse visits, spikes, pushes and atomics, and counting changes no
    spike there either. Bytes may differ: each thread reads its trial's values once."""
    cpu = counted_wave(lazy)
    off, on = counted_wave(lazy, count=False, device=device), counted_wave(lazy, device=device)
    for a, b in zip(off["spikes"], on["spikes"]):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(off["sheet"].weights(), on["sheet"].weights())
    a, b = cpu["tally"].counts["wave"], on["tally"].counts["wave"]
    for stage in ("integrate", "propagate"):
        for q in ("cells", "synapses", "atomics", "events", "extra"):
            assert a[column(stage, q)] == b[column(stage, q)], (stage, q)
    assert cpu["tally"].steps == on["tally"].steps
