"""Fuzz the scenario loader through the CLI: several hundred mutated scenario files (deleted keys,
wrong types, huge, negative and non-finite numbers, broken polygons, positions outside free
space, unknown keys, duplicated tables, flipped and truncated bytes, non-UTF-8 text).

Every one must be a clear error (exit status 2, exactly one line "wavewarp: FILE: ...") or a valid
scenario (exit status 0), with no traceback, no Python warning and no hang. A few accepted mutants
of the tiny scenario then go through a real `wavewarp run`. Deterministic: fixed seeds.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime
import json
import math
import random
import re
import subprocess
import sys
import time
import tomllib
import typing
import warnings
from pathlib import Path

import pytest

from wavewarp.cli import main
from wavewarp.model.params import GROUPS, ModelParameters
from wavewarp.world.scenario import builtin_names, builtin_text

DATA = Path(__file__).parent / "data"
SEED = 20130611
MUTANTS = 480
CHECK_SECONDS = 5.0
RUNS = 3

MICRO = """name = "micro"
seed = 5
[arena]
free = [[[0, 0], [1, 0], [1, 1], [0, 1]]]
obstacles = [[[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]]]
[[targets]]
position = [0.1, 0.1]
[[starts]]
position = [0.9, 0.9]
[cells]
cell_count = 300
"""


def bases() -> dict[str, str]:
    out = {name: builtin_text(name) for name in builtin_names()}
    out["tiny"] = (DATA / "tiny.toml").read_text(encoding="utf-8")
    out["micro"] = MICRO
    return out


# ---- a small TOML writer (enough for scenario files and their mutants) ----------------------------
BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def key(k: str) -> str:
    return k if BARE.match(k) else json.dumps(k)


def value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (datetime.date, datetime.datetime, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dump(data: dict) -> str:
    lines, tables, arrays = [], [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            lines.append(f"{key(k)} = {value(v)}")
    for k, v in tables:
        lines.append(f"\n[{key(k)}]")
        lines.extend(f"{key(a)} = {value(b)}" for a, b in v.items())
    for k, v in arrays:
        for item in v:
            lines.append(f"\n[[{key(k)}]]")
            lines.extend(f"{key(a)} = {value(b)}" for a, b in item.items())
    return "\n".join(lines) + "\n"


# ---- mutations -------------------------------------------------------------------------------------
def paths(node, prefix=()):
    """Every (path, value) below `node`, depth first."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        yield prefix + (k,), v
        yield from paths(v, prefix + (k,))


def get(node, path):
    for k in path:
        node = node[k]
    return node


def put(node, path, v):
    get(node, path[:-1])[path[-1]] = v


def numbers(data):
    return [p for p, v in paths(data) if isinstance(v, (int, float)) and not isinstance(v, bool)]


def polygons(data) -> list[tuple]:
    arena = data.get("arena")
    if not isinstance(arena, dict):
        return []
    return [(group, i) for group in ("free", "obstacles") if isinstance(arena.get(group), list)
            for i in range(len(arena[group])) if isinstance(arena[group][i], list)]


def bbox(data):
    try:
        pts = [p for poly in data["arena"]["free"] for p in poly]
        xs, ys = [float(p[0]) for p in pts], [float(p[1]) for p in pts]
        return min(xs), min(ys), max(xs), max(ys)
    except (KeyError, TypeError, ValueError, IndexError):
        return 0.0, 0.0, 1.0, 1.0


ODD_VALUES = ["text", "", True, False, [], {}, 7, -3, 2.5, [1, 2, 3], [[1, 2]], {"a": 1}, datetime.date(2020, 1, 1),
              [[0, 0], [1, 0]], "1.0", ["a", "b"]]
HUGE = [1e300, -1e300, 10**30, -(10**30), 2**63, 2**64 + 1, 1e-320, 1e12, 1e13, -1e12]


def m_delete(r, d):
    p = r.choice([p for p, _ in paths(d) if isinstance(get(d, p[:-1]), dict)])
    del get(d, p[:-1])[p[-1]]
    return "delete"


def m_wrong_type(r, d):
    p = r.choice([p for p, _ in paths(d)])
    put(d, p, copy.deepcopy(r.choice(ODD_VALUES)))
    return "wrong_type"


def m_huge(r, d):
    put(d, r.choice(numbers(d)), r.choice(HUGE))
    return "huge"


def m_negative(r, d):
    p = r.choice(numbers(d))
    v = get(d, p)
    put(d, p, -abs(v) if v else -1)
    return "negative"


def m_nonfinite(r, d):
    put(d, r.choice(numbers(d)), r.choice([math.nan, math.inf, -math.inf]))
    return "nonfinite"


def m_zero(r, d):
    p = r.choice(numbers(d))
    put(d, p, 0 if isinstance(get(d, p), int) else 0.0)
    return "zero"


def m_polygon(r, d):
    polys = polygons(d)
    if not polys:
        return m_wrong_type(r, d)
    group, i = r.choice(polys)
    poly = d["arena"][group][i]
    x0, y0, x1, y1 = bbox(d)
    how = r.choice(["few", "swap", "dup_next", "dup_far", "collinear", "empty", "flat", "deep", "many", "three",
                    "reverse", "close", "tiny", "far", "spike"])
    if how == "few":
        poly[:] = poly[: r.choice([0, 1, 2])]
    elif how == "swap" and len(poly) >= 4:
        a, b = r.sample(range(len(poly)), 2)
        poly[a], poly[b] = poly[b], poly[a]
    elif how == "dup_next":
        k = r.randrange(len(poly))
        poly.insert(k, list(poly[k]))
    elif how == "dup_far" and len(poly) >= 4:
        poly.insert(r.randrange(len(poly)), list(poly[0]))
    elif how == "collinear":
        for p in poly:
            p[1] = poly[0][1]
    elif how == "empty":
        poly.clear()
    elif how == "flat":
        d["arena"][group][i] = [c for p in poly for c in p]
    elif how == "deep":
        d["arena"][group][i] = [[p] for p in poly]
    elif how == "many":
        n = r.choice([501, 700, 1500, 100_000])
        cx, cy, rad = (x0 + x1) / 2, (y0 + y1) / 2, max(x1 - x0, y1 - y0) / 2
        poly[:] = [[cx + rad * math.cos(2 * math.pi * k / n), cy + rad * math.sin(2 * math.pi * k / n)] for k in range(n)]
    elif how == "three":
        poly[r.randrange(len(poly))] = [0.1, 0.2, 0.3]
    elif how == "reverse":
        poly.reverse()
    elif how == "close":
        poly.append(list(poly[0]))
    elif how == "tiny":
        d["arena"][group][i] = [[c * 1e-9 for c in p] for p in poly]
    elif how == "far":
        d["arena"][group][i] = [[c + r.choice([1e5, 1e7, -1e9]) for c in p] for p in poly]
    else:  # a spike back along an edge, or a vertex pulled across the polygon
        k = r.randrange(len(poly))
        poly.insert(k + 1, [(poly[k][0] + poly[(k + 1) % len(poly)][0]) / 2, (poly[k][1] + poly[(k + 1) % len(poly)][1]) / 2])
        poly.insert(k + 1, [r.uniform(x0, x1), r.uniform(y0, y1)])
    return f"polygon:{how}"


def entries(d):
    return [(g, i) for g in ("targets", "starts") if isinstance(d.get(g), list)
            for i in range(len(d[g])) if isinstance(d[g][i], dict)]


def m_move(r, d):
    which = entries(d)
    if not which:
        return m_delete(r, d)
    g, i = r.choice(which)
    x0, y0, x1, y1 = bbox(d)
    how = r.choice(["jitter", "inside_bbox", "outside", "obstacle", "nan", "huge"])
    pos = d[g][i].get("position")
    if how == "jitter" and isinstance(pos, list) and len(pos) == 2 and all(isinstance(c, (int, float)) for c in pos):
        s = 0.02 * max(x1 - x0, y1 - y0)
        new = [pos[0] + r.uniform(-s, s), pos[1] + r.uniform(-s, s)]
    elif how == "outside":
        new = [x1 + r.uniform(0.1, 10) * (x1 - x0 + 1), r.uniform(y0, y1)]
    elif how == "obstacle" and polygons(d) and d["arena"].get("obstacles"):
        ob = d["arena"]["obstacles"][0]
        try:
            new = [sum(p[0] for p in ob) / len(ob), sum(p[1] for p in ob) / len(ob)]
        except (TypeError, ZeroDivisionError, IndexError):
            new = [0.5, 0.5]
    elif how == "nan":
        new = [math.nan, 0.5]
    elif how == "huge":
        new = [1e300, -1e300]
    else:
        how = "inside_bbox"
        new = [r.uniform(x0, x1), r.uniform(y0, y1)]
    d[g][i]["position"] = new
    return f"move:{g}:{how}"


def m_unknown_key(r, d):
    p = r.choice([p for p, _ in paths(d) if isinstance(get(d, p[:-1]), dict) and isinstance(p[-1], str)])
    k = p[-1]
    j = r.randrange(len(k))
    typo = k[:j] + r.choice("aeioux_") + k[j + 1:] if k else "x"
    if typo == k:
        typo = k + "s"
    get(d, p[:-1])[typo] = get(d, p)
    return "unknown_key"


FIELDS = [(g, f.name, f.type) for g in GROUPS for f in dataclasses.fields(getattr(ModelParameters(), g))]
HINTS = {g: typing.get_type_hints(type(getattr(ModelParameters(), g))) for g in GROUPS}


def m_param(r, d):
    group, name, _ = r.choice(FIELDS)
    kind = HINTS[group][name]
    default = getattr(getattr(ModelParameters(), group), name)
    how = r.choice(["scale", "scale", "same", "negative", "zero", "huge", "type"])
    if kind is bool:
        v = r.choice([True, False, 1, "yes"])
    elif kind is str:
        v = r.choice(["spiking", "knn", "supralinear", "linear", "cubic", "", 3])
    elif how == "scale":
        v = default * r.uniform(0.5, 2.0)
        v = max(1, round(v)) if kind is int else v
    elif how == "same":
        v = default
    elif how == "negative":
        v = -abs(default) - 1
    elif how == "zero":
        v = 0 if kind is int else 0.0
    elif how == "huge":
        v = r.choice(HUGE)
    else:
        v = r.choice(["1.0", [1.0], {"v": 1}])
    if not isinstance(d.get(group), dict):
        d[group] = {}
    d[group][name] = v
    return f"param:{group}.{name}:{how}"


def m_add(r, d):
    x0, y0, x1, y1 = bbox(d)
    g = r.choice(["targets", "starts", "reward"])
    if g == "reward":
        which = [(gg, i) for gg, i in entries(d) if gg == "targets"]
        if not which:
            return m_delete(r, d)
        _, i = r.choice(which)
        d["targets"][i]["reward"] = r.choice([0.5, 1.0, 2.0, -1.0, "high", 1e9])
        return "add:reward"
    if not isinstance(d.get(g), list):
        d[g] = []
    d[g].append({"position": [r.uniform(x0, x1), r.uniform(y0, y1)]})
    return f"add:{g}"


def m_empty(r, d):
    d[r.choice(["targets", "starts"])] = []
    return "empty_list"


def m_seed(r, d):
    d["seed"] = r.choice([-5, 0, 2**64, "x", 3.5, 12345, 2**63 - 1, True])
    return "seed"


def m_name(r, d):
    d["name"] = r.choice(["", "   ", "ok-name", "../x", "a/b", 123, "x" * 200, "tab\tname", "fine name"])
    return "name"


def m_description(r, d):
    d["description"] = r.choice(["a valid description", "", 5, ["x"], "line\nbreak"])
    return "description"


STRUCTURAL = [m_delete, m_wrong_type, m_huge, m_negative, m_nonfinite, m_zero, m_polygon, m_polygon, m_move, m_move,
              m_unknown_key, m_param, m_param, m_param, m_add, m_empty, m_seed, m_name, m_description]


# text- and byte-level mutations ----------------------------------------------------------------------
def t_flip(r, b: bytes) -> tuple[str, bytes]:
    b = bytearray(b)
    for _ in range(r.randint(1, 5)):
        b[r.randrange(len(b))] = r.randrange(256)
    return "bytes:flip", bytes(b)


def t_truncate(r, b):
    return "bytes:truncate", b[: r.randrange(len(b))]


def t_non_utf8(r, b):
    k = r.randrange(len(b))
    return "bytes:non_utf8", b[:k] + r.choice([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x80\x80", b"\xfe\xff"]) + b[k:]


def t_control(r, b):
    k = r.randrange(len(b))
    return "bytes:control", r.choice([b"\xef\xbb\xbf" + b, b[:k] + b"\x00" + b[k:], b[:k] + b"\x1b[2J" + b[k:],
                                      b.replace(b"\n", b"\r\n"), b.replace(b"\n", b"\r")])


def t_duplicate_table(r, b):
    text = b.decode()
    headers = re.findall(r"^\[[^\[\]]+\]$", text, flags=re.M)
    extra = r.choice(headers) if headers else "[arena]"
    return "text:duplicate_table", (text + f"\n{extra}\nfree = [[[0, 0], [1, 0], [1, 1]]]\n").encode()


def t_lines(r, b):
    lines = b.decode().splitlines()
    k = r.randrange(len(lines))
    if r.random() < 0.5:
        del lines[k]
        return "text:delete_line", ("\n".join(lines) + "\n").encode()
    lines.insert(k, lines[k])
    return "text:duplicate_line", ("\n".join(lines) + "\n").encode()


def t_garbage(r, b):
    text = b.decode()
    k = r.randrange(len(text))
    junk = "".join(r.choice("[]{}=\"'#,.\\ \n0123456789abcxyz") for _ in range(r.randint(1, 12)))
    return "text:garbage", (text[:k] + junk + text[k:]).encode()


def t_hostile(r, b):
    return "text:hostile", r.choice([
        b"x = " + b"[" * 4000 + b"]" * 4000 + b"\n",
        b"seed = " + b"9" * 5000 + b"\n",
        b"a = {" * 2000 + b"}" * 2000,
        b + b"\n" + b"#" * 1_100_000,
        b"",
        b"\n\n\n",
        b'name = "n"\nseed = 1\n[arena]\nfree = ' + b"[" * 3 + b"0" + b"]" * 3 + b"\n",
        b"[[targets]]\n" * 3000,
        b + b'\n"odd\\nkey\\u001b" = 1\n',
    ])


TEXTUAL = [t_flip, t_flip, t_truncate, t_non_utf8, t_control, t_duplicate_table, t_lines, t_garbage, t_hostile]


def mutant(i: int, base_texts: dict[str, str]) -> tuple[str, list[str], bytes]:
    r = random.Random(SEED * 1000 + i)
    base = sorted(base_texts)[i % len(base_texts)]
    text = base_texts[base]
    kinds = []
    if r.random() < 0.3:
        kind, raw = r.choice(TEXTUAL)(r, text.encode())
        return base, [kind], raw
    data = tomllib.loads(text)
    for _ in range(1 if r.random() < 0.75 else 2):
        mutate = r.choice(STRUCTURAL)
        try:
            kinds.append(mutate(r, data))
        except (TypeError, IndexError, KeyError, ValueError, AttributeError, ZeroDivisionError):
            kinds.append(f"{mutate.__name__[2:]}:partial")  # an earlier mutation left no place for this one
    return base, kinds, dump(data).encode()


def run_candidates(base_text: str, count: int) -> list[tuple[list[str], bytes]]:
    """Mutants of the tiny scenario that change neither cell counts nor durations."""
    out = []
    for i in range(count):
        r = random.Random(SEED * 7 + i)
        data = tomllib.loads(base_text)
        how = [m_seed, m_description, m_move, m_add][i % 4]
        if how is m_move:
            g = r.choice(["targets", "starts"])
            pos = data[g][0]["position"]
            data[g][0]["position"] = [pos[0] + r.uniform(-0.04, 0.04), pos[1] + r.uniform(-0.04, 0.04)]
            kind = f"move:{g}:jitter"
        elif how is m_add:
            data["starts"].append({"position": [r.uniform(0.05, 0.95), r.uniform(0.05, 0.25)]})
            kind = "add:starts"
        else:
            kind = how(r, data)
        out.append(([kind], dump(data).encode()))
    return out


# ---- the fuzz test ---------------------------------------------------------------------------------
SAFE_TO_RUN = re.compile(r"^(move:starts:jitter|move:targets:jitter|seed|description|polygon:reverse|polygon:close|"
                         r"bytes:control)$")


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    base_texts = bases()
    for name, text in base_texts.items():
        assert tomllib.loads(dump(tomllib.loads(text))) == tomllib.loads(text), f"writer breaks {name}"
    cases = []
    for i in range(MUTANTS):
        base, kinds, raw = mutant(i, base_texts)
        path = folder / f"m{i:03d}-{base}.toml"
        path.write_bytes(raw)
        cases.append((i, base, kinds, path))
    return cases


def test_fuzzed_scenarios_through_check(fuzzed, capsys):
    failures, accepted, rejected, slowest = [], [], [], (0.0, None)
    for i, base, kinds, path in fuzzed:
        label = f"#{i} {path.name} {'+'.join(kinds)}"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t = time.perf_counter()
            try:
                rc = main(["check", str(path)])
            except BaseException as e:  # noqa: BLE001 - anything escaping the CLI is a failure
                rc = f"raised {type(e).__name__}: {e}"
            took = time.perf_counter() - t
        out, err = capsys.readouterr()
        slowest = max(slowest, (took, label))
        problems = []
        if rc not in (0, 2):
            problems.append(f"exit {rc}")
        if "Traceback" in out + err:
            problems.append("traceback")
        if caught:
            problems.append(f"warning: {caught[0].message}")
        if took > CHECK_SECONDS:
            problems.append(f"took {took:.1f} s")
        if rc == 2:
            lines = err.splitlines()
            if len(lines) != 1 or not lines[0].startswith("wavewarp: ") or str(path) not in lines[0]:
                problems.append(f"not one clear line: {err!r}")
            elif "unexpected problem" in err:
                problems.append(f"safety net: {err.strip()}")
            rejected.append((i, base, kinds, path))
        elif rc == 0:
            if ": ok: " not in out:
                problems.append(f"no ok line: {out!r}")
            accepted.append((i, base, kinds, path))
        if problems:
            failures.append(f"{label}: {'; '.join(problems)}")
    tried = len(fuzzed)
    with capsys.disabled():
        print(f"\nfuzz: {tried} tried, {len(accepted)} accepted, {len(rejected)} rejected; "
              f"slowest {slowest[0]:.2f} s ({slowest[1]})")
    assert not failures, "\n".join(failures[:20])
    assert tried >= 400
    assert len(rejected) >= 0.2 * tried and len(accepted) >= 0.05 * tried
    kinds_tried = {k.split(":")[0] for _, _, ks, _ in fuzzed for k in ks}
    assert {"delete", "wrong_type", "huge", "negative", "nonfinite", "polygon", "move", "unknown_key", "param",
            "bytes", "text"} <= kinds_tried
    RESULTS["accepted"] = accepted


RESULTS: dict[str, list] = {}


def test_accepted_tiny_mutants_run(fuzzed, tmp_path, capsys):
    """A few accepted mutants of the tiny scenario through a real `wavewarp run`: the fuzz corpus's
    own, topped up with mutants of a family that leaves cell counts and durations alone."""
    safe = [(f"#{i}", kinds, path) for i, base, kinds, path in RESULTS.get("accepted", [])
            if base == "tiny" and all(SAFE_TO_RUN.match(k) for k in kinds)]
    for k, (kinds, raw) in enumerate(run_candidates((DATA / "tiny.toml").read_text(encoding="utf-8"), 12)):
        if len(safe) >= RUNS:
            break
        path = tmp_path / f"run-candidate{k}.toml"
        path.write_bytes(raw)
        if main(["check", str(path)]) == 0:
            safe.append((f"candidate {k}", kinds, path))
    capsys.readouterr()
    assert len(safe) >= RUNS, f"only {len(safe)} accepted mutants of tiny to run"
    for i, kinds, path in safe[:RUNS]:
        out = tmp_path / f"out-{path.stem}"
        t = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "wavewarp", "run", str(path), "--no-record", "--quiet",
                               "--out", str(out)], capture_output=True, text=True, timeout=300)
        with capsys.disabled():
            print(f"\nfuzz run: {i} {'+'.join(kinds)}: exit {proc.returncode} in {time.perf_counter() - t:.1f} s")
        assert proc.returncode in (0, 3), f"{i} {'+'.join(kinds)}: exit {proc.returncode}\n{proc.stderr}"
        assert "Traceback" not in proc.stderr + proc.stdout
        assert (out / "summary.json").is_file()
