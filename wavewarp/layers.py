"""The package's wings, lowest first, and what each may import.

A module may import from its own wing and from any wing below it, never from one above, and no
module may import itself through others (no circle). `tests/test_layout.py` reads every
module's imports, those inside functions too, and checks them against this table; docs/layout.md
shows it. A module belongs to the wing of the longest prefix of its name below.
"""

from __future__ import annotations

WINGS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("kernels", ("wavewarp.kernels",)),  # the top-level kernels/ folder: Warp code only
    ("base", ("wavewarp.errors", "wavewarp.version", "wavewarp.layers")),
    ("model", ("wavewarp.model",)),
    ("world", ("wavewarp.world",)),
    ("reference", ("wavewarp.reference",)),
    ("phases", ("wavewarp.phases",)),
    ("outputs", ("wavewarp.outputs",)),
    ("top", ("wavewarp.experiments", "wavewarp")),  # wavewarp/*.py and the experiments
)
"""(name, module prefixes), lowest first. What each wing holds is in its package's docstring
(wavewarp/model/__init__.py, ...) and in the table of docs/layout.md."""

NAMES = tuple(name for name, _ in WINGS)


def wing_of(module: str) -> str | None:
    """The wing of a module by its dotted name (None: not part of wavewarp)."""
    best, length = None, -1
    for name, prefixes in WINGS:
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > length:
                best, length = name, len(p)
    return best


def may_import(importer: str, imported: str) -> bool:
    """Whether module `importer` may import module `imported`: the same wing or one below."""
    a, b = wing_of(importer), wing_of(imported)
    return b is None or (a is not None and NAMES.index(b) <= NAMES.index(a))
