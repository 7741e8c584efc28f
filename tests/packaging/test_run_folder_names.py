"""Every name of a run folder's layout is spelled in the layout modules only:
shearbox.storage.runfolder (the run folder, its records, the analysis' tables, the report's
figures, the films) and shearbox.io.rawfiles (what a specimen's and a test's folder hold).
Another module that wrote ``folder / "shear.csv"`` or ``f"in.{stage}"`` by hand would keep
its own copy of the layout, which a change of the layout would leave behind.

What is looked for, in every module of the package but those two and in every benchmark
script (bench/*.py, which reach run folders through the same layout): a string that is one of
the layout's file names, or fits one of its name templates (``shear.restart.{step}``); an
f-string that makes one (``f"log.{stage}"``, ``f"tau_n{n}_s{sigma:g}.png"``); and a folder
of the layout joined by hand (``run_dir / "tests"``). Docstrings are prose and are not
read; a string that only names a file among other words (a message) is not one of these.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from shearbox.io import rawfiles
from shearbox.storage import runfolder

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "shearbox"
BENCH = REPO / "bench"
LAYOUT = (runfolder, rawfiles)

#: a file name, or a glob of one: words joined by dots
FILE_NAME = re.compile(r"[\w*-]+(\.[\w*-]+)+")
#: a template's field, ``{step}`` or ``{sigma_kpa:g}``
FIELD = re.compile(r"\{[^}]*\}")

#: (file, as the finder names it) of what is spelled like a layout's name but names
#: another file, and why
NOT_THE_LAYOUTS = {
    ("shearbox/studies/pages/engines.py", "phi.csv"): "the cross-engine page's own φ table "
                                     "(docs/results/engines/phi.csv), not a run folder's",
    ("shearbox/studies/pages/policy_tables.py", "phi.csv"): "reads that page's table",
    ("bench/bench_laws.py", "f'in.{}'"): "the benchmark's own decks in its scratch folder "
                                         "(in.settle, in.<law>_np<n>_<repeat>), no stage's",
    ("bench/bench_laws.py", "f'log.{}'"): "the logs of those decks",
    ("bench/shear_overhead.py", "f'in.{}'"): "the three timing decks cut from a test's "
                                             "in.shear (in.stage, in.loaded, in.baseline), "
                                             "in a scratch folder",
    ("bench/shear_overhead.py", "f'log.{}'"): "the logs of those decks",
}


def _strings(value) -> list[str]:
    """The strings of a constant, and of the tuples, lists and dicts (keys and values) it
    holds."""
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        return [s for pair in value.items() for part in pair for s in _strings(part)]
    if isinstance(value, (tuple, list, frozenset, set)):
        return [s for part in value for s in _strings(part)]
    return []


def layout_names() -> tuple[set[str], set[str], list[str]]:
    """The file names, the folder names and the name templates of the layout modules'
    public constants."""
    files, folders, templates = set(), set(), []
    for module in LAYOUT:
        for name, value in vars(module).items():
            if not name.isupper():
                continue
            for text in _strings(value):
                if name.endswith("_DIR"):
                    folders.add(text)
                elif FIELD.search(text) and FILE_NAME.fullmatch(FIELD.sub("x", text)):
                    if text not in templates:
                        templates.append(text)
                elif FILE_NAME.fullmatch(text):
                    files.add(text)
    return files, folders, templates


def _filled(template: str) -> re.Pattern:
    """What a template's names look like: its text, any field filled in."""
    return re.compile("[^/]+".join(re.escape(literal) for literal in FIELD.split(template)))


def _docstrings(tree: ast.AST) -> set[int]:
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                found.add(id(body[0].value))
    return found


def spelled_out(source: str, files: set[str], folders: set[str],
                templates: list[str]) -> list[tuple[int, str]]:
    """(line, name) of every layout name that ``source`` spells out by hand."""
    tree = ast.parse(source)
    skip = _docstrings(tree)
    fills = [_filled(t) for t in templates]
    shapes = {FIELD.sub("{}", t) for t in templates}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            skip.update(id(part) for part in node.values)
            parts = [p.value if isinstance(p, ast.Constant) else None for p in node.values]
            shape = "".join("{}" if p is None else p for p in parts)
            # a stage's own file made from its name (f"log.{stage}", f"{stage}.raw")
            per_stage = ("".join(stage if p is None else p for p in parts)
                         for stage in runfolder.STAGES)
            if shape in shapes or any(name in files for name in per_stage):
                found.append((node.lineno, f"f{shape!r}"))
        elif (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div)
              and isinstance(node.right, ast.Constant) and node.right.value in folders):
            found.append((node.lineno, f"/ {node.right.value!r}"))
    for node in ast.walk(tree):
        if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                and id(node) not in skip
                and (node.value in files or any(p.fullmatch(node.value) for p in fills))):
            found.append((node.lineno, repr(node.value)))
    return sorted(found)


def _excuse_key(name: str) -> str:
    """A found name as NOT_THE_LAYOUTS keys it: a string without its quotes (``phi.csv``),
    an f-string's shape or a joined folder as the finder writes them (``f'in.{}'``)."""
    return name[1:-1] if name.startswith("'") else name


def assert_no_name_spelled_out(paths: list[Path]) -> None:
    """No file of ``paths`` (the layout modules aside) spells out a layout's name but those
    NOT_THE_LAYOUTS excuses, and every excuse for one of them is still needed."""
    files, folders, templates = layout_names()
    layout = {Path(module.__file__).resolve() for module in LAYOUT}
    found, excused = [], set()
    for path in paths:
        if path.resolve() in layout:
            continue
        where = path.relative_to(REPO).as_posix()
        for line, name in spelled_out(path.read_text(), files, folders, templates):
            if (where, _excuse_key(name)) in NOT_THE_LAYOUTS:
                excused.add((where, _excuse_key(name)))
                continue
            found.append(f"{where}:{line}: {name}")
    assert not found, ("spelled out by hand (use shearbox.storage.runfolder / shearbox.io.rawfiles):\n"
                       + "\n".join(found))
    checked = {path.relative_to(REPO).as_posix() for path in paths}
    expected = {key for key in NOT_THE_LAYOUTS if key[0] in checked}
    assert excused == expected, f"no longer there: {expected - excused}"


def test_no_module_spells_out_a_run_folder_name():
    assert_no_name_spelled_out(sorted(PACKAGE.rglob("*.py")))


def test_no_benchmark_spells_out_a_run_folder_name():
    assert_no_name_spelled_out(sorted(BENCH.glob("*.py")))


def test_every_excuse_names_a_file_that_is_looked_at():
    looked_at = {path.relative_to(REPO).as_posix()
                 for path in [*PACKAGE.rglob("*.py"), *BENCH.glob("*.py")]}
    assert {where for where, _ in NOT_THE_LAYOUTS} <= looked_at


def test_the_layout_has_the_names_looked_for():
    files, folders, templates = layout_names()
    assert {"shear.csv", "packed.data", "in.pack", "status.json", "results.csv"} <= files
    assert {"tests", "specimens", "visual"} <= folders
    assert "shear.restart.{step}" in templates and runfolder.TAU_FIGURE in templates


def test_the_finder_finds_what_is_spelled_out_by_hand():
    files, folders, templates = layout_names()
    source = '''
"""A docstring may name shear.csv."""
def f(run_dir, folder, stage, n, sigma, step):
    """So may this one: in.pack."""
    a = run_dir / "tests" / "x"
    b = folder / "shear.csv"
    c = f"in.{stage}"
    d = f"tau_n{int(n)}_s{sigma:g}.png"
    e = folder.glob("shear.restart.*")
    g = folder / f"{stage}.raw"
    h = f"{folder}: no such file"
    i = "no shear.csv in the folder"
    return folder / "notes.txt", {"tests": [], "specimens": []}
'''
    lines = [line for line, _ in spelled_out(source, files, folders, templates)]
    assert lines == [5, 6, 7, 8, 9, 10]
