"""Bad input in the user's words, one line each and exit status 2: a point outside the arena is
called that, a --network file that is missing or is no network is named without Python's own
wording, and a sweep's misspelt axis or bad value reads as the spec gives it."""

import subprocess
import sys
from pathlib import Path

import pytest

from wavewarp.cli import main
from wavewarp.world.scenario import ScenarioError, parse_scenario


DATA = Path(__file__).parent / "data"
TINY = (DATA / "tiny.toml").read_text()


@pytest.mark.parametrize("point, words", [
    ("[1.5, 0.15]", "[1.5, 0.15] is outside the arena (x 0 to 1, y 0 to 0.8)"),
    ("[0.15, -0.2]", "is outside the arena"),
    ("[0.6, 0.6]", "[0.6, 0.6] is not in free space"),  # inside the bounds, beside the L
])
def test_a_point_outside_the_arena_is_called_so(point, words):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(TINY.replace("position = [0.9, 0.15]", f"position = {point}"), "t.toml")
    assert e.value.key == "starts[0].position" and words in str(e.value)


@pytest.mark.slow  # explores a sheet
def test_the_api_says_outside_the_arena_too():
    import wavewarp

    text = TINY.replace("cell_count = 500", "cell_count = 200") + '[explore]\nconnectivity = "knn"\n'
    net = wavewarp.build(parse_scenario(text, "t"))
    with pytest.raises(ValueError, match=r"start 0: \[2.0, 0.1\] is outside the arena"):
        net.plan(starts=[[2.0, 0.1]])


@pytest.mark.parametrize("command", ["run", "compare"])
@pytest.mark.parametrize("network, words", [
    ("nosuch.npz", "--network: nosuch.npz: no such file"),
    ("junk.npz", "junk.npz is not a network saved by wavewarp (not an .npz file)"),
])
@pytest.mark.slow  # the command line in child processes
def test_a_bad_network_file_is_one_clean_line(tmp_path, command, network, words):
    (tmp_path / "junk.npz").write_text("not a network")
    r = subprocess.run([sys.executable, "-m", "wavewarp", command, str(DATA / "tiny.toml"), "--network", network,
                        "--out", str(tmp_path / "out")], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wavewarp: ") and words in lines[0], lines
    assert "Errno" not in lines[0] and "Traceback" not in r.stderr


@pytest.mark.parametrize("axes, words", [
    ('"navigate.drve" = [20.0]', "axes.navigate.drve: no parameter 'drve' in [navigate]; did you mean "
                                 "'navigate.drive'?"),
    ('"navigate.drive" = [-20.0]', "point (navigate.drive = -20.0, seed 7): navigate.drive: must not be negative"),
])
def test_a_sweep_axis_reads_as_the_spec_gives_it(tmp_path, capsys, axes, words):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'scenario = "{(DATA / "tiny.toml").as_posix()}"\nseeds = [7]\nmetrics = ["wave.fired_fraction"]\n'
                    f"[axes]\n{axes}\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert words in line and "[[" not in line and '["' not in line, line
    assert not (tmp_path / "out").exists()
