"""The package's layers (pyproject.toml, [tool.importlinter]) hold, no module imports
itself through others (a cycle hides which stage depends on which), every import of the
package inside a function says why it is not at the top, and the bench scripts import the
package, not the tests."""

from __future__ import annotations

import ast
import io
import shutil
import subprocess
import sys
import tokenize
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



def _unexplained_imports(source: str) -> list[int]:
    """The lines of the imports of shearbox inside a function that no comment explains: one
    on the import's own lines, or on the line just above the block of imports it belongs to
    (statements one after the other, no line between). Such an import belongs at the top of
    its module unless it saves start-up time or keeps a heavy dependency (pandas,
    matplotlib, pydantic) out of `import shearbox` or out of a command's parser, and then
    the comment says so."""
    comments = {token.start[0] for token in tokenize.generate_tokens(io.StringIO(source).readline)
                if token.type == tokenize.COMMENT}
    lines = source.splitlines()

    def comment_only(number: int) -> bool:
        return number in comments and lines[number - 1].lstrip().startswith("#")

    def of_shearbox(node: ast.stmt) -> bool:
        if isinstance(node, ast.ImportFrom):
            return node.level > 0 or (node.module or "").split(".")[0] == "shearbox"
        return isinstance(node, ast.Import) and any(
            alias.name.split(".")[0] == "shearbox" for alias in node.names)

    found = set()
    for function in ast.walk(ast.parse(source)):
        if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for holder in ast.walk(function):
            for field in ("body", "orelse", "finalbody"):
                statements = getattr(holder, field, None)
                if not isinstance(statements, list):    # a lambda's or an if-expression's
                    continue
                block_start = None       # the first line of the block of imports so far
                previous = None
                for node in statements:
                    if not isinstance(node, (ast.Import, ast.ImportFrom)):
                        previous = None
                        continue
                    if previous is None or node.lineno != previous.end_lineno + 1:
                        block_start = node.lineno
                    previous = node
                    own = set(range(node.lineno, node.end_lineno + 1)) & comments
                    if of_shearbox(node) and not own and not comment_only(block_start - 1):
                        found.add(node.lineno)
    return sorted(found)


def test_every_import_inside_a_function_says_why():
    found = [f"{path.relative_to(REPO)}:{line}: {path.read_text().splitlines()[line - 1].strip()}"
             for path in sorted((REPO / "shearbox").rglob("*.py"))
             for line in _unexplained_imports(path.read_text())]
    assert not found, ("imports of shearbox inside a function without a comment saying why "
                       "(move them to the top of the module, or say what they keep out of "
                       "start-up):\n" + "\n".join(found))


def test_the_import_scan_finds_an_unexplained_import():
    source = """\
from shearbox import paths


def plain():
    import json
    from shearbox.errors import UserError


def explained():
    from shearbox.run import study   # lazy: brings pandas
    # lazy: keeps the parser light
    from shearbox.storage import runfolder
    from shearbox.run import (jobs,
                              slurm)
    from shearbox.model import case

    from shearbox.model import cost
    if study:
        from . import sibling
"""
    assert _unexplained_imports(source) == [6, 17, 19]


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
