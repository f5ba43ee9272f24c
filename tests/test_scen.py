"""Moving AI scenario files: read and checked line by line, and run as one network per map with
one plan per line."""

import heapq
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wavewarp.world.scen import read_scen
from wavewarp.world.scenario import ScenarioError, builtin_folder

ROOT = Path(__file__).parent.parent
MAP = builtin_folder() / "maps" / "maze-small.map"


def octile(free: np.ndarray, start, goal) -> float:
    """The benchmark's optimal length: 8-connected moves that cut no corner, diagonals sqrt 2
    (inf: not connected; written as 10 in the file)."""
    h, w = free.shape
    dist = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == goal:
            return d
        if d > dist[(x, y)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx, dy) == (0, 0) or not (0 <= nx < w and 0 <= ny < h) or not free[ny, nx]:
                    continue
                if dx and dy and not (free[y, nx] and free[ny, x]):
                    continue
                nd = d + (2**0.5 if dx and dy else 1.0)
                if nd < dist.get((nx, ny), np.inf):
                    dist[(nx, ny)] = nd
                    heapq.heappush(heap, (nd, (nx, ny)))
    return np.inf


def scen_text(problems) -> str:
    from wavewarp.world.maps import read_map

    free = read_map(MAP).free
    lines = ["version 1"]
    for bucket, s, g in problems:
        best = octile(free, s, g)
        best = best if np.isfinite(best) else 10.0
        lines.append("\t".join(str(v) for v in (bucket, "maps/maze-small.map", 34, 34, *s, *g, f"{best:.8f}")))
    return "\n".join(lines) + "\n"


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "maps").mkdir()
    shutil.copy(MAP, tmp_path / "maps" / "maze-small.map")
    return tmp_path


def test_read_and_filter_by_bucket(folder):
    p = folder / "a.scen"
    p.write_text(scen_text([(0, (3, 3), (30, 3)), (1, (3, 30), (12, 13)), (1, (30, 3), (4, 4))]))
    assert [ln.number for ln in read_scen(p)] == [2, 3, 4]
    lines = read_scen(p, bucket=1)
    assert [ln.start for ln in lines] == [(3, 30), (30, 3)] and lines[0].size == (34, 34)


def cli(*args):
    return subprocess.run([sys.executable, "-m", "wavewarp", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=600)


@pytest.mark.parametrize("text, words", [
    ("1\tmaps/maze-small.map\t34\t34\t3\t3\t30\t3\t27.0\n", "missing header"),
    ("version 1\n0\tmaps/maze-small.map\t34\t34\t3\t3\t30\n", "expected 9 fields"),
    ("version 1\n0\tmaps/maze-small.map\t34\t34\t3\tx\t30\t3\t27.0\n", "not a number"),
    ("version 1\n0\tmaps/none.map\t34\t34\t3\t3\t30\t3\t27.0\n", "no such map"),
    ("version 1\n0\tmaps/maze-small.map\t30\t34\t3\t3\t30\t3\t27.0\n", "says the map is 30 x 34"),
    ("version 1\n0\tmaps/maze-small.map\t34\t34\t0\t0\t30\t3\t27.0\n", "start (0, 0) is not a free cell"),
    ("version 1\n7\tmaps/maze-small.map\t34\t34\t3\t3\t30\t3\t27.0\n", "no problem to run in bucket 0"),
])
def test_bad_scen_files_exit_2(folder, text, words):
    p = folder / "bad.scen"
    p.write_text(text)
    r = cli("run", "--scen", str(p), "--bucket", "0", "--out", str(folder / "out"), "--quiet")
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and words in r.stderr and "Traceback" not in r.stderr


def test_a_plan_per_line(folder):
    p = folder / "maze.scen"
    p.write_text(scen_text([(0, (3, 3), (30, 3)), (1, (3, 30), (12, 13)), (1, (30, 3), (4, 4)),
                            (1, (20, 28), (4, 4))]))  # the last start is in the sealed block
    r = cli("run", "--scen", str(p), "--bucket", "1", "--out", str(folder / "out"))
    assert r.returncode == 0, r.stderr
    rows = json.loads((folder / "out" / "scen.json").read_text())["lines"]
    assert [row["line"] for row in rows] == [3, 4, 5]
    assert [row["outcome"] for row in rows] == ["reached", "reached", "unreachable"]
    assert all(0.7 < row["ratio"] < 1.5 for row in rows[:2]), [(r["ratio"], r["optimal"], r["path_length"]) for r in rows]
    assert (folder / "out" / "scen.csv").read_text().count("\n") == 4
    assert "2/3 reached" in r.stdout
