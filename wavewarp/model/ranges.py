"""Accepted values of a numeric parameter, kept in the parameter's own dataclass field.

A field is declared `dt: float = param(0.2, Range(0.001, 1.0, note="ms"))`: its default and its
range sit together, above its docstring, and are written nowhere else. `wavewarp.world.validation`
reads the ranges from the fields (`ranges_of`), so a new field is checked as soon as it has one.
This module imports nothing of wavewarp, so `params` and `validation` can both use it.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

RANGE = "range"
"""The key of a field's range in its metadata."""
TIME_CONSTANT_LIMIT = 1e6
"""Largest time constant accepted, ms (1000 s)."""


class Range(NamedTuple):
    """Accepted values of a parameter: lo..hi, each end open or closed; `note` says why or in
    what unit, `text` replaces the default message."""

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    note: str = ""
    text: str = ""

    def problem(self, v) -> str | None:
        low = v < self.lo or (self.lo_open and v == self.lo)
        high = v > self.hi or (self.hi_open and v == self.hi)
        if not (low or high):
            return None
        if self.text:
            return self.text
        if low:
            if self.lo == 0:
                return "must be positive" if self.lo_open else "must not be negative"
            return f"must be {'above' if self.lo_open else 'at least'} {self.lo:g}"
        return f"must be {'below' if self.hi_open else 'at most'} {self.hi:g}" + (f" ({self.note})" if self.note else "")


def positive(hi: float, note: str = "") -> Range:
    """0 < value <= hi."""
    return Range(0.0, hi, True, False, note)


def non_negative(hi: float, note: str = "") -> Range:
    """0 <= value <= hi."""
    return Range(0.0, hi, False, False, note)


def param(default, accepted: Range):
    """A dataclass field with its default and the range a scenario may set it to."""
    return dataclasses.field(default=default, metadata={RANGE: accepted})


def range_of(f: dataclasses.Field) -> Range | None:
    """The range declared on a field, or None (a flag or a choice)."""
    return f.metadata.get(RANGE)


def ranges_of(cls) -> dict[str, Range]:
    """Field name -> range, for the fields of dataclass `cls` that declare one."""
    return {f.name: range_of(f) for f in dataclasses.fields(cls) if range_of(f) is not None}
