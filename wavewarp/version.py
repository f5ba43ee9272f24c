"""The package's version (pyproject.toml's), apart from everything else so that any module may
read it: `wavewarp.__version__` re-exports it."""

__version__ = "0.1.0"
