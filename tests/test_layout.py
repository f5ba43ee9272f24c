"""The package's layout: every import runs down the table of wings in wavewarp/layers.py (imports
inside functions too), no module imports itself through others, and the wheel holds every
sub-package, the kernels and the scenarios."""

import ast
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from wavewarp.layers import NAMES, WINGS, may_import, wing_of

ROOT = Path(__file__).resolve().parents[1]


def module_files() -> dict[str, Path]:
    """Every module of the package by its dotted name: wavewarp/ and the kernels (kernels/,
    installed as wavewarp.kernels)."""
    out = {}
    for folder, package in ((ROOT / "wavewarp", "wavewarp"), (ROOT / "kernels", "wavewarp.kernels")):
        for path in sorted(folder.rglob("*.py")):
            parts = [package, *path.relative_to(folder).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def imports_of(module: str, source: str, is_package: bool, known: set[str]) -> list[tuple[int, str]]:
    """(line, imported module) of every import of wavewarp in `source`, wherever it stands; a
    name imported from a package is the module of that name where there is one."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "wavewarp"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + (node.module.split(".") if node.module else []))
            elif node.module and node.module.split(".")[0] == "wavewarp":
                target = node.module
            else:
                continue
            for a in node.names:
                out.append((node.lineno, f"{target}.{a.name}" if f"{target}.{a.name}" in known else target))
    return out


def import_graph(files: dict[str, Path], extra: dict[str, str] | None = None) -> dict[str, list[tuple[int, str]]]:
    """Module -> its imports; `extra` adds modules given as source text (the checks' own tests)."""
    sources = {m: p.read_text(encoding="utf-8") for m, p in files.items()}
    packages = {m for m, p in files.items() if p.name == "__init__.py"}
    sources.update(extra or {})
    known = set(sources)
    return {m: imports_of(m, s, m in packages, known) for m, s in sources.items()}


def wrong_way(graph) -> list[str]:
    """One line for each import that runs against the table, or names no module there is."""
    out = []
    for module, imports in graph.items():
        for line, imported in imports:
            if imported not in graph:
                out.append(f"{module} (line {line}) imports {imported}, which is no module of wavewarp")
            elif not may_import(module, imported):
                out.append(f"{module} (line {line}) imports {imported}: the {wing_of(module)} wing may not import "
                           f"from {wing_of(imported)}, which is above it")
    return out


def circles(graph) -> list[list[str]]:
    """Each set of modules that import one another, through others or directly (Tarjan)."""
    edges = {m: sorted({i for _, i in imports if i in graph and i != m}) for m, imports in graph.items()}
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


@pytest.fixture(scope="module")
def graph():
    return import_graph(module_files())


def test_every_import_runs_down_the_table(graph):
    assert len(graph) > 80  # guard: the whole package and the kernels were read
    found = wrong_way(graph)
    assert not found, "imports against wavewarp/layers.py:\n" + "\n".join(found)


def test_no_module_imports_itself_through_others(graph):
    found = circles(graph)
    assert not found, "modules that import one another:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_every_module_has_a_wing_and_every_folder_is_named(graph):
    assert all(wing_of(m) in NAMES for m in graph)
    prefixes = {p for _, ps in WINGS for p in ps}
    folders = {"wavewarp." + p.name for p in (ROOT / "wavewarp").iterdir() if (p / "__init__.py").is_file()}
    assert folders and folders <= prefixes


def test_a_wrong_way_import_is_named_with_its_module_and_line(graph):
    """The check's own guard: an import from a function of a model module up into the phases,
    and an import of a module that does not exist."""
    fake = "import numpy\n\n\ndef f():\n    from ..phases.wave import run_wave\n    from .nowhere import x\n"
    found = wrong_way(import_graph(module_files(), {"wavewarp.model.fake": fake}))
    assert [f for f in found if f.startswith("wavewarp.model.fake ")] == [
        "wavewarp.model.fake (line 5) imports wavewarp.phases.wave: the model wing may not import from phases, "
        "which is above it",
        "wavewarp.model.fake (line 6) imports wavewarp.model.nowhere, which is no module of wavewarp"]


def test_a_circle_is_found_through_a_third_module():
    graph = {"wavewarp.world.a": [(1, "wavewarp.world.b")], "wavewarp.world.b": [(1, "wavewarp.world.c")],
             "wavewarp.world.c": [(3, "wavewarp.world.a")], "wavewarp.world.d": [(1, "wavewarp.world.a")]}
    assert circles(graph) == [["wavewarp.world.a", "wavewarp.world.b", "wavewarp.world.c"]]


def test_the_docs_layout_lists_the_wings_in_order():
    section = (ROOT / "docs" / "layout.md").read_text(encoding="utf-8")
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in section.splitlines()
            if line.startswith("| `")]
    folders = {"kernels": "kernels/", "base": "wavewarp/", "top": "wavewarp/"}
    assert [re.match(r"`([^`]+)`", row[0]).group(1) for row in rows] == [folders.get(n, f"wavewarp/{n}/")
                                                                       for n in NAMES]
    assert [row[2] for row in rows] == ["nothing of wavewarp", "kernels"] + [f"{n} and below" for n in NAMES[1:-1]]


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git to list the tracked files")
def test_the_wheel_holds_every_subpackage_the_kernels_and_the_scenarios(tmp_path):
    """A wheel built from the checkout's files (those git does not ignore) installs every module where the package
    imports it from, and the built-in scenarios and maps as package data."""
    tracked = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "pyproject.toml",
                              "README.md", "wavewarp", "kernels", "scenarios"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    src = tmp_path / "src"
    for name in (n for n in tracked if (ROOT / n).is_file()):
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, src / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(tmp_path / "dist")], cwd=src, check=True, capture_output=True)
    [wheel] = (tmp_path / "dist").glob("wavewarp-*.whl")
    inside = set(zipfile.ZipFile(wheel).namelist())
    modules = {"/".join(m.split(".")) + ("/__init__.py" if p.name == "__init__.py" else ".py")
               for m, p in module_files().items()}
    assert {f for f in modules if f.startswith(("wavewarp/model/", "wavewarp/phases/", "wavewarp/kernels/"))}
    assert modules - inside == set()
    data = {"wavewarp/" + n for n in tracked if n.startswith("scenarios/") and n.endswith((".toml", ".map"))}
    assert any(n.endswith(".map") for n in data) and data - inside == set()


def test_the_public_paths_re_export_the_parameters_and_scenarios():
    """wavewarp.params and wavewarp.scenario, the paths users import, are the model's and the
    world's own objects."""
    import wavewarp.model.params
    import wavewarp.params
    import wavewarp.scenario
    import wavewarp.world.scenario

    for public, own in ((wavewarp.params, wavewarp.model.params), (wavewarp.scenario, wavewarp.world.scenario)):
        assert public.__all__ and all(getattr(public, n) is getattr(own, n) for n in public.__all__)
    assert set(wavewarp.scenario.__all__) == set(wavewarp.world.scenario.__all__)
