"""The package's import structure: no import cycle among the modules of cardiocal, and the
pipeline never reaches the digital phantom's truth (``cardiocal.synth``): only the command line's
``synth`` command does, so the workflow cannot read the answer key."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "cardiocal"
SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"


def modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        name = ".".join(
            ("cardiocal", *path.relative_to(PACKAGE).with_suffix("").parts)
        ).removesuffix(".__init__")
        found[name] = path
    return found


def imported(path: Path) -> set[str]:
    """Every cardiocal module or name a file imports, at module level or inside a function."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("cardiocal"):
            names |= {node.module} | {f"{node.module}.{alias.name}" for alias in node.names}
        elif isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names if alias.name.startswith("cardiocal")}
    return names


def import_graph() -> dict[str, set[str]]:
    """module -> the cardiocal modules it imports (a package's own submodules and parents
    excluded)."""
    known = modules()
    graph = {}
    for name, path in known.items():
        edges = set()
        for target in imported(path):
            while target not in known and "." in target:
                target = target.rsplit(".", 1)[0]
            if (
                target in known
                and target != name
                and not name.startswith(target + ".")
                and not target.startswith(name + ".")
            ):
                edges.add(target)
        graph[name] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph)))
    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_module_of_the_package_takes_part_in_an_import_cycle():
    graph = import_graph()
    assert len(graph) > 100
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_pipeline_module_or_script_imports_the_phantoms_truth():
    """Only cardiocal.synth itself and the command line (``cardiocal synth``) import
    cardiocal.synth."""
    offenders = [
        name
        for name, path in modules().items()
        if not name.startswith("cardiocal.synth")
        and name != "cardiocal.cli"
        and any(t.startswith("cardiocal.synth") for t in imported(path))
    ]
    offenders += [
        path.name
        for path in SCRIPTS.glob("*.py")
        if any(t.startswith("cardiocal.synth") for t in imported(path))
    ]
    assert offenders == []


def test_the_solver_package_sits_below_its_verification_the_meshes_and_the_plots():
    """cardiocal.fe imports nothing of cardiocal.verification (the exact solutions, CalculiX, Land
    2015 above it), cardiocal.mesh or cardiocal.plots."""
    graph = import_graph()
    upward = {
        (name, target)
        for name, targets in graph.items()
        if name.startswith("cardiocal.fe")
        for target in targets
        if target.startswith(("cardiocal.verification", "cardiocal.mesh", "cardiocal.plots"))
    }
    assert upward == set()


def test_scripts_take_their_files_by_name():
    """Every script reads its rule's inputs and outputs by name (``snakemake.input.mesh``), never
    by position, so reordering a rule's files cannot hand a script the wrong one (the one log
    file is ``snakemake.log[0]``)."""
    import re

    scripts = sorted(SCRIPTS.glob("*.py"))
    assert scripts
    offenders = {
        script.name: line.strip()
        for script in scripts
        for line in script.read_text().splitlines()
        if re.search(r"snakemake\.(input|output)\[", line)
    }
    assert not offenders, offenders
