"""Command line: `wavewarp run`, `explore`, `check`, `init`, `list`, `show`, `figures`, `bench`,
`sweep`, `experiment`, `compare`.

Exit status: 0 when at least one trial reached a target, 3 when none did (the plan failed, and
says so), 2 for bad input (scenario, options) with a one-line message, 4 when the run cannot go
on (a numerical blow-up, whose message names the phase, the step and the likely cause, or a
limit of the sheet such as a front too small to measure), 130 when interrupted by Ctrl-C (SIGINT)
and 143 by SIGTERM. On either signal `run`, `explore`, `sweep`, `compare` and `experiment` stop
at the next step boundary, write what is complete and name it on stderr; a second signal stops
at once.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_NOT_REACHED = 3
EXIT_CANNOT_GO_ON = 4
EXIT_INTERRUPTED = 130


class ArgumentParser(argparse.ArgumentParser):
    def error(self, message: str):
        self.print_usage(sys.stderr)
        print(f"wavewarp: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


DOCS_PAGES: dict[str, tuple[str, str]] = {
    "run": ("getting-started.md", "what a run does"),
    "explore": ("api.md", "planning on a saved network"),
    "figures": ("experiments.md", "a section for each of the paper's figures"),
    "bench": ("devices.md", "wavewarp bench"),
    "check": ("scenarios.md", "input checks"),
    "init": ("scenarios.md", "your own map"),
    "sweep": ("sweeps.md", "sweeps"),
    "experiment": ("experiments.md", "the experiment command"),
    "compare": ("compare.md", "comparing with classical planners"),
    "list": ("scenarios.md", "the built-in scenarios"),
    "show": ("scenarios.md", "the built-in scenarios"),
}
"""Each command's page of the docs (docs/ in a checkout, also the built site's page of the same
name) and what it says there; `--help` ends by naming it."""


def docs_epilog(command: str | None = None) -> str:
    """The last line of a command's `--help`: the docs page that describes it."""
    if command is None:
        return "Docs: docs/index.md (start with docs/getting-started.md)."
    page, what = DOCS_PAGES[command]
    return f"Docs: docs/{page} ({what})."


def build_parser() -> argparse.ArgumentParser:
    from .version import __version__

    parser = ArgumentParser(prog="wavewarp", description="Spiking-wavefront path planning on NVIDIA Warp.",
                            epilog=docs_epilog())
    parser.add_argument("--version", action="version", version=f"wavewarp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="explore, send the wave, navigate from every start", epilog=docs_epilog("run"))
    run.add_argument("scenario", nargs="?", default=None, help="a .toml file or a built-in name (default: t-maze)")
    run.add_argument("--out", type=Path, default=None, help="run directory (default: runs/<scenario name>)")
    run.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: cpu)")
    run.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    run.add_argument("--no-record", action="store_true", help="do not write recording.rrd")
    run.add_argument("--spawn", action="store_true", help="stream to a live Rerun viewer as well")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--figures", action="store_true", help="also draw the figures into DIR/figures")
    run.add_argument("--spikes", action="store_true",
                     help="write spikes.npz (every spike's cell, time, phase and trial, and the population "
                          "rate) even where --record spikes_npz=false or [record] says otherwise; it is "
                          "written by default")
    run.add_argument("--scen", type=Path, default=None, metavar="FILE.scen",
                     help="run a Moving AI scenario file instead: one network per map (default parameters), one "
                          "plan per line, each path judged against the line's optimal length")
    run.add_argument("--bucket", type=int, default=None, metavar="K", help="with --scen: only the lines of bucket K")
    run.add_argument("--network", type=Path, default=None, metavar="NET.npz",
                     help="plan on a network saved by `wavewarp explore` instead of exploring; its arena, seed "
                          "and exploration parameters must match the scenario's")
    exp = sub.add_parser("explore", help="explore a scenario once and save the network for later runs",
                         epilog=docs_epilog("explore"))
    exp.add_argument("scenario", nargs="?", default=None, help="a .toml file or a built-in name (default: t-maze)")
    exp.add_argument("--out", type=Path, required=True, metavar="NET.npz", help="the network file to write")
    exp.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: cpu)")
    exp.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    exp.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--record", action="append", default=[], metavar="KEY=VALUE",
                     help="recording option, e.g. adaptation_every_ms=2, explore_spikes=false or network=false "
                          "(no network.npz) (repeatable)")
    fig = sub.add_parser("figures", help="figures in the paper's style (png, pdf or svg)",
                         epilog=docs_epilog("figures"))
    fig.add_argument("scenario", nargs="?", default=None,
                     help="a .toml file or a built-in name (default: t-maze; with --run, only checked against it)")
    fig.add_argument("--out", type=Path, default=None,
                     help="folder for the figures (default: runs/<name>/figures, or DIR/figures with --run)")
    fig.add_argument("--run", type=Path, default=None, metavar="DIR",
                     help="draw an existing run directory from its own files instead of running; a scenario "
                          "given as well must match its arena")
    fig.add_argument("--dpi", type=int, default=110, help="resolution of raster figures (default: 110)")
    fig.add_argument("--format", choices=("png", "pdf", "svg"), default="png", help="file format (default: png)")
    fig.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N, when the scenario is run (default: cpu)")
    fig.add_argument("--seed", type=int, default=None, help="override the scenario's seed, when it is run")
    fig.add_argument("--quiet", action="store_true", help="no progress output")
    bench = sub.add_parser("bench", help="time the wave and navigation on square sheets of several sizes",
                           epilog=docs_epilog("bench"))
    bench.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: cpu)")
    bench.add_argument("--sizes", default="2000,8000,32000", help="comma-separated cell counts")
    bench.add_argument("--no-nav", action="store_true", help="time the wave only")
    bench.add_argument("--baselines", action="store_true",
                       help="also time Brian2 (C++ standalone and cython) and a scipy Dijkstra on the same graph "
                            "(pip install '.[bench]')")
    bench.add_argument("--json", type=Path, default=None, metavar="FILE", help="write the results as JSON")
    bench.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                       help="change a parameter (repeatable), e.g. --set wave.synaptic_gain=2; the cell count "
                            "is --sizes")
    check = sub.add_parser("check", help="validate a scenario without running it", epilog=docs_epilog("check"))
    check.add_argument("scenario", help="a .toml file or a built-in name")
    init = sub.add_parser("init", help="write a scenario for a map, with a target and a start to move",
                          epilog=docs_epilog("init"))
    init.add_argument("--map", type=Path, required=True, metavar="FILE",
                      help="a ROS map_server .yaml or a Moving AI .map")
    init.add_argument("--out", type=Path, default=None, metavar="SCENARIO.toml",
                      help="the scenario to write (default: the map's name with .toml, in this folder)")
    init.add_argument("--force", action="store_true", help="replace --out if it exists")
    sw = sub.add_parser("sweep", help="a parameter study: every point of a spec as a task, locally or on Ray",
                        epilog=docs_epilog("sweep"))
    sw.add_argument("spec", type=Path, help="the sweep's TOML spec")
    sw.add_argument("--out", type=Path, required=True, metavar="DIR", help="results.csv and figures go here")
    sw.add_argument("--engine", choices=("local", "ray", "batch"), default=None,
                    help="local: a process pool on this machine (default on the CPU); ray: a Ray cluster (pip install "
                         "'.[ray]'); batch: the points as batches of networks in this process, each batch's steps in "
                         "shared launches (default where the spec's device is CUDA)")
    sw.add_argument("--batch", type=int, default=None, metavar="N",
                    help="with --engine batch: points in one batch (default: 16)")
    sw.add_argument("--address", default=None,
                    help="with --engine ray: the cluster to join (auto: the one `ray start` started here; default: "
                         "RAY_ADDRESS if set, else a local Ray instance of the sweep's own)")
    sw.add_argument("--workers", type=int, default=1, help="worker processes of the local engine (default: 1)")
    sw.add_argument("--retries", type=int, default=1, help="times a failed point is tried again (default: 1)")
    sw.add_argument("--quiet", action="store_true", help="no progress output")
    ex = sub.add_parser("experiment", help="a study of the model (reliability, noise, stdp, adaptation, accuracy, "
                                           "capacity, perturbation, rehearsal, refresh) into --out",
                                           epilog=docs_epilog("experiment"))
    from .experiments import add_parsers

    add_parsers(ex.add_subparsers(dest="experiment", required=True), epilog=docs_epilog("experiment"))
    cmp = sub.add_parser("compare", help="path length and time per plan beside Dijkstra and the free-space geodesic",
                         epilog=docs_epilog("compare"))
    cmp.add_argument("scenario", nargs="?", default=None, help="a .toml file or a built-in name (default: t-maze)")
    cmp.add_argument("--out", type=Path, required=True, metavar="DIR", help="compare.json and compare.png go here")
    cmp.add_argument("--pairs", type=int, default=0, metavar="K",
                     help="also K random start/target pairs in the explored free space (default: 0)")
    cmp.add_argument("--seed", type=int, default=None,
                     help="override the scenario's seed, which explores the network and draws the pairs")
    cmp.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: cpu)")
    cmp.add_argument("--network", type=Path, default=None, metavar="NET.npz",
                     help="compare on a network saved by `wavewarp explore` instead of exploring")
    cmp.add_argument("--quiet", action="store_true", help="no progress output")
    sub.add_parser("list", help="list the built-in scenarios", epilog=docs_epilog("list"))
    show = sub.add_parser("show", help="print a built-in scenario's TOML, a template to copy",
                          epilog=docs_epilog("show"))
    show.add_argument("name", help="a built-in scenario (see `wavewarp list`)")
    return parser


STOPPABLE = ("run", "explore", "sweep", "compare", "experiment")
"""The commands that stop at the next step boundary on SIGINT or SIGTERM (wavewarp.interrupt)."""


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from . import interrupt

    if args.command not in STOPPABLE:
        try:
            return _command(args)
        except KeyboardInterrupt:
            print("wavewarp: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
    try:
        with interrupt.handling():
            status = _command(args)
            if interrupt.requested() and status != interrupt.exit_status():
                print(f"wavewarp: {interrupt.signal_name()} came after the last step; {args.command} finished",
                      file=sys.stderr)
    except interrupt.Interrupted:  # explore, compare, experiment, run --scen: their files are written when they end
        where = "" if args.out is None else f" to {args.out}"
        print(f"\nwavewarp: {args.command} interrupted ({interrupt.signal_name()}); nothing was written{where}",
              file=sys.stderr)
        return interrupt.exit_status()
    except KeyboardInterrupt:  # a second signal
        print(f"\nwavewarp: {args.command} stopped at once ({interrupt.signal_name()})", file=sys.stderr)
        return interrupt.exit_status()
    return status


def _command(args) -> int:
    """One command; a bad scenario anywhere in it is exit status 2 and a planning failure 4, each
    a one-line message (commands catch only what they word otherwise)."""
    from .errors import PlanningError
    from .world.scenario import ScenarioError

    commands = {"list": lambda _: cmd_list(), "figures": cmd_figures, "bench": cmd_bench, "check": cmd_check,
                "init": cmd_init, "show": cmd_show, "explore": cmd_explore, "sweep": cmd_sweep, "experiment": cmd_experiment,
                "compare": cmd_compare, "run": cmd_run}
    try:
        return commands[args.command](args)
    except ScenarioError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except PlanningError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_CANNOT_GO_ON


def cmd_list() -> int:
    from .world.scenario import builtin_names, load_scenario

    for name in builtin_names():
        sc = load_scenario(name)
        print(f"{name:<20} {sc.description}")
    return EXIT_OK


def _scenario_and_device(args):
    """The scenario and device of a command, or an exit status after a one-line message."""
    from .world.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return None, None, EXIT_BAD_INPUT
    device, status = _seed_and_device(args)
    return (scenario, device, None) if status is None else (None, None, status)


def _device(args):
    """A command's --device resolved, or an exit status after a one-line message."""
    from .model.device import resolve_device

    try:
        return resolve_device(args.device), None
    except ValueError as e:
        print(f"wavewarp: --device: {e}", file=sys.stderr)
        return None, EXIT_BAD_INPUT


def _seed_and_device(args):
    """A command's device after checking --seed, or an exit status after a one-line message."""
    if args.seed is not None and not 0 <= args.seed < 2**63:
        print("wavewarp: --seed must be a non-negative integer below 2^63", file=sys.stderr)
        return None, EXIT_BAD_INPUT
    return _device(args)


def _made(folder: Path) -> bool:
    """Create an output folder, or say in one line why not."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return True
    except OSError as e:
        print(f"wavewarp: --out: cannot create {folder}: {e.strerror}", file=sys.stderr)
        return False


NETWORK_ERRORS = (OSError, ValueError, KeyError, EOFError, __import__("zipfile").BadZipFile)
"""What reading a --network file can raise: missing, unreadable, not an .npz, or one without a
network's arrays (and a NetworkMismatch, a ValueError)."""


def network_problem(path: Path, e: BaseException) -> str:
    """A --network file's problem in one line, without Python's own wording ([Errno 2] ...)."""
    if isinstance(e, FileNotFoundError):
        return (f"{path}: no such file (a run writes DIR/network.npz; `wavewarp explore SCENARIO --out "
                f"{path}` writes one)")
    if isinstance(e, IsADirectoryError):
        return f"{path} is a folder; name its network.npz"
    if isinstance(e, OSError):
        return f"cannot read {path}: {e.strerror or e}"
    if isinstance(e, KeyError):
        missing = str(e.args[0] if e.args else e).split(" is not a file in the archive")[0]
        return f"{path} is not a network saved by wavewarp (it has no '{missing}')"
    if isinstance(e, (EOFError, __import__("zipfile").BadZipFile)):
        return f"{path} is not a network saved by wavewarp (not a whole .npz file)"
    text = " ".join(str(e).split())
    if "pickled" in text:
        return f"{path} is not a network saved by wavewarp (not an .npz file)"
    return text


def parse_record_options(pairs: list[str], defaults) -> dict:
    """KEY=VALUE pairs for RecordOptions, with the field's type, in the range the field declares
    (as a scenario's [record] table); ValueError on a bad one."""
    import dataclasses
    import math
    import typing

    from .model.ranges import ranges_of

    hints = typing.get_type_hints(type(defaults))
    ranges = ranges_of(type(defaults))
    out = {}
    for item in pairs:
        key, sep, value = item.partition("=")
        if not sep or key not in hints:
            names = ", ".join(f.name for f in dataclasses.fields(defaults))
            raise ValueError(f"expected KEY=VALUE with KEY one of {names}, got '{item}'")
        kind = hints[key]
        if kind is bool:
            if value.lower() not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError(f"{key} must be true or false, not '{value}'")
            out[key] = value.lower() in ("true", "1", "yes")
        else:
            try:
                out[key] = float(value)
            except ValueError:
                raise ValueError(f"{key} must be a number, not '{value}'") from None
            problem = "must be a finite number" if not math.isfinite(out[key]) else ranges[key].problem(out[key])
            if problem:
                raise ValueError(f"{key} {problem}")
    return out


def cmd_sweep(args) -> int:
    from .sweep_spec import SweepError, load_spec

    if args.workers < 1 or args.retries < 0 or (args.batch is not None and args.batch < 1):
        print("wavewarp: sweep: --workers and --batch must be at least 1 and --retries not negative", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        spec = load_spec(args.spec)
    except SweepError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from .sweep import missing_points, run_sweep, summarize, write_parquet

    echo = (lambda *a: None) if args.quiet else print
    engine = args.engine or ("batch" if spec.device.startswith("cuda") else "local")
    try:
        rows, interrupted = run_sweep(spec, args.out, engine, args.address, args.workers, args.retries,
                                      progress=False if args.quiet else None, echo=echo, batch=args.batch)
    except (RuntimeError, ValueError) as e:
        print(f"wavewarp: sweep: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if interrupted:
        from . import interrupt

        print(f"wavewarp: sweep interrupted ({interrupt.signal_name()}); {len(rows)} points are kept in "
              f"{args.out / 'results.csv'}; the same command again runs the {len(missing_points(spec, rows))} "
              "left", file=sys.stderr)
        return interrupt.exit_status()
    write_parquet(args.out)
    summarize(spec, rows, args.out, echo=echo)
    return EXIT_OK


def cmd_explore(args) -> int:
    scenario, device, status = _scenario_and_device(args)
    if status is not None:
        return status
    import os

    from .api import PlanningNetwork
    from .planner import Planner
    from .outputs.progress import Progress

    if scenario.cell_note and not args.quiet:
        print(f"{scenario.name}: {scenario.cell_note}")
    folder = args.out.parent if str(args.out.parent) else Path(".")
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        print(f"wavewarp: --out: cannot write into {folder}", file=sys.stderr)
        return EXIT_BAD_INPUT
    planner = Planner(scenario, device=device, seed=args.seed, progress=Progress(enabled=False if args.quiet else None))
    planner.explore()
    try:
        PlanningNetwork(planner).save(args.out)
    except OSError as e:
        print(f"wavewarp: --out: cannot write {args.out}: {e.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"{scenario.name}: explored network ({planner.cells.count} cells) in {args.out}")
    return EXIT_OK


def cmd_experiment(args) -> int:
    from .experiments import module
    from .experiments.common import Study

    m = module(args.experiment)
    if getattr(m, "SEVERAL_SCENARIOS", False):
        return _experiment_on_several(args, m)
    if args.scenario is None:
        args.scenario = m.DEFAULT_SCENARIO
    scenario, device, status = _scenario_and_device(args)
    if status is not None:
        return status
    if (status := _experiment_folder(args)) is not None:
        return status

    def run() -> dict:
        m.check_arguments(args)
        return m.run(Study(scenario, device=device, seed=args.seed, quiet=args.quiet,
                           explore=getattr(m, "EXPLORES_SCENARIO", True)), args)
    return _experiment_written(args, m, run)


def _experiment_folder(args) -> int | None:
    return None if _made(args.out) else EXIT_BAD_INPUT


def _experiment_written(args, m, run) -> int:
    """Run the experiment (`run()` gives its result), then write its JSON and figure; bad input
    and a run that cannot go on end in one line and their exit status."""
    from .experiments.common import write_json

    try:
        result = run()
    except ValueError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    path = write_json(args.out, f"{args.experiment}.json", result)
    m.figure(result, args.out / f"{args.experiment}.png")
    if not args.quiet:
        print(f"{args.experiment}: {path} and {args.out / (args.experiment + '.png')}")
        print(m.summary(result))
    return EXIT_OK


def _experiment_on_several(args, m) -> int:
    """An experiment over several scenarios: every one is loaded and checked first, then each is
    explored in turn as the experiment reaches it."""
    from .experiments.common import Study

    device, status = _seed_and_device(args)
    if status is not None:
        return status
    try:
        m.check_arguments(args)
        scenarios = [m.with_overrides(m.load_scenario(name), args.overrides)
                     for name in (args.scenario or m.DEFAULT_SCENARIO)]
    except ValueError as e:  # a ScenarioError too
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if (status := _experiment_folder(args)) is not None:
        return status
    studies = (Study(sc, device=device, seed=args.seed, quiet=args.quiet) for sc in scenarios)
    return _experiment_written(args, m, lambda: m.run(studies, args))


def cmd_compare(args) -> int:
    scenario, device, status = _scenario_and_device(args)
    if status is not None:
        return status
    if args.pairs < 0:
        print("wavewarp: --pairs must not be negative", file=sys.stderr)
        return EXIT_BAD_INPUT
    from .compare import compared_network, run_compare, table
    from .outputs.progress import Progress
    from .reference.queries import QueryError

    if not _made(args.out):
        return EXIT_BAD_INPUT
    try:
        net, explore_s = compared_network(scenario, device, args.seed, args.network,
                                          Progress(enabled=False if args.quiet else None))
    except NETWORK_ERRORS as e:  # only a --network file raises these
        print(f"wavewarp: --network: {network_problem(args.network, e)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        doc = run_compare(net, explore_s, args.out, args.pairs, net.seed,
                          echo=(lambda *a: None) if args.quiet else print)
    except QueryError as e:
        print(f"wavewarp: --pairs: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"{scenario.name}: {len(doc['rows']) // len(doc['summary'])} queries; {args.out / 'compare.json'} "
              f"and {args.out / 'compare.png'}")
        print(table(doc["summary"]))
    return EXIT_OK


def cmd_show(args) -> int:
    from .world.scenario import builtin_names, builtin_text

    if args.name not in builtin_names():
        print(f"wavewarp: show: no built-in scenario '{args.name}'; built-in scenarios: {', '.join(builtin_names())}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    sys.stdout.write(builtin_text(args.name))
    return EXIT_OK


def cmd_check(args) -> int:
    from .world.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(args.scenario)
    except ScenarioError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for w in sc.warnings():
        print(f"wavewarp: warning: {sc.source}: {w}", file=sys.stderr)
    print(f"{sc.source}: ok: '{sc.name}', free area {sc.arena.area:.4g}, {len(sc.targets)} target(s), "
          f"{len(sc.starts)} start(s), {sc.placed_cell_count} place cells")
    if sc.cell_note:
        print(f"{sc.name}: {sc.cell_note}")
    from .outputs.run_report import scenario_change_lines

    for line in point_lines(sc) + scenario_change_lines(sc):
        print(f"  {line}")
    return EXIT_OK


def point_lines(sc) -> list[str]:
    """Each target and start of a scenario, on a map as a position and as a pixel."""
    several = len(sc.environments) > 1
    lines = []
    for k, e in enumerate(sc.environments):
        where = f"{e.name}: " if several else ""
        describe = getattr(e.arena, "place_text", lambda p: f"position {[float(v) for v in p]}")
        lines += [f"{where}target {i}: {describe(t.position)}" for i, t in enumerate(e.targets)]
        lines += [f"{where}start {i}: {describe(s)}" for i, s in enumerate(e.starts)]
    return lines


def cmd_init(args) -> int:
    """`wavewarp init --map FILE [--out SCENARIO.toml]`: a scenario to start from on a map."""
    from .template import write_template
    from .world.scenario import ScenarioError

    out = args.out if args.out is not None else Path(f"{args.map.stem}.toml")
    if out.exists() and not args.force:
        print(f"wavewarp: init: {out} exists; name another --out, or --force to replace it", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        sc = write_template(args.map, out)
    except ScenarioError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as e:
        print(f"wavewarp: init: {args.map}: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        print(f"wavewarp: init: cannot write {out}: {e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{out}: a scenario for {args.map}, {sc.placed_cell_count} place cells")
    for line in point_lines(sc):
        print(f"  {line}")
    print(f"next: move the points in {out}, then `wavewarp run {out}`")
    return EXIT_OK


def cmd_bench(args) -> int:
    try:
        sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    except ValueError:
        sizes = []
    if not sizes or min(sizes) < 16:
        print("wavewarp: --sizes: expected comma-separated cell counts of at least 16", file=sys.stderr)
        return EXIT_BAD_INPUT
    from .bench import bench_params, run_bench
    from .world.scenario_tables import checked_parameters, parse_set

    try:
        overrides = parse_set(args.set)
        if "cell_count" in overrides.get("cells", {}):
            raise ValueError("--set cells.cell_count: the bench's cell counts are --sizes")
        if "explore" in overrides:
            raise ValueError("--set explore.*: the bench does not explore (its synapses are each cell's m nearest)")
        if overrides and args.baselines:
            raise ValueError("--set with --baselines: the baselines run the default model, not the changed one")
        checked_parameters(bench_params(min(sizes)), overrides, "--set")
    except ValueError as e:  # a ScenarioError too
        print(f"wavewarp: bench: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    device, status = _device(args)
    if status is not None:
        return status
    try:
        run_bench(device, sizes, navigate=not args.no_nav, baselines=args.baselines,
                  json_path=str(args.json) if args.json else None, overrides=overrides)
    except RuntimeError as e:
        print(f"wavewarp: bench: {e}", file=sys.stderr)
        return EXIT_CANNOT_GO_ON
    return EXIT_OK


def cmd_figures(args) -> int:
    if args.run is not None:
        return figures_of_run(args)
    scenario, device, status = _scenario_and_device(args)
    if status is not None:
        return status
    import tempfile

    from .outputs.figures import render_run
    from .outputs.run_dir import write_outputs
    from .planner import Planner
    from .outputs.progress import Progress

    out = args.out if args.out is not None else Path("runs") / scenario.name / "figures"

    progress = Progress(enabled=False if args.quiet else None)
    planner = Planner(scenario, device=device, seed=args.seed, progress=progress)
    result = planner.run()
    with tempfile.TemporaryDirectory() as tmp:
        write_outputs(Path(tmp), result)
        written = render_run(scenario.arena, Path(tmp), out, sources=result.wave.source_cells,
                             dpi=args.dpi, fmt=args.format)
    if not args.quiet:
        for p in written:
            print(p)
    return EXIT_OK


def figures_of_run(args) -> int:
    """Figures of an existing run directory, drawn from its own files alone."""
    import json

    from .outputs.figures import render_run
    from .outputs.run_dir import arena_from_summary, same_arena
    from .world.scenario import ScenarioError, load_scenario

    run = args.run
    if not (run / "summary.json").is_file() or not (run / "svf.npz").is_file():
        print(f"wavewarp: --run: {run} holds no summary.json and svf.npz", file=sys.stderr)
        return EXIT_BAD_INPUT
    summary = json.loads((run / "summary.json").read_text())
    arena = arena_from_summary(summary)
    if args.scenario is not None:
        try:
            scenario = load_scenario(args.scenario)
        except ScenarioError as e:
            print(f"wavewarp: {e}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if arena is not None and not same_arena(arena, scenario.arena):
            print(f"wavewarp: figures: scenario '{args.scenario}' does not match the arena of the run in {run} "
                  f"('{summary.get('name')}'); leave the scenario out to draw the run", file=sys.stderr)
            return EXIT_BAD_INPUT
        arena = arena or scenario.arena
    if arena is None:
        print(f"wavewarp: --run: {run}/summary.json holds no arena (an older run): name its scenario too",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out if args.out is not None else run / "figures"
    written = render_run(arena, run, out, dpi=args.dpi, fmt=args.format)
    if not args.quiet:
        for p in written:
            print(p)
    return EXIT_OK


def cmd_scen(args) -> int:
    """`wavewarp run --scen FILE.scen [--bucket K]`: a plan per line of a Moving AI scenario file."""
    import numpy as np

    from .scen_run import run_scen
    from .world.scenario import ScenarioError

    if args.scenario is not None or args.network is not None:
        print("wavewarp: --scen takes no SCENARIO and no --network", file=sys.stderr)
        return EXIT_BAD_INPUT
    device, status = _seed_and_device(args)
    if status is not None:
        return status
    out = args.out if args.out is not None else Path("runs") / args.scen.stem
    echo = (lambda *a: None) if args.quiet else print
    try:
        rows = run_scen(args.scen, args.bucket, out, device, 1 if args.seed is None else args.seed, echo=echo)
    except ScenarioError as e:
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        print(f"wavewarp: --out: cannot write into {out}: {e.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    reached = [r for r in rows if r["outcome"] == "reached"]
    if not args.quiet:
        ratios = [r["ratio"] for r in reached if r["ratio"] is not None]
        tail = f"; path / optimal mean {np.mean(ratios):.3f}, max {max(ratios):.3f}" if ratios else ""
        print(f"{args.scen.name}: {len(reached)}/{len(rows)} reached{tail}; results in {out / 'scen.csv'}")
    return EXIT_OK if reached else EXIT_NOT_REACHED


def cmd_run(args) -> int:
    if args.scen is not None:
        return cmd_scen(args)
    scenario, device, status = _scenario_and_device(args)
    if status is not None:
        return status
    if not args.quiet:
        for w in scenario.warnings():
            print(f"wavewarp: warning: {scenario.source}: {w}", file=sys.stderr)
        if scenario.cell_note:
            print(f"{scenario.name}: {scenario.cell_note}")

    from .outputs.run_dir import clear_outputs, write_outputs
    from .planner import Planner
    from .outputs.progress import Progress
    from .outputs.recorder import NullRecorder, RerunRecorder

    from . import interrupt
    from .errors import PlanningError
    import dataclasses

    try:
        options = dataclasses.replace(scenario.record, **parse_record_options(args.record, scenario.record))
    except ValueError as e:
        print(f"wavewarp: --record: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    cells = None
    if args.network is not None:
        from .api import check_network, saved_cells

        try:
            check_network(args.network, scenario, scenario.seed if args.seed is None else args.seed)
            cells = saved_cells(args.network)
        except NETWORK_ERRORS as e:
            print(f"wavewarp: --network: {network_problem(args.network, e)}", file=sys.stderr)
            return EXIT_BAD_INPUT
    out = args.out if args.out is not None else Path("runs") / scenario.name
    if not _made(out):
        return EXIT_BAD_INPUT
    clear_outputs(out, keep=(args.network,) if args.network is not None else ())
    recorder = NullRecorder() if args.no_record else RerunRecorder(out / "recording.rrd", options=options,
                                                                   spawn=args.spawn)
    progress = Progress(enabled=False if args.quiet else None)
    planner = None
    try:
        planner = Planner(scenario, device=device, seed=args.seed, recorder=recorder, progress=progress, cells=cells,
                          spikes=args.spikes or options.spikes_npz)
        if not args.quiet:
            from .outputs.run_report import change_line

            planner.on_change = lambda report: progress.write(f"{scenario.name}: {change_line(report)}")
        if args.network is not None:
            from .api import install_network

            install_network(planner, args.network)
            result = planner.plan()
        else:
            result = planner.run()
        recorder.close()
    except interrupt.Interrupted:
        # the step in flight finished; keep what was recorded as a complete file
        step = planner.sheet.step_index if planner is not None else 0
        if planner is not None:
            planner.sheet.drain()
        recorder.close()
        progress.close()
        kept = ("nothing was written" if args.no_record else
                f"the recording up to step {step} is in {out / 'recording.rrd'}; nothing else was written")
        print(f"\nwavewarp: interrupted ({interrupt.signal_name()}) at step {step}; {kept}", file=sys.stderr)
        return interrupt.exit_status()
    except PlanningError as e:
        recorder.abort()
        print(f"wavewarp: {e}", file=sys.stderr)
        return EXIT_CANNOT_GO_ON
    except BaseException:
        recorder.abort()
        raise
    network = None
    if options.network:
        from .api import PlanningNetwork
        from .outputs.run_dir import NETWORK_NAME

        try:
            PlanningNetwork(planner).save(out / NETWORK_NAME)
            network = NETWORK_NAME
        except ValueError as e:  # a network that cannot be saved yet: the run stands without it
            print(f"wavewarp: warning: no {NETWORK_NAME}: {e}", file=sys.stderr)
    summary = write_outputs(out, result, network)
    if planner.spikes is not None:
        from .outputs.run_dir import write_spikes

        write_spikes(out, planner.spikes.arrays(), planner.cells.count, options.rate_bin_ms)
    if args.figures:
        from .outputs.figures import render_run

        render_run(scenario.arena, out, out / "figures", sources=result.wave.source_cells)
    reached = sum(t.outcome == "reached" for t in result.trials)
    if not args.quiet:
        from .outputs.run_report import trial_lines, wall_line, wave_line

        print(f"{scenario.name}: {reached}/{len(result.trials)} trials reached a target; outputs in {out}")
        print(f"  {wave_line(summary)}")
        for line in trial_lines(summary):
            print(f"  {line}")
        print(f"  {wall_line(summary)}")
        if network is not None and args.network is None:
            print(f"plan again without exploring: wavewarp run SCENARIO --network {out / network}")
    report_health(result, reached)
    return EXIT_OK if reached else EXIT_NOT_REACHED


def report_health(result, reached: int) -> None:
    """The wave's problems on stderr, one line each (wavewarp/phases/health.py), whatever --quiet
    says; a plan that reached no target says so even when every wave was healthy."""
    problems = result.health_problems()
    for p in problems:
        print(f"wavewarp: {p['message']}", file=sys.stderr)
    if not reached and not problems:
        from .phases.health import HEALTH_SECTION

        print(f"wavewarp: {result.scenario.name}: no trial reached a target, though every wave was healthy (it "
              f"swept no sheet, did not die and started no extra source): the trials failed, not the wave; read "
              f"{HEALTH_SECTION}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
