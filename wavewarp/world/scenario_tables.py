"""Reading the tables of a decoded TOML scenario: known keys, required values of a type, lists
of bounded length, and the overrides of a parameter group checked against its field's range.
Every problem is one `ScenarioError` that names the key."""

from __future__ import annotations

import dataclasses
import difflib
import typing

from .validation import CHOICES, RANGES, ScenarioError, finite_number, type_name


def check_keys(table: dict, allowed, where: str, source: str) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(str(key)[:100], list(allowed), n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            raise ScenarioError(source, f"{where}.{key}" if where else str(key), "unknown key" + hint)


def require(table: dict, key: str, kind: type, source: str, where: str = ""):
    full = f"{where}.{key}" if where else key
    if key not in table:
        raise ScenarioError(source, full, "missing")
    v = table[key]
    if kind is int and (isinstance(v, bool) or not isinstance(v, int)):
        raise ScenarioError(source, full, f"must be an integer, not {type_name(v)}")
    if kind is not int and not isinstance(v, kind):
        raise ScenarioError(source, full, f"must be {type_name(kind())}, not {type_name(v)}")
    return v


def require_list(table: dict, key: str, where: str, source: str, optional: bool = False,
                 limit: int | None = None) -> list:
    full = f"{where}.{key}" if where else key
    if key not in table:
        if optional:
            return []
        raise ScenarioError(source, full, "missing")
    v = table[key]
    if not isinstance(v, list):
        raise ScenarioError(source, full, f"must be a list, not {type_name(v)}")
    if not v and not optional:
        raise ScenarioError(source, full, "must not be empty")
    if limit is not None and len(v) > limit:
        raise ScenarioError(source, full, f"has {len(v)} entries; at most {limit} are allowed")
    return v


def group_overrides(table, group: str, defaults, source: str) -> dict:
    if not isinstance(table, dict):
        raise ScenarioError(source, group, f"must be a table of parameters, not {type_name(table)}")
    fields = {f.name: f for f in dataclasses.fields(defaults)}
    check_keys(table, tuple(fields), group, source)
    hints = typing.get_type_hints(type(defaults))
    out = {}
    for key, value in table.items():
        full = f"{group}.{key}"
        kind = hints[key]
        if kind is bool:
            if not isinstance(value, bool):
                raise ScenarioError(source, full, f"must be true or false, not {type_name(value)}")
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScenarioError(source, full, f"must be an integer, not {type_name(value)}")
        elif kind is float:
            value = finite_number(value, full, source)
        elif kind is str:
            if not isinstance(value, str):
                raise ScenarioError(source, full, f"must be a string, not {type_name(value)}")
            allowed = CHOICES.get((group, key))
            if allowed and value not in allowed:
                raise ScenarioError(source, full, f"must be one of {', '.join(allowed)}, not '{value}'")
        accepted = RANGES.get((group, key))
        if accepted is not None:
            problem = accepted.problem(value)
            if problem:
                raise ScenarioError(source, full, problem)
        out[key] = value
    return out


def parse_set(items: list[str]) -> dict[str, dict]:
    """{group: {field: value}} from command-line `GROUP.FIELD=VALUE` items, each value read as a
    TOML value (a bare word stays a string). Raises ValueError naming a malformed item."""
    import tomllib

    out: dict[str, dict] = {}
    for item in items:
        key, eq, value = item.partition("=")
        group, dot, field = key.strip().partition(".")
        group, field = group.strip(), field.strip()
        if not eq or not dot or not group or not field:
            raise ValueError(f"--set {item!r}: expected GROUP.FIELD=VALUE")
        if not value.strip():
            raise ValueError(f"--set {item!r}: no value after '='")
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            parsed = value.strip()
        out.setdefault(group, {})[field] = parsed
    return out


def checked_parameters(params, overrides: dict, source: str) -> tuple:
    """(`params` with `overrides` applied, the checked {group: {field: value}}): each value
    checked as a scenario file's is (its type and range, then the ranges that involve several
    parameters)."""
    from ..model.params import GROUPS
    from .validation import check_consistency

    check_keys(overrides, GROUPS, "", source)
    groups = {g: group_overrides(values, g, getattr(params, g), source) for g, values in overrides.items()}
    params = params.replace(**groups)
    check_consistency(params, source)
    return params, groups
