"""Occupancy maps from files: Moving AI `.map` and ROS map_server YAML with a PGM or PNG image.

Every loader returns an `OccupancyGrid` whose rows are in file order (row 0 is the first row of
the file, the top of the map), and every problem is one `ScenarioError` naming the file, the
place in it and the problem, as scenario files do. The convention that places the grid in the
world lives in `wavewarp.world.map_arena`.

Formats:
- Moving AI: `type octile`, `height H`, `width W`, `map`, then H rows of W characters; `.` and
  `G` are free, `@`, `O`, `T`, `S` and `W` are blocked.
- ROS map_server: a YAML with `image`, `resolution`, `origin` [x, y, yaw], `negate`,
  `occupied_thresh`, `free_thresh` (and optionally `mode`). A pixel of mean grey value v (0-255)
  has occupancy p = (255 - v) / 255, or v / 255 with `negate`; it is free when p < free_thresh.
  Occupied (p > occupied_thresh) and unknown cells (between) are obstacles. PGM (P2, P5) is read
  here; PNG needs Pillow, which matplotlib already brings.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .validation import ScenarioError, one_line

MAP_FILE_LIMIT = 64_000_000
"""Bytes of a map file (a 4096 x 4096 .map is ~17 MB, its 8-bit PGM ~17 MB)."""
MAP_CELL_LIMIT = 4096 * 4096
"""Cells of a map: its rasters and their labels stay a few hundred MB at most."""
FREE_CHARS = frozenset(".G")
BLOCKED_CHARS = frozenset("@OTSW")


@dataclass(frozen=True)
class OccupancyGrid:
    """A map as it is in its file."""

    free: np.ndarray
    """[H, W] bool, True where the cell is free; row 0 is the first row of the file."""
    resolution: float
    """World units per cell."""
    origin: tuple[float, float]
    """World position of the lower-left corner of the map (the last row's first cell)."""
    units: str | None = None
    """What a world unit is: "m" for a ROS map (map_server's resolution is metres per pixel),
    "cells" for a Moving AI map at its own scale (its file has none), None when unnamed."""
    unknown: np.ndarray | None = None
    """[H, W] bool, True where a ROS map's pixel is neither free nor occupied (None: no such
    pixels are told apart). Unknown cells are obstacles; this only names them in messages."""

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    def state(self, row: int, col: int) -> str:
        """"free", "blocked", "unknown" or "off the map", of the cell at (row in the file, column)."""
        h, w = self.free.shape
        if not (0 <= row < h and 0 <= col < w):
            return "off the map"
        if self.free[row, col]:
            return "free"
        return "unknown" if self.unknown is not None and self.unknown[row, col] else "blocked"


def read_map(path: str | Path, resolution: float | None = None) -> OccupancyGrid:
    """The occupancy grid of a Moving AI `.map` or a ROS `.yaml`; `resolution` replaces the
    file's own (1 for `.map`; a Moving AI map at another scale has no named unit)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".map":
        grid = read_movingai(path)
    elif suffix in (".yaml", ".yml"):
        grid = read_ros(path)
    else:
        raise ScenarioError(str(path), "", "unknown map format: expected a Moving AI .map or a ROS .yaml")
    if resolution is not None:
        units = None if grid.units == "cells" and float(resolution) != 1.0 else grid.units
        grid = dataclasses.replace(grid, resolution=float(resolution), units=units)
    return grid


def read_bytes(path: Path) -> bytes:
    try:
        if not path.is_file():
            raise ScenarioError(str(path), "", "no such map file")
        size = path.stat().st_size
        if size > MAP_FILE_LIMIT:
            raise ScenarioError(str(path), "", f"too large for a map ({size} bytes; at most {MAP_FILE_LIMIT})")
        return path.read_bytes()
    except OSError as e:
        raise ScenarioError(str(path), "", f"cannot read: {e.strerror or e}") from None


def check_size(source: str, key: str, height: int, width: int) -> None:
    if height < 1 or width < 1:
        raise ScenarioError(source, key, f"a map must have at least one row and one column, not {height} x {width}")
    if height * width > MAP_CELL_LIMIT:
        raise ScenarioError(source, key, f"{height} x {width} cells is too large a map (at most {MAP_CELL_LIMIT} cells)")


def read_text(path: Path, encoding: str) -> str:
    """A map's text file, or a one-line error naming the first byte that is not `encoding`."""
    try:
        return read_bytes(path).decode(encoding)
    except UnicodeDecodeError as e:
        raise ScenarioError(str(path), "", f"not {'ASCII' if encoding == 'ascii' else 'UTF-8'} text (byte {e.start})") from None


# ---- Moving AI ---------------------------------------------------------------------------------
def read_movingai(path: Path) -> OccupancyGrid:
    source = str(path)
    text = read_text(path, "ascii")
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    header: dict[str, str] = {}
    for key in ("type", "height", "width", "map"):
        at = len(header)
        line = lines[at].strip() if at < len(lines) else ""
        word, _, value = line.partition(" ")
        if word != key:
            found = f"'{one_line(line, 40)}'" if line else "nothing"
            raise ScenarioError(source, f"line {at + 1}", f"missing header: expected '{key}', found {found}")
        header[key] = value.strip()
    if header["type"] != "octile":
        raise ScenarioError(source, "type", f"must be 'octile', not '{one_line(header['type'], 40)}'")
    if header["map"]:
        raise ScenarioError(source, "map", "the 'map' line takes no value")
    size = {}
    for key in ("height", "width"):
        v = header[key]
        if not v.isdigit() or len(v) > 9:
            raise ScenarioError(source, key, f"must be a positive integer, not '{one_line(v, 40)}'")
        size[key] = int(v)
    height, width = size["height"], size["width"]
    check_size(source, "height", height, width)
    rows = lines[4:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise ScenarioError(source, "map", f"has {len(rows)} rows; height says {height}")
    free = np.zeros((height, width), dtype=bool)
    for r, row in enumerate(rows):
        row = row.rstrip(" \t")
        if len(row) != width:
            raise ScenarioError(source, f"line {r + 5}", f"row {r} has {len(row)} cells; width says {width}")
        chars = set(row)
        unknown = chars - FREE_CHARS - BLOCKED_CHARS
        if unknown:
            c = min(unknown)
            raise ScenarioError(source, f"line {r + 5}", f"unknown cell '{one_line(c, 8)}' in row {r}, column "
                                f"{row.index(c)} (free: . G; blocked: @ O T S W)")
        codes = np.frombuffer(row.encode("ascii"), dtype=np.uint8)
        free[r] = (codes == ord(".")) | (codes == ord("G"))
    return OccupancyGrid(free, 1.0, (0.0, 0.0), "cells")


def write_movingai(path: Path, free: np.ndarray) -> None:
    """Write a grid as a Moving AI .map (free '.', blocked '@')."""
    h, w = free.shape
    rows = ["".join("." if f else "@" for f in row) for row in free]
    Path(path).write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n", encoding="ascii")


# ---- ROS map_server ----------------------------------------------------------------------------
ROS_GREY = {"free": 254, "occupied": 0, "unknown": 205}
"""The grey values map_server's map_saver writes (trinary, negate 0)."""
ROS_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
ROS_KEYS = (*ROS_REQUIRED, "mode")


def read_ros(path: Path) -> OccupancyGrid:
    source = str(path)
    text = read_text(path, "utf-8")
    meta = parse_flat_yaml(text, source)
    for key in meta:
        if key not in ROS_KEYS:
            near = difflib.get_close_matches(key[:100], ROS_KEYS, n=1)
            raise ScenarioError(source, key, "unknown key" + (f"; did you mean '{near[0]}'?" if near else ""))
    for key in ROS_REQUIRED:
        if key not in meta:
            raise ScenarioError(source, key, "missing")
    image = meta["image"]
    if not isinstance(image, str) or not image:
        raise ScenarioError(source, "image", "must be the image's file name")
    resolution = ros_number(meta, "resolution", source)
    if not 0 < resolution <= 1e6:
        raise ScenarioError(source, "resolution", "must be positive (world units per cell, at most 1e6)")
    origin = meta["origin"]
    if not isinstance(origin, list) or len(origin) != 3 or not all(is_number(v) for v in origin):
        raise ScenarioError(source, "origin", "must be [x, y, yaw]")
    if not all(math.isfinite(v) and abs(v) <= 1e6 for v in origin):
        raise ScenarioError(source, "origin", "must be finite and at most 1e6 in magnitude")
    if origin[2] != 0:
        raise ScenarioError(source, "origin", "a rotated map (yaw != 0) is not supported")
    negate = meta["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise ScenarioError(source, "negate", "must be 0 or 1")
    occupied = ros_number(meta, "occupied_thresh", source)
    free_thresh = ros_number(meta, "free_thresh", source)
    if not 0 <= free_thresh <= occupied <= 1:
        raise ScenarioError(source, "free_thresh", "must satisfy 0 <= free_thresh <= occupied_thresh <= 1")
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise ScenarioError(source, "mode", f"must be trinary or scale, not '{one_line(mode, 40)}'")
    image_path = (path.parent / image) if not Path(image).is_absolute() else Path(image)
    if not image_path.is_file():
        raise ScenarioError(source, "image", f"no such image: {image_path}")
    grey = read_image(image_path)
    check_size(str(image_path), "", *grey.shape)
    occupancy = grey / 255.0 if negate else (255.0 - grey) / 255.0
    free = occupancy < free_thresh
    return OccupancyGrid(free, resolution, (float(origin[0]), float(origin[1])), "m",
                         unknown=~free & (occupancy <= occupied))


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def ros_number(meta: dict, key: str, source: str) -> float:
    v = meta[key]
    if not is_number(v) or not math.isfinite(v):
        raise ScenarioError(source, key, "must be a number")
    return float(v)


def parse_flat_yaml(text: str, source: str) -> dict:
    """The `key: value` lines of a map_server YAML (numbers, strings, flow lists of numbers)."""
    out: dict = {}
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.split(" #")[0].rstrip() if not raw.lstrip().startswith("#") else ""
        if not line.strip():
            continue
        key, sep, value = line.partition(":")
        key = key.strip()
        if not sep or not key or raw[:1].isspace():
            raise ScenarioError(source, f"line {n}", "expected 'key: value'")
        if key in out:
            raise ScenarioError(source, key, "given twice")
        out[key] = yaml_value(value.strip(), source, key)
    return out


def yaml_value(v: str, source: str, key: str):
    if v.startswith("[") and v.endswith("]"):
        parts = [p.strip() for p in v[1:-1].split(",")] if v[1:-1].strip() else []
        return [yaml_value(p, source, key) for p in parts]
    if len(v) >= 2 and v[0] == v[-1] and v[0] in "'\"":
        return v[1:-1]
    for kind in (int, float):
        try:
            return kind(v)
        except ValueError:
            pass
    return v


def read_image(path: Path) -> np.ndarray:
    """[H, W] float grey values 0-255 (the mean of the colour channels), first row on top."""
    if path.suffix.lower() == ".pgm":
        return read_pgm(path)
    try:
        from PIL import Image
    except ImportError:
        raise ScenarioError(str(path), "", "reading this image needs Pillow (pip install pillow), or use a PGM")
    data = read_bytes(path)
    import io

    try:
        with Image.open(io.BytesIO(data)) as im:
            if im.width * im.height > MAP_CELL_LIMIT:
                raise ScenarioError(str(path), "", f"{im.height} x {im.width} pixels is too large a map "
                                                   f"(at most {MAP_CELL_LIMIT} cells)")
            if im.mode in ("I;16", "I;16B", "I", "F"):
                a = np.asarray(im, dtype=np.float64)
                peak = 65535.0 if im.mode.startswith("I;16") else max(float(a.max()), 1.0)
                return a * (255.0 / peak)
            im = im.convert("RGBA" if "A" in im.mode or im.mode == "P" else "RGB")
            a = np.asarray(im, dtype=np.float64)
    except ScenarioError:
        raise
    except Exception as e:  # a broken image is one line, whatever Pillow raises
        raise ScenarioError(str(path), "", f"not a readable image ({type(e).__name__}: {one_line(e, 200)})") from None
    return a[..., :3].mean(axis=-1)


def read_pgm(path: Path) -> np.ndarray:
    """[H, W] float grey values scaled to 0-255 of a PGM, plain (P2) or binary (P5)."""
    source = str(path)
    data = read_bytes(path)
    fields, at = [], 0
    while len(fields) < 4:  # magic, width, height, maxval, with '#' comments between
        while at < len(data) and data[at:at + 1].isspace():
            at += 1
        if at < len(data) and data[at:at + 1] == b"#":
            while at < len(data) and data[at:at + 1] not in (b"\n", b"\r"):
                at += 1
            continue
        start = at
        while at < len(data) and not data[at:at + 1].isspace() and data[at:at + 1] != b"#":
            at += 1
        if start == at:
            raise ScenarioError(source, "header", "missing header: a PGM starts with P2 or P5, width, height, maxval")
        fields.append(data[start:at])
    magic = fields[0]
    if magic not in (b"P2", b"P5"):
        raise ScenarioError(source, "header", f"not a PGM (starts with {one_line(magic[:8], 20)}; expected P2 or P5)")
    try:
        width, height, maxval = (int(f) for f in fields[1:])
    except ValueError:
        raise ScenarioError(source, "header", "width, height and maxval must be integers") from None
    if not 0 < maxval < 65536:
        raise ScenarioError(source, "header", f"maxval must be 1 to 65535, not {maxval}")
    check_size(source, "header", height, width)
    if magic == b"P5":
        body = data[at + 1:]
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        need = width * height * dtype.itemsize
        if len(body) < need:
            raise ScenarioError(source, "pixels", f"has {len(body) // dtype.itemsize} pixels; {width} x {height} "
                                                  f"needs {width * height}")
        values = np.frombuffer(body[:need], dtype=dtype).astype(np.float64)
    else:
        tokens = data[at:].split()
        if len(tokens) != width * height:
            raise ScenarioError(source, "pixels", f"has {len(tokens)} pixels; {width} x {height} needs "
                                                  f"{width * height}")
        try:
            values = np.array([int(t) for t in tokens], dtype=np.float64)
        except ValueError:
            raise ScenarioError(source, "pixels", "every pixel of a P2 PGM must be an integer") from None
    if values.max(initial=0) > maxval:
        raise ScenarioError(source, "pixels", f"a pixel exceeds maxval {maxval}")
    return values.reshape(height, width) * (255.0 / maxval)


def write_ros(path: Path, free: np.ndarray, resolution: float, origin=(0.0, 0.0), unknown: np.ndarray | None = None) -> None:
    """Write a grid as a ROS map: `path` (.yaml) and its binary PGM beside it, with map_saver's
    grey values (free 254, occupied 0, unknown 205 where `unknown` is True) and thresholds."""
    path = Path(path)
    h, w = free.shape
    grey = np.where(free, ROS_GREY["free"], ROS_GREY["occupied"]).astype(np.uint8)
    if unknown is not None:
        grey[unknown & ~free] = ROS_GREY["unknown"]
    image = path.with_suffix(".pgm")
    image.write_bytes(f"P5\n{w} {h}\n255\n".encode("ascii") + grey.tobytes())
    path.write_text(f"image: {image.name}\nresolution: {resolution}\norigin: [{origin[0]}, {origin[1]}, 0.0]\n"
                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", encoding="utf-8")
