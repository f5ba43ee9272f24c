"""Map loaders: each format round-trips free and occupied cells exactly, and bad maps are one-line
errors that name the file and the place in it."""

from pathlib import Path

import numpy as np
import pytest

from wavewarp.world.maps import read_map
from wavewarp.world.validation import ScenarioError

DATA = Path(__file__).parent / "data"

# a hand-written map: every free and blocked character, one row of each kind
ROWS = ["@@@@@@", "@..G.@", "@.@T.@", "@.OS.@", "@..W.@", "@@@@@@"]
FREE = np.array([[c in ".G" for c in row] for row in ROWS])


def movingai(rows, height=None, width=None, header=None) -> str:
    h = len(rows) if height is None else height
    w = len(rows[0]) if width is None else width
    head = header if header is not None else f"type octile\nheight {h}\nwidth {w}\nmap\n"
    return head + "\n".join(rows) + "\n"


def test_movingai_round_trip(tmp_path):
    p = tmp_path / "m.map"
    p.write_text(movingai(ROWS))
    g = read_map(p)
    assert g.free.shape == (6, 6) and g.resolution == 1.0 and g.origin == (0.0, 0.0)
    np.testing.assert_array_equal(g.free, FREE)
    assert read_map(p, resolution=0.5).resolution == 0.5


def test_movingai_fixture_has_the_documented_free_cells():
    g = read_map(DATA / "den312d.map")
    assert g.free.shape == (81, 65) and int(g.free.sum()) == 2445


def pgm_plain(values: np.ndarray, maxval=255) -> str:
    h, w = values.shape
    return f"P2\n# a comment\n{w} {h}\n{maxval}\n" + "\n".join(" ".join(str(int(v)) for v in row) for row in values) + "\n"


def pgm_binary(values: np.ndarray) -> bytes:
    h, w = values.shape
    return f"P5\n{w} {h}\n255\n".encode() + values.astype(np.uint8).tobytes()


def ros_yaml(image: str, negate=0, occupied=0.65, free=0.196, origin="[-1.5, 2.0, 0.0]", extra="") -> str:
    return (f"image: {image}\nresolution: 0.05\norigin: {origin}\nnegate: {negate}\n"
            f"occupied_thresh: {occupied}\nfree_thresh: {free}\n{extra}")


# grey values: 254 free, 0 occupied, 205 unknown (map_saver's three), and values near the thresholds
GREY = np.array([[254, 0, 205, 254], [255, 210, 200, 10], [254, 254, 0, 254]])
P = (255.0 - GREY) / 255.0


@pytest.mark.parametrize("kind", ["p2", "p5", "png"])
@pytest.mark.parametrize("negate", [0, 1])
def test_ros_round_trip(tmp_path, kind, negate):
    grey = 255 - GREY if negate else GREY  # the same occupancy either way
    if kind == "p2":
        (tmp_path / "m.pgm").write_text(pgm_plain(grey))
    elif kind == "p5":
        (tmp_path / "m.pgm").write_bytes(pgm_binary(grey))
    else:
        from PIL import Image

        Image.fromarray(grey.astype(np.uint8), mode="L").save(tmp_path / "m.png")
    image = "m.png" if kind == "png" else "m.pgm"
    (tmp_path / "m.yaml").write_text(ros_yaml(image, negate=negate))
    g = read_map(tmp_path / "m.yaml")
    np.testing.assert_array_equal(g.free, P < 0.196)  # occupied and unknown cells are obstacles
    assert g.resolution == 0.05 and g.origin == (-1.5, 2.0)


def test_ros_thresholds_decide(tmp_path):
    (tmp_path / "m.pgm").write_text(pgm_plain(GREY))
    (tmp_path / "m.yaml").write_text(ros_yaml("m.pgm", free=0.22, occupied=0.9))
    np.testing.assert_array_equal(read_map(tmp_path / "m.yaml").free, P < 0.22)


def test_ros_colour_png_is_the_mean_of_its_channels(tmp_path):
    from PIL import Image

    rgb = np.zeros((2, 2, 3), np.uint8)
    rgb[0, 0] = (254, 254, 254)
    rgb[0, 1] = (255, 255, 150)  # mean 220: p = 0.137, free
    rgb[1, 0] = (255, 0, 255)  # mean 170: p = 0.33, unknown
    Image.fromarray(rgb, mode="RGB").save(tmp_path / "c.png")
    (tmp_path / "m.yaml").write_text(ros_yaml("c.png"))
    np.testing.assert_array_equal(read_map(tmp_path / "m.yaml").free, [[True, True], [False, False]])


def error_of(path) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        read_map(path)
    text = str(e.value)
    assert "\n" not in text and text.startswith(str(path))
    return e.value


@pytest.mark.parametrize("text, key, words", [
    (movingai(ROWS[:2] + ["@..G"] + ROWS[3:]), "line 7", "row 2 has 4 cells"),
    (movingai(ROWS[:2] + ["@..x.@"] + ROWS[3:]), "line 7", "unknown cell 'x'"),
    (movingai(ROWS, header="type octile\nwidth 6\nmap\n"), "line 2", "missing header"),
    (movingai(ROWS, header="height 6\nwidth 6\nmap\n"), "line 1", "missing header"),
    (movingai(ROWS, height=7), "map", "6 rows"),
    (movingai(ROWS, header="type hex\nheight 6\nwidth 6\nmap\n"), "type", "octile"),
    (movingai(ROWS, header="type octile\nheight six\nwidth 6\nmap\n"), "height", "positive integer"),
    (movingai(ROWS, header="type octile\nheight 5000\nwidth 5000\nmap\n"), "height", "too large"),
])
def test_bad_movingai(tmp_path, text, key, words):
    p = tmp_path / "bad.map"
    p.write_text(text)
    e = error_of(p)
    assert e.key == key and words in e.problem


@pytest.mark.parametrize("yaml, key, words", [
    (ros_yaml("missing.pgm"), "image", "no such image"),
    (ros_yaml("m.pgm").replace("negate: 0\n", ""), "negate", "missing"),
    (ros_yaml("m.pgm", extra="negat: 1\n"), "negat", "did you mean 'negate'"),
    (ros_yaml("m.pgm", origin="[0, 0, 0.5]"), "origin", "rotated"),
    (ros_yaml("m.pgm", free=0.8, occupied=0.6), "free_thresh", "occupied_thresh"),
    (ros_yaml("m.pgm").replace("resolution: 0.05", "resolution: -1"), "resolution", "positive"),
])
def test_bad_ros(tmp_path, yaml, key, words):
    (tmp_path / "m.pgm").write_text(pgm_plain(GREY))
    p = tmp_path / "m.yaml"
    p.write_text(yaml)
    e = error_of(p)
    assert e.key == key and words in e.problem


@pytest.mark.parametrize("body, words", [
    ("P3\n2 2\n255\n0 0 0 0\n", "not a PGM"),
    ("P2\n2 2\n", "missing header"),
    ("P2\n2 2\n255\n0 0 0\n", "has 3 pixels"),
    ("P2\n2 2\n255\n0 0 0 300\n", "exceeds maxval"),
])
def test_bad_pgm(tmp_path, body, words):
    (tmp_path / "m.pgm").write_text(body)
    (tmp_path / "m.yaml").write_text(ros_yaml("m.pgm"))
    with pytest.raises(ScenarioError) as e:
        read_map(tmp_path / "m.yaml")
    assert str(e.value).startswith(str(tmp_path / "m.pgm")) and words in e.value.problem


def test_missing_and_unknown_files(tmp_path):
    assert "no such map file" in error_of(tmp_path / "none.map").problem
    (tmp_path / "m.txt").write_text("x")
    assert "unknown map format" in error_of(tmp_path / "m.txt").problem


def test_builtin_maps_are_what_the_generator_writes():
    from wavewarp.world.map_generators import BUILT_IN
    from wavewarp.world.scenario import builtin_folder

    for name, make in BUILT_IN.items():
        np.testing.assert_array_equal(read_map(builtin_folder() / "maps" / name).free, make(), err_msg=name)
