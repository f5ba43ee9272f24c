"""Many networks at once: `build_many`, `plan_many` and `run_many`, one batch each.

    nets = wavewarp.build_many([{"scenario": "t-maze", "seed": s} for s in range(8)])
    plans = wavewarp.plan_many(nets)                  # each net's plan(), in one batch
    spec = {"scenario": "t-maze", "seed": 3, "params": {"navigate": {"drive": 0.6}}}
    plans = wavewarp.run_many(["tiny.toml", spec])    # explore and plan, in one batch

A member is a scenario (a Scenario, a .toml path or a built-in name) or a dict with `scenario`,
`seed` (default: the scenario's) and `params` (overrides by group, as `ModelParameters.replace`
takes them). Members may differ in all of these, and so in cell count. Every member's fused
blocks of steps run in shared launches, one thread block a member (wavewarp/model/batch.py),
and each member's result is the one it gets alone: `build_many(specs)[k]` equals
`build(...)` of spec k, and `plan_many(nets)[k]` equals `nets[k].plan()`.

A member that fails (its exploration blows up, its plan raises) does not stop the others:
with `return_exceptions=True` its entry is the exception; otherwise, once every member is done,
the first failure is raised as a `BatchError` that holds every outcome.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

from .api import Plan, PlanningNetwork
from .model.batch import Outcome, run_batch
from .planner import Planner
from .world.scenario import Scenario, load_scenario


class BatchError(RuntimeError):
    """Some members of a batch failed; `outcomes` holds every member's Outcome (its `value`, or
    its `error`)."""

    def __init__(self, outcomes: list):
        self.outcomes = outcomes
        failed = [k for k, o in enumerate(outcomes) if not o.ok]
        first = outcomes[failed[0]].error
        super().__init__(f"{len(failed)} of {len(outcomes)} members failed (first: member {failed[0]}: "
                         f"{type(first).__name__}: {first})")


def member_scenario(spec) -> tuple[Scenario, int | None]:
    """A member's scenario (its parameter overrides applied) and seed (None: the scenario's)."""
    if isinstance(spec, dict):
        unknown = set(spec) - {"scenario", "seed", "params"}
        if unknown:
            raise ValueError(f"unknown keys of a batch member: {sorted(unknown)} (scenario, seed, params)")
        sc, seed, overrides = spec.get("scenario"), spec.get("seed"), spec.get("params") or {}
    else:
        sc, seed, overrides = spec, None, {}
    sc = sc if isinstance(sc, Scenario) else load_scenario(sc)
    if overrides:
        sc = dataclasses.replace(sc, params=sc.params.replace(**overrides))
    return sc, None if seed is None else int(seed)


def _gathered(outcomes: list[Outcome], return_exceptions: bool) -> list:
    if not return_exceptions and not all(o.ok for o in outcomes):
        raise BatchError(outcomes)
    return [o.value if o.ok else o.error for o in outcomes]


def _progress(total: int, show: bool) -> tuple[Callable[[int, Outcome], None] | None, Any]:
    """A tqdm bar that counts the members done (None where not shown)."""
    if not show:
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="network", desc="batch")

    def done(k: int, outcome: Outcome) -> None:
        bar.update(1)
        if not outcome.ok:
            bar.write(f"member {k} failed: {type(outcome.error).__name__}: {outcome.error}")
    return done, bar


def _run(tasks: list[Callable[[], Any]], return_exceptions: bool, progress: bool, cpu_threads: int | None,
         device: str | None) -> list:
    on_done, bar = _progress(len(tasks), progress)
    try:
        outcomes = run_batch(tasks, on_done, cpu_threads, device)
    finally:
        if bar is not None:
            bar.close()
    return _gathered(outcomes, return_exceptions)


def build_many(members: Sequence, device: str = "cpu", *, return_exceptions: bool = False,
               progress: bool = False, cpu_threads: int | None = 1) -> list[PlanningNetwork]:
    """Place the cells of every member and explore, all members in one batch: one
    PlanningNetwork each, as `wavewarp.build` of that member gives it. `progress` shows a bar
    of the members done; `cpu_threads` see `wavewarp.model.batch.Batch`."""
    chosen = [member_scenario(m) for m in members]

    def task(sc: Scenario, seed: int | None) -> Callable[[], PlanningNetwork]:
        def build() -> PlanningNetwork:
            planner = Planner(sc, device=device, seed=seed)
            planner.explore()
            return PlanningNetwork(planner)
        return build
    return _run([task(sc, seed) for sc, seed in chosen], return_exceptions, progress, cpu_threads, device)


def plan_many(networks: Sequence[PlanningNetwork], requests: Sequence[dict | None] | None = None, *,
              return_exceptions: bool = False, progress: bool = False, cpu_threads: int | None = 1) -> list[Plan]:
    """`networks[k].plan(**requests[k])` for every k (default: each network's own plan), all
    in one batch. The networks must be distinct: a network's plan uses its sheet."""
    if len({id(n) for n in networks}) != len(networks):
        raise ValueError("a network appears twice in one batch: its plans would share its sheet")
    asked = list(requests) if requests is not None else [None] * len(networks)
    if len(asked) != len(networks):
        raise ValueError(f"{len(asked)} requests for {len(networks)} networks")
    devices = {n.device for n in networks}
    return _run([lambda n=n, r=r: n.plan(**(r or {})) for n, r in zip(networks, asked)], return_exceptions, progress,
                cpu_threads, devices.pop() if len(devices) == 1 else None)


def member_plan(sc: Scenario, seed: int | None, device: str) -> Callable[[], Plan]:
    """A member that explores `sc` at `seed` and plans, as `build(sc, device, seed).plan()`."""
    def run() -> Plan:
        planner = Planner(sc, device=device, seed=seed)
        planner.explore()
        return PlanningNetwork(planner).plan()
    return run


def run_many(members: Sequence, device: str = "cpu", *, return_exceptions: bool = False,
             progress: bool = False, cpu_threads: int | None = 1) -> list[Plan]:
    """Explore and plan every member (what `wavewarp run` does for one scenario), all in one
    batch: each Plan as `build(...).plan()` of that member gives it (`plan.network` is its
    network)."""
    chosen = [member_scenario(m) for m in members]
    return _run([member_plan(sc, seed, device) for sc, seed in chosen], return_exceptions, progress, cpu_threads,
                device)
