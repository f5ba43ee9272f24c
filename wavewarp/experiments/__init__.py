"""`wavewarp experiment NAME [SCENARIO] --out DIR`: studies of the model beyond a single plan.

Each experiment explores its scenario once, plans on that network under the conditions it
compares, and writes NAME.json and NAME.png into DIR:
- reliability: trial-to-trial variability of the wave with and without the oscillation (Fig. 6);
- noise: front diagnostics and navigation success against the noise level, both noise models,
  linear and supralinear summation (Fig. 5);
- stdp: planning as the STDP amplitudes shrink;
- adaptation: the adaptation scaling and the wave's adaptation carried into navigation;
- accuracy: SVF angle errors and path ratios against the geodesic, on several arenas at once
  (`SEVERAL_SCENARIOS`: its `run` takes one Study per scenario, each explored in turn);
- capacity: how many environments a network of N cells holds (it builds its own networks);
- perturbation: anti- against pro-STDP under pushes and noise;
- rehearsal: the clump's rehearsed path against the moving agent's, and with the SVF zeroed;
- refresh: forgetting (Eq. 7's decay) with and without a timed refreshing wave.
"""

from __future__ import annotations

import importlib

NAMES = ("reliability", "noise", "stdp", "adaptation", "accuracy", "capacity", "perturbation", "rehearsal",
         "refresh")


def module(name: str):
    return importlib.import_module(f"{__name__}.{name}")


def add_parsers(sub) -> None:
    """One sub-command per experiment under `wavewarp experiment`."""
    from pathlib import Path

    for name in NAMES:
        m = module(name)
        p = sub.add_parser(name, help=m.__doc__.splitlines()[0].split(": ", 1)[-1])
        if getattr(m, "SEVERAL_SCENARIOS", False):
            p.add_argument("scenario", nargs="*", default=None,
                           help=f"scenarios: .toml files, built-in or generated names (default: "
                                f"{' '.join(m.DEFAULT_SCENARIO)})")
        else:
            p.add_argument("scenario", nargs="?", default=None,
                           help=f"a .toml file or a built-in name (default: {m.DEFAULT_SCENARIO})")
        p.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder for the JSON and the figure")
        p.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: cpu)")
        p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
        p.add_argument("--quiet", action="store_true", help="no progress output")
        m.add_arguments(p)
