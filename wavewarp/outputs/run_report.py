"""What `wavewarp run` and `wavewarp check` say on stdout, one line per thing: each trial's
outcome, target and path ratio, each change of the world as it comes, and a scenario's
[[changes]] before any run.

Every time is labelled "model time" (the simulated clock, summary.json's `time_s`, `time_ms`) or
"wall" (seconds of the machine, `phase_seconds`): the two differ by orders of magnitude, and a
bare "3.90 s" reads as wall time. The words come from summary.json's keys, so what the run
prints is what its files hold.
"""

from __future__ import annotations


def _points(polygon) -> str:
    return "[" + ", ".join(f"[{x:.4g}, {y:.4g}]" for x, y in polygon) + "]"


def trial_ratios(summary: dict) -> list[float | None]:
    """Each trial's `accuracy.path_ratio`, in the order of summary.json's `trials` (every
    environment's in turn)."""
    ratios = [r for e in summary.get("environments", []) for r in e.get("accuracy", {}).get("path_ratio", [])]
    if len(ratios) != len(summary["trials"]):
        ratios = list(summary.get("accuracy", {}).get("path_ratio", []))
    return ratios + [None] * (len(summary["trials"]) - len(ratios))


def trial_lines(summary: dict) -> list[str]:
    """One line per trial: outcome, the target reached (T0, T1, ...), the path and its ratio to
    the geodesic of the world the trial navigated, and its model time."""
    several = len(summary.get("environments", [])) > 1
    changed = {a["trial"] for c in summary.get("changes", []) if c.get("kind") != "refresh"
               for a in c.get("agents", []) if not a.get("finished")}
    lines = []
    for k, (t, ratio) in enumerate(zip(summary["trials"], trial_ratios(summary))):
        where = f" ({t['environment']})" if several else ""
        head = f"start {k}{where}: {t['outcome']}"
        if t["outcome"] == "unreachable":
            lines.append(f"{head} (the wave never reached it)")
            continue
        if t.get("reached_target") is not None:
            head += f" T{t['reached_target']}"
        path = f"path {t['path_length']:.3f}"
        if ratio is not None:
            world = " of the world as it changed" if k in changed else ""
            path += f", {ratio:.3f} x the geodesic{world}"
        lines.append(f"{head}, {path}, in {t['time_s']:.2f} s model time")
    return lines


def wave_line(summary: dict) -> str:
    """The first wave: how much of the sheet fired, its model time, and the cells left out of
    every basin (`never_reached`: never fired; `fired_without_basin`)."""
    w = summary["wave"]
    line = f"wave: {w['fired_fraction']:.1%} of cells fired within {w['duration_ms']:.0f} ms model time"
    left = []
    if w.get("never_reached"):
        left.append(f"{w['never_reached']} never fired")
    if w.get("fired_without_basin"):
        left.append(f"{w['fired_without_basin']} fired without a basin")
    return line + (f"; {', '.join(left)}" if left else "")


def wall_line(summary: dict) -> str:
    """Wall time of each phase, s."""
    return "wall time: " + ", ".join(f"{phase} {s:.1f} s" for phase, s in summary["phase_seconds"].items())


def change_text(kind: str, name: str | None, polygon) -> str:
    """What a change does, in words: an obstacle added (with its polygon), one removed, or a
    refresh (a new wave, the world unchanged)."""
    if kind == "add":
        return f"obstacle '{name}' added, polygon {_points(polygon)}"
    if kind == "remove":
        return f"obstacle '{name}' removed"
    return "refresh (the world unchanged)"


def change_line(report) -> str:
    """A change of the world as it happens (a ChangeReport, just after its wave ran)."""
    c = report.change
    what = change_text("refresh", None, None) if c is None else change_text(c.kind, c.name, c.polygon)
    sheet = "" if c is None else f"; {report.silenced_cells} cells silenced, {report.disabled_synapses} synapses disabled"
    return (f"at {report.time_ms:.0f} ms model time of navigation: {what}{sheet}; a new wave from the targets, "
            f"{report.wave_ms:.0f} ms model time, {report.wave_seconds:.2f} s wall")


def scenario_change_lines(scenario) -> list[str]:
    """A scenario's [[changes]] (time and polygon) and its timed refresh, as `check` lists them."""
    lines = [f"change {i}: at {c.time_ms:g} ms of navigation, {change_text(c.kind, c.name, c.polygon)}"
             for i, c in enumerate(scenario.changes)]
    every = scenario.params.navigate.refresh_every
    if every > 0:
        lines.append(f"refresh: a new wave every {every:g} ms of navigation")
    return lines
