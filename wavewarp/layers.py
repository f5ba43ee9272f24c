"""The package's wings, lowest first: what each holds and what it may import.

A module may import from its own wing and from any wing below it, never from one above, and no
module may import itself through others (no circle). `tests/test_layout.py` reads every
module's imports, those inside functions too, and checks them against this table; the README's
Layout section shows it. A module belongs to the wing of the longest prefix of its name below.
"""

from __future__ import annotations

WINGS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("kernels", ("wavewarp.kernels",),
     "Warp kernels only (the top-level kernels/ folder): neuron, synapse, STDP, inhibition, navigation, SVF"),
    ("base", ("wavewarp.errors", "wavewarp.version", "wavewarp.layers"),
     "the errors a run reports, the version, this table"),
    ("model", ("wavewarp.model",),
     "parameters and their ranges, network (fixed) and state (changing), the stepper and sheet, the spikes it "
     "hands out, sizes, device"),
    ("world", ("wavewarp.world",),
     "arenas, maps and their generators, place-cell positions, costly regions, scenarios and their checks, the "
     "record options a scenario declares, .scen files"),
    ("reference", ("wavewarp.reference",),
     "the independent references: geodesics (polygon and grid), accuracy and evaluation, queries, the synapse "
     "graph, generated arenas"),
    ("phases", ("wavewarp.phases",),
     "explore, wave, navigate and what is read from the wave (basins, front, SVF, crosstalk, cost calibration), "
     "the plan's result"),
    ("outputs", ("wavewarp.outputs",),
     "the run directory (summary.json, svf.npz, spikes.npz), the Rerun recorder, figures, progress, provenance"),
    ("top", ("wavewarp.experiments", "wavewarp"),
     "the planner, the API, the CLI and its commands (compare, sweep, bench, scen runs), experiments, and the "
     "public re-exports wavewarp.params and wavewarp.scenario"),
)
"""(name, module prefixes, what it holds), lowest first."""

NAMES = tuple(name for name, _, _ in WINGS)


def wing_of(module: str) -> str | None:
    """The wing of a module by its dotted name (None: not part of wavewarp)."""
    best, length = None, -1
    for name, prefixes, _ in WINGS:
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > length:
                best, length = name, len(p)
    return best


def may_import(importer: str, imported: str) -> bool:
    """Whether module `importer` may import module `imported`: the same wing or one below."""
    a, b = wing_of(importer), wing_of(imported)
    return b is None or (a is not None and NAMES.index(b) <= NAMES.index(a))
