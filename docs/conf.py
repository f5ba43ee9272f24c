"""Sphinx configuration of wavewarp's docs: MyST Markdown pages, the tutorial notebook
(myst-nb, shown as committed: the test suite executes it), the API reference from the
docstrings, and the CLI reference written from the argument parser at every build.

  sphinx-build -W --keep-going -n -b html docs docs/_build/html
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

project = "wavewarp"
author = "the wavewarp authors"
copyright = "2026, the wavewarp authors"

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.viewcode"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "*.png"]
html_theme = "furo"
html_title = "wavewarp"
myst_heading_anchors = 4
myst_enable_extensions = ["dollarmath", "colon_fence"]
nb_execution_mode = "off"  # the suite runs the tutorial (tests/test_docs.py); the build only shows it
autodoc_typehints = "description"
autodoc_member_order = "bysource"
autodoc_default_options = {"undoc-members": False, "show-inheritance": False}
nitpicky = True
# names from outside the package that the docstrings' type hints use; no intersphinx: the build
# needs no network
nitpick_ignore_regex = [
    ("py:class", r"(np|numpy|wp|warp|argparse|pathlib|collections\.abc|typing|dataclasses)\..*"),
    ("py:class", r"(ndarray|Path|Callable|Iterable|Iterator|Sequence|Mapping|Any|optional|array|NDArray)"),
    ("py:class", r"wavewarp\..*"),  # internal types the API page does not document
    ("py:class", r"Planner"),  # PlanningNetwork's constructor: wavewarp.build and wavewarp.load make one
]


def _write_cli_page(app) -> None:
    from wavewarp.cli_reference import write

    write(Path(app.srcdir) / "cli.md")


def setup(app):
    app.connect("builder-inited", _write_cli_page)
