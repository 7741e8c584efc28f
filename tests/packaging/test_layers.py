"""The package's layers (pyproject.toml, [tool.importlinter]) hold, no module imports
itself through others (a cycle hides which stage depends on which), and the bench scripts
import the package, not the tests."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import grimp

REPO = Path(__file__).resolve().parents[2]


def test_every_module_imports_only_from_the_layers_below_it():
    lint = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    done = subprocess.run([lint, "--config", str(REPO / "pyproject.toml")], cwd=REPO,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]


def _cycle(graph) -> list[str] | None:
    """One import cycle among the package's modules (imports inside functions included),
    or None."""
    state: dict[str, int] = {}        # 1: on the current path, 2: finished
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        path.append(module)
        for imported in sorted(graph.find_modules_directly_imported_by(module)):
            if state.get(imported) == 1:
                return path[path.index(imported):] + [imported]
            if imported not in state and (found := visit(imported)):
                return found
        path.pop()
        state[module] = 2
        return None

    for module in sorted(graph.modules):
        if module not in state and (found := visit(module)):
            return found
    return None


def test_no_module_imports_itself_through_others():
    graph = grimp.build_graph("shearbox")
    # the package's __init__ re-exports window_mean; importing it is importing the package
    graph.remove_module("shearbox")
    cycle = _cycle(graph)
    assert cycle is None, " -> ".join(cycle or [])


def test_the_cycle_finder_finds_a_cycle():
    graph = grimp.ImportGraph()
    for a, b in [("p.a", "p.b"), ("p.b", "p.c"), ("p.c", "p.a"), ("p.c", "p.d")]:
        graph.add_import(importer=a, imported=b)
    assert _cycle(graph) == ["p.a", "p.b", "p.c", "p.a"]
    graph.remove_import(importer="p.c", imported="p.a")
    assert _cycle(graph) is None



#: the one import of tests/ a bench script keeps: the throwaway SLURM cluster that
#: bench/slurm_overhead.py times the executor on is test infrastructure, which shearbox
#: itself never starts (tests/executors/testcluster.py says why it lives there)
BENCH_TEST_IMPORTS = {"slurm_overhead.py": {"tests.executors"}}


def test_no_bench_script_imports_from_the_tests():
    """A bench script runs on package code: one that reached into tests/ (a sys.path entry,
    a test module imported) would break whenever a test is reorganised, and would make the
    tests' helpers part of what the published tables depend on."""
    test_modules = {path.stem for path in (REPO / "tests").rglob("*.py")} | {"tests"}
    found = []
    for script in sorted((REPO / "bench").glob("*.py")):
        for node in ast.walk(ast.parse(script.read_text())):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                modules = [node.module or ""]
            else:
                modules = []
            found += [f"{script.name}:{node.lineno}: imports {module}" for module in modules
                      if module.split(".")[0] in test_modules
                      and module not in BENCH_TEST_IMPORTS.get(script.name, ())]
            if (isinstance(node, ast.Attribute) and node.attr == "path"
                    and isinstance(node.value, ast.Name) and node.value.id == "sys"):
                found.append(f"{script.name}:{node.lineno}: changes sys.path")
    assert not found, "\n".join(found)
