"""The docs: every code block runs in a test or is marked illustrative, and its `wavewarp`
commands parse; the README stays a short summary and each of its former sections has a page;
the command-line page is written from the parser and each `--help` names its page; the docs
build strictly (a broken link, a missing reference or a docstring autodoc cannot render fails
it); and the tutorial runs, every start reached."""

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from docs_blocks import ROOT, all_blocks, block, commands, pages
from wavewarp.cli import DOCS_PAGES, build_parser
from wavewarp.cli_reference import render

DOCS = ROOT / "docs"
STRICT = ["-W", "--keep-going", "-n", "-q", "-b", "html"]


# ---- code blocks ---------------------------------------------------------------------------------
def test_every_code_block_runs_in_a_test_or_is_illustrative():
    found = all_blocks()
    unmarked = [b.where() for b in found if b.kind is None]
    assert not unmarked, f"mark each with <!-- runs: NAME --> or <!-- illustrative -->: {unmarked}"
    tests = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "tests").glob("test_*.py"))
    runs = [b for b in found if b.kind == "runs"]
    assert len({b.name for b in runs}) == len(runs), "two blocks of one name"
    unread = [f"{b.where()} ({b.name})" for b in runs if f'block("{b.name}")' not in tests]
    assert not unread, f"no test reads these blocks: {unread}"
    assert [b.path.name for b in found if b.kind == "ci:test"] == ["README.md"]
    assert {"api-example", "own-map", "own-map-again", "own-map-api", "scenario-example", "sweep-spec"} <= {
        b.name for b in runs}  # guard: the marker names are read


def test_every_wavewarp_command_of_a_block_parses():
    parser = build_parser()
    checked = 0
    for b in all_blocks():
        if b.lang not in ("", "bash", "console", "sh"):
            continue
        for argv in commands(b.code):
            try:
                parser.parse_args(argv)
            except SystemExit:
                pytest.fail(f"{b.where()}: `wavewarp {' '.join(argv)}` does not parse")
            checked += 1
    assert checked >= 10  # guard: the commands were found


def test_every_python_block_compiles():
    python = [b for b in all_blocks() if b.lang == "python"]
    assert python
    for b in python:
        compile(b.code, b.where(), "exec")


def test_the_scenario_example_is_a_valid_scenario():
    from wavewarp.scenario import parse_scenario

    s = parse_scenario(block("scenario-example"), "docs/scenarios.md")
    assert s.name == "box" and s.params.cells.cell_count == 3000 and s.params.explore.connectivity == "knn"
    assert len(s.targets) == 1 and len(s.starts) == 1


def test_the_sweep_spec_example_loads(tmp_path):
    from wavewarp.sweep_spec import load_spec

    (tmp_path / "spec.toml").write_text(block("sweep-spec"))
    spec = load_spec(tmp_path / "spec.toml")  # every point validated as a scenario file would be
    assert len(spec.points()) == 2 * 3 * 4 and spec.axis_names == ["navigate.drive", "stdp.amplitude_causal"]


CHECK_RECORDING = """
z, f = np.load("runs/t-maze/spikes.npz"), np.load("runs/t-maze/svf.npz")
assert len(cell) > 1000 and np.array_equal(np.sort(cell), np.sort(z["cell"]))
assert [int(np.sum(phase == k)) for k in range(3)] == np.bincount(z["phase"], minlength=3).tolist()
assert list(z["phase_names"]) == list(PHASES)
np.testing.assert_allclose(svf, f["vectors"], rtol=1e-6, atol=1e-9)
print("recording matches")
"""


def test_the_recording_snippet_reads_the_spikes_and_the_svf_with_the_pinned_rerun(tmp_path):
    """The snippet of docs/output-contract.md, run as a user would beside a run's folder, finds
    every spike of spikes.npz and the SVF of svf.npz in recording.rrd."""
    import rerun

    pinned = re.search(r"^rerun-sdk==([\d.]+)", (ROOT / "constraints.txt").read_text(), re.M)
    assert pinned and rerun.__version__ == pinned.group(1)  # the version the docs speak of
    run = tmp_path / "runs" / "t-maze"
    made = subprocess.run([sys.executable, "-m", "wavewarp", "run", str(ROOT / "tests" / "data" / "tiny.toml"),
                           "--out", str(run), "--quiet"], capture_output=True, text=True, timeout=600)
    assert made.returncode == 0, made.stderr
    (tmp_path / "read.py").write_text(block("read-recording") + CHECK_RECORDING)
    r = subprocess.run([sys.executable, "read.py"], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "recording matches" in r.stdout and "spikes:" in r.stdout and "SVF of the wave" in r.stdout


# ---- the README and where its sections went ------------------------------------------------------
MOVED = {
    # each section of the README before the docs site: where it is now (page, heading), and a
    # phrase of it that must be there
    "(introduction)": [("README.md", "wavewarp"), ("docs/index.md", "wavewarp")],
    "Quick start (a fresh machine with Python 3.11 or newer)": [
        ("README.md", "Quick start (a fresh machine with Python 3.11 or newer)"),
        ("docs/getting-started.md", "Install, run, test")],
    "Your own map": [("README.md", "Your own map"), ("docs/scenarios.md", "Your own map")],
    "What a run does": [("docs/getting-started.md", "What a run does"), ("docs/getting-started.md", "Exit status"),
                        ("docs/getting-started.md", "Other commands"), ("docs/output-contract.md", "accuracy"),
                        ("docs/output-contract.md", "The front diagnostics"), ("docs/devices.md", "wavewarp bench")],
    "Python API": [("README.md", "Python API"), ("docs/api.md", "Python API")],
    "Comparing with classical planners": [("docs/compare.md", "Comparing with classical planners")],
    "Sweeps": [("docs/sweeps.md", "Sweeps")],
    "Experiments": [("docs/experiments.md", "The experiment command")],
    "Recordings": [("docs/output-contract.md", "recording.rrd")],
    "Input checks": [("docs/scenarios.md", "Input checks")],
    "Scenarios": [("docs/scenarios.md", "Scenarios")],
    "Maps": [("docs/scenarios.md", "Maps")],
    "Several targets and rewards": [("docs/scenarios.md", "Several targets and rewards")],
    "Costly regions": [("docs/scenarios.md", "Costly regions")],
    "Several environments": [("docs/environments.md", "Several environments")],
    "Replanning": [("docs/replanning.md", "Replanning")],
    "Anti- against pro-STDP, and pushes": [("docs/replanning.md", "Anti- against pro-STDP, and pushes")],
    "Rehearsal": [("docs/replanning.md", "Rehearsal")],
    "Forgetting and refresh": [("docs/replanning.md", "Forgetting and refresh")],
    "Model notes": [("docs/model.md", "Choices the paper leaves open")],
    "Devices, determinism and speed": [("docs/devices.md", "CPU and CUDA"), ("docs/devices.md", "Determinism")],
    "Layout": [("docs/layout.md", "Code layout")],
}
PHRASES = {
    # a sentence of each old section, which the page it moved to must still hold
    "What a run does": ("docs/getting-started.md", "Exploration continues past its planned length until every cell"),
    "Comparing with classical planners": ("docs/compare.md", "What a method pays once per map is reported apart"),
    "Sweeps": ("docs/sweeps.md", "A rerun skips the points already there"),
    "Experiments": ("docs/experiments.md", "the most environments at which success stays at least 90 %"),
    "Recordings": ("docs/output-contract.md", "Both timelines are there: `step` and model `time`."),
    "Input checks": ("docs/scenarios.md", "A fuzz test sends a few"),
    "Maps": ("docs/scenarios.md", "two free cells that touch only at a corner are not joined"),
    "Several targets and rewards": ("docs/scenarios.md", "Basins are labelled from the spikes"),
    "Costly regions": ("docs/scenarios.md", "s(c) interpolates this table linearly in c"),
    "Several environments": ("docs/environments.md", "the gain that neither lets the crosstalk start waves nor kills the front"),
    "Model notes": ("docs/model.md", "Planning stops working reliably below ~10 %"),
    "Devices, determinism and speed": ("docs/devices.md", "Integer addition does not depend on order"),
    "Layout": ("docs/layout.md", "The package is in wings, lowest first."),
    "Replanning": ("docs/replanning.md", "no agent ever stands in it"),
    "Anti- against pro-STDP, and pushes": ("docs/replanning.md", "merely by reversing the sign of all motor"),
    "Rehearsal": ("docs/replanning.md", "Rehearsal takes a recurrent gain of 1.5"),
    "Forgetting and refresh": ("docs/replanning.md", "a refresh every 500 ms kept all five up to"),
}


def headings(path: Path) -> set[str]:
    return {m.group(1).strip() for m in re.finditer(r"^#+ (.+)$", path.read_text(encoding="utf-8"), re.M)}


@pytest.mark.parametrize("section", list(MOVED))
def test_each_former_readme_section_has_its_page(section):
    for page, heading in MOVED[section]:
        assert heading in headings(ROOT / page), (section, page, heading)
    if section in PHRASES:
        page, phrase = PHRASES[section]
        assert " ".join(phrase.split()) in " ".join((ROOT / page).read_text(encoding="utf-8").split()), (section, page)


def test_the_readme_is_short_and_its_first_screen_says_how_to_begin():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 150
    first = "\n".join(lines[:66])  # a screen
    for what in ("wavewarp run --out runs/t-maze", "rerun runs/t-maze/recording.rrd", "wavewarp init --map",
                 "pixel = [column, row]", "<!-- ci:test -->"):
        assert what in first, what
    assert len(re.findall(r"^!\[", "\n".join(lines), re.M)) == 1  # one picture
    linked = set(re.findall(r"\]\(docs/([\w-]+\.(?:md|ipynb))", "\n".join(lines)))
    assert {p.name for p in pages() if p.parent == DOCS} - {"results.md", "changelog.md"} <= linked | {"cli.md"}


def test_every_readme_command_calls_the_installed_wavewarp_alike_and_its_time_was_measured():
    from docs_blocks import blocks

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    programs = [line.split()[0] for b in blocks(ROOT / "README.md") if b.lang in ("", "bash", "sh")
                for part in b.code.splitlines() for line in part.split("&&") if re.search(r"\bwavewarp\s", line)]
    assert len(programs) >= 5 and set(programs) == {".venv/bin/wavewarp"}, programs
    claim = re.search(r"(\d+)-(\d+) s wall on the 2-core VM", " ".join(text.split()))
    assert claim, "the quick start gives its time as measured"
    results = (ROOT / "benchmarks" / "RESULTS.md").read_text(encoding="utf-8")
    section = results.split("## The default run's time, as the README claims it", 1)[1].split("\n## ", 1)[0]
    assert f"The README says {claim.group(1)}-{claim.group(2)} s" in section
    walls = [float(w) for w in re.findall(r"^\| [^|]+ \| (\d+\.\d) s \|", section, re.M)]
    assert walls and round(min(walls)) == int(claim.group(1)) and round(max(walls)) == int(claim.group(2))


def test_the_ci_test_command_runs_the_suite_on_every_core_from_the_project_files():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    command = text.split("<!-- ci:test -->", 1)[1].split("```")[1].strip()
    assert "pip install '.[test]' -c constraints.txt" in command
    assert command.endswith("pytest -q -n auto --durations=15")  # every CI log shows where the time goes


# ---- the command-line page -----------------------------------------------------------------------
def test_a_flag_added_to_a_copy_of_the_parser_appears_on_the_page():
    parser = build_parser()
    [sub] = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    sub.choices["run"].add_argument("--brand-new-flag", metavar="N", help="a flag only this copy has")
    page = render(parser)
    assert "| `--brand-new-flag N` | a flag only this copy has |" in page
    assert "--brand-new-flag" in page.split("## `wavewarp run`")[1].split("\n## ")[0]
    assert "--brand-new-flag" not in render(build_parser())


def subcommands(parser, path=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield (*path, name), sub
                yield from subcommands(sub, (*path, name))


def test_every_help_ends_by_naming_its_docs_page():
    parser = build_parser()
    named = [((), parser), *subcommands(parser)]
    assert len(named) > len(DOCS_PAGES) + 5  # guard: the experiments' sub-commands are there
    for path, p in named:
        last = p.format_help().rstrip().splitlines()[-1]
        m = re.search(r"docs/([\w-]+\.md)", last)
        assert m and (DOCS / m.group(1)).is_file(), (path, last)


def test_the_page_has_every_command_with_a_link_to_its_page():
    page = render(build_parser())
    for path, _ in subcommands(build_parser()):
        assert f"`wavewarp {' '.join(path)}`" in page, path
    assert page.count("More: [](<") == len(list(subcommands(build_parser())))


# ---- the build and the tutorial ------------------------------------------------------------------
def sphinx(src: Path, out: Path, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sphinx", *STRICT, "-d", str(out / "doctrees"), str(src),
                           str(out / "html")], capture_output=True, text=True, timeout=600, env=env)


@pytest.mark.slow
def test_the_docs_build_strictly_with_no_warning(tmp_path):
    r = sphinx(DOCS, tmp_path)
    assert r.returncode == 0 and "WARNING" not in r.stderr and "ERROR" not in r.stderr, r.stderr[-4000:]
    html = tmp_path / "html"
    for page in ("index", "getting-started", "tutorial", "model", "scenarios", "environments", "replanning",
                 "experiments", "devices", "output-contract", "cli", "api", "changelog", "compare", "sweeps", "layout",
                 "results"):
        assert (html / f"{page}.html").is_file(), page
    api = (html / "api.html").read_text(encoding="utf-8")
    for name in ("wavewarp.api.build", "wavewarp.api.PlanningNetwork.plan", "wavewarp.params.NeuronParameters.tau_ca",
                 "wavewarp.scenario.load_scenario", "wavewarp.model.spikes.SpikeMonitor.spike_trains"):
        assert f'id="{name}"' in api, name
    assert "integrate_share" in (html / "model.html").read_text(encoding="utf-8")  # the kernels' code, shown
    assert "--brand-new-flag" not in (html / "cli.html").read_text(encoding="utf-8")


@pytest.mark.slow
def test_a_broken_link_a_missing_reference_and_a_bad_docstring_fail_the_build(tmp_path):
    """The build's own guard: the docs' configuration on a page with one of each."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "conf.py").write_text((DOCS / "conf.py").read_text())
    (tmp_path / "broken_docstring.py").write_text('def f():\n    """An *unclosed emphasis and `a ref."""\n')
    (src / "index.md").write_text(textwrap.dedent("""\
        # Guard

        [no such page](nowhere.md) and {py:attr}`wavewarp.params.NeuronParameters.no_such_field`

        ```{eval-rst}
        .. autofunction:: broken_docstring.f
        ```

        ```{toctree}
        cli
        ```
        """))
    import os

    r = sphinx(src, tmp_path / "out", env=dict(os.environ, PYTHONPATH=str(tmp_path)))
    assert r.returncode != 0
    for what in ("nowhere.md", "no_such_field", "broken_docstring"):
        assert what in r.stderr, (what, r.stderr[-3000:])


@pytest.mark.slow
def test_the_tutorial_runs_and_reaches_every_start(tmp_path):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(DOCS / "tutorial.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    text, images = [], 0
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            assert out["output_type"] != "error", out.get("evalue")
            if out["output_type"] == "stream":
                text.append(out["text"])
            images += "image/png" in out.get("data", {})
    printed = "".join(text)
    plans = re.findall(r"(plan|again): reached (\d+) of (\d+) starts", printed)
    assert [p[0] for p in plans] == ["plan", "again"], printed
    assert all(int(n) == int(total) >= 1 for _, n, total in plans), plans
    assert int(plans[0][2]) == 5  # the T-maze's five starts
    assert re.search(r"more than once: 0\b", printed), printed  # adaptation: one spike a cell in the wave
    assert images >= 3  # the field and paths, the spikes, the new start
    kernel = json.loads((DOCS / "tutorial.ipynb").read_text())["metadata"]["kernelspec"]["name"]
    assert kernel == "python3"
