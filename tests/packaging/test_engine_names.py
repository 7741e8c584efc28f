"""No module of shearbox outside shearbox/engines/ asks which engine it runs on: it asks the
engine (shearbox.engines: ``case.engine``, ``engines.get(name)``). A branch on an engine's
name elsewhere is engine knowledge outside the engine's module, which the next engine
would have to find and extend.

Read with the ``ast`` module, every module of the package outside shearbox/engines/ is
flagged, with file:line, where an engine name ("lammps", "liggghts", in any case), or a
module-level constant that holds one, or an engine instance's ``.name``:

* is compared: ``==``, ``!=``, ``is``, ``in``, also as a member of the tuple, list or set
  compared against (``name in ("lammps", "liggghts")``), or is a ``match`` case;
* is a key: of a dict literal (a table keyed by engine, looked up by the case's engine
  name), of a subscript (``RATES["lammps"]``), of ``.get``/``.pop``/``.setdefault``
  (``engines.get("liggghts")`` picks one engine by name), or a keyword named after an
  engine (``dict(lammps=...)``).

Allowed: shearbox/engines/ itself; the case schema's field, ``Literal[...]`` in
shearbox.model.case.EngineTable (a test of tests/test_engines.py holds it equal to the
registry); the law entries, a ``Law`` record's ``engines=`` and ``stable_dt_ratio_on=``
in shearbox/physics/laws.py (what an engine makes of a law: part of adding an engine,
docs/CONTRACTS.md). An engine name inside a tuple used as a key, as the cross-engine
page's series ``("spring", "liggghts")`` (shearbox.studies.pages.engines), labels results of
runs on that engine, not a branch on it, and is not flagged.
"""

from __future__ import annotations

import ast
import typing
from pathlib import Path

from shearbox.model.case import EngineTable

PACKAGE = Path(__file__).resolve().parents[2] / "shearbox"
#: the folder whose modules are the engines (allowed to know their own names)
ENGINES_DIR = "engines"
#: the law records' keywords that hold the law entries of each engine
LAW_ENTRY_KEYWORDS = ("engines", "stable_dt_ratio_on")
#: the class holding the case schema's list of engine names
SCHEMA_CLASS = "EngineTable"
#: the methods whose first argument is a key
KEY_METHODS = ("get", "pop", "setdefault")


def _modules(package: Path) -> dict[str, ast.Module]:
    return {path.relative_to(package).as_posix(): ast.parse(path.read_text(), str(path))
            for path in sorted(package.rglob("*.py"))}


def _aliases(trees: dict[str, ast.Module], names: frozenset[str]) -> tuple[set[str], set[str]]:
    """(module-level constants holding an engine name, module-level engine instances: a
    name bound to a call of a class defined in the same module), over the whole package."""
    constants, instances = set(), set()
    for tree in trees.values():
        classes = {node.name for node in tree.body if isinstance(node, ast.ClassDef)}
        for node in tree.body:
            if isinstance(node, ast.Assign):
                targets, value = node.targets, node.value
            elif isinstance(node, ast.AnnAssign) and node.value is not None:
                targets, value = [node.target], node.value
            else:
                continue
            bound = {t.id for t in targets if isinstance(t, ast.Name)}
            if isinstance(value, ast.Constant) and isinstance(value.value, str) \
                    and value.value.lower() in names:
                constants |= bound
            elif isinstance(value, ast.Call) and isinstance(value.func, ast.Name) \
                    and value.func.id in classes:
                instances |= bound
    return constants, instances


class _Finder(ast.NodeVisitor):
    def __init__(self, module: str, names: frozenset[str], constants: set[str],
                 instances: set[str]):
        self.module, self.names = module, names
        self.constants, self.instances = constants, instances
        self.found: list[str] = []
        self._allowed: set[int] = set()    # ids of the nodes an exemption covers

    # ------------------------------------------------------------------ what is an engine name
    def _named(self, node: ast.AST) -> str | None:
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and node.value.lower() in self.names:
            return repr(node.value)
        if isinstance(node, ast.Name) and node.id in self.constants:
            return node.id
        if isinstance(node, ast.Attribute):
            if node.attr in self.constants:
                return ast.unparse(node)
            if node.attr == "name" and (
                    (isinstance(node.value, ast.Name) and node.value.id in self.instances)
                    or (isinstance(node.value, ast.Attribute) and node.value.attr in self.instances)
                    or (isinstance(node.value, ast.Call) and isinstance(node.value.func, ast.Attribute)
                        and node.value.func.attr == "default")):
                return ast.unparse(node)
        return None

    def _named_in(self, node: ast.AST) -> str | None:
        """An engine name as the node or as a member of a tuple, list or set literal."""
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return next((n for n in map(self._named, node.elts) if n), None)
        return self._named(node)

    def _flag(self, node: ast.AST, what: str, name: str) -> None:
        if id(node) not in self._allowed:
            self.found.append(f"shearbox/{self.module}:{node.lineno}: {what} {name}: "
                              f"{ast.unparse(node)[:100]}")

    # ------------------------------------------------------------------ exemptions
    def visit_ClassDef(self, node: ast.ClassDef) -> None:
        if self.module == "model/case.py" and node.name == SCHEMA_CLASS:
            for sub in ast.walk(node):
                if isinstance(sub, ast.Subscript) and ast.unparse(sub.value).endswith("Literal"):
                    self._allowed.update(id(n) for n in ast.walk(sub))
        self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        func = node.func
        if self.module == "physics/laws.py" and isinstance(func, ast.Name) and func.id == "Law":
            for keyword in node.keywords:
                if keyword.arg in LAW_ENTRY_KEYWORDS:
                    self._allowed.update(id(n) for n in ast.walk(keyword.value))
        if isinstance(func, ast.Attribute) and func.attr in KEY_METHODS and node.args \
                and (name := self._named(node.args[0])):
            self._flag(node, f".{func.attr}() keyed by", name)
        for keyword in node.keywords:
            if keyword.arg is not None and keyword.arg.lower() in self.names:
                self._flag(node, "keyword named", keyword.arg)
        self.generic_visit(node)

    # ------------------------------------------------------------------ what is flagged
    def visit_Compare(self, node: ast.Compare) -> None:
        for operand in (node.left, *node.comparators):
            if name := self._named_in(operand):
                self._flag(node, "compares", name)
                break
        self.generic_visit(node)

    def visit_Dict(self, node: ast.Dict) -> None:
        for key in node.keys:
            if key is not None and (name := self._named(key)):
                self._flag(node, "a dict keyed by", name)
                break
        self.generic_visit(node)

    def visit_Subscript(self, node: ast.Subscript) -> None:
        if name := self._named_in(node.slice):
            self._flag(node, "a subscript by", name)
        self.generic_visit(node)

    def visit_MatchValue(self, node: ast.MatchValue) -> None:
        if name := self._named(node.value):
            self._flag(node, "a match case on", name)
        self.generic_visit(node)


def engine_name_uses(package: Path, names: frozenset[str]) -> list[str]:
    """``file:line: what`` of every flagged use in the package's modules outside its
    engines folder (the module docstring says what is flagged and what is allowed)."""
    trees = _modules(package)
    constants, instances = _aliases(trees, names)
    found = []
    for module, tree in trees.items():
        if module.split("/")[0] == ENGINES_DIR:
            continue
        finder = _Finder(module, names, constants, instances)
        # the exemptions (a class, a call) are seen before what they hold: the visit of a
        # node marks its children allowed before it visits them
        finder.visit(tree)
        found += finder.found
    return found


#: the names a case file may give (the schema's, which tests/test_engines.py holds equal to
#: the registry's; read from the schema, this test runs on a tree without the registry too)
ENGINE_NAMES = frozenset(typing.get_args(EngineTable.model_fields["name"].annotation))


def test_no_module_outside_the_engines_compares_an_engine_name():
    found = engine_name_uses(PACKAGE, ENGINE_NAMES)
    assert not found, ("ask the engine (shearbox.engines: case.engine, engines.get(name)) "
                       "instead of comparing its name:\n" + "\n".join(found))


SNIPPETS = {
    'if case.model.engine.name == "liggghts":\n    pass\n': "compares 'liggghts'",
    'ok = name != "LAMMPS"\n': "compares 'LAMMPS'",
    'ok = name in ("lammps", "liggghts")\n': "compares 'lammps'",
    'RATES = {"lammps": 5.0e6}\n': "a dict keyed by 'lammps'",
    'rate = RATES["liggghts"]\n': "a subscript by 'liggghts'",
    'rate = RATES.get("liggghts", 1.0)\n': ".get() keyed by 'liggghts'",
    'engine = engines.get("lammps")\n': ".get() keyed by 'lammps'",
    'RATES = dict(lammps=5.0e6)\n': "keyword named lammps",
    'match name:\n    case "liggghts":\n        pass\n': "a match case on 'liggghts'",
    'NAME = "liggghts"\nok = name == NAME\n': "compares NAME",
    'ok = name == liggghts.NAME\n': "compares liggghts.NAME",
    'ok = name == LIGGGHTS.name\n': "compares LIGGGHTS.name",
    'ok = name == engines.default().name\n': "compares engines.default().name",
}


def _scan(tmp_path: Path, files: dict[str, str]) -> list[str]:
    package = tmp_path / "pkg"
    for name, text in files.items():
        (package / name).parent.mkdir(parents=True, exist_ok=True)
        (package / name).write_text(text)
    return engine_name_uses(package, frozenset({"lammps", "liggghts"}))


def test_the_scanner_finds_what_it_looks_for(tmp_path):
    # an engine module's instance and constant, which the uses outside it refer to
    engine_module = ('NAME = "liggghts"\nclass Liggghts:\n    name = NAME\n'
                     'LIGGGHTS = Liggghts()\n')
    for number, (text, said) in enumerate(SNIPPETS.items()):
        found = _scan(tmp_path / str(number), {"engines/liggghts.py": engine_module,
                                               "module.py": text})
        assert len(found) == 1 and said in found[0], (text, found)


def test_the_scanner_lets_through_what_it_allows(tmp_path):
    allowed = {
        # the engines themselves
        "engines/lammps.py": 'def refusal(name):\n    return name == "lammps"\n',
        # the case schema's field and its default
        "model/case.py": ('class EngineTable:\n    name: Literal["lammps", "liggghts"] = "lammps"\n'),
        # the law entries
        "physics/laws.py": ('SPRING = Law(name="spring", engines={"lammps": "a", "liggghts": "b"},\n'
                    '             stable_dt_ratio_on={"liggghts": 0.33})\n'),
        # a series label of results, a value passed on, words in a message
        "pages.py": ('STYLE = {("spring", "liggghts"): "--"}\n'
                     'limit = law.stable_ratio("linear", "liggghts")\n'
                     'text = f"law {law!r} is not available on engine \'liggghts\'"\n'),
    }
    assert _scan(tmp_path, allowed) == []
    # the exemptions hold only where they are: the schema's Literal in another class, a
    # law entry's dict outside a Law record
    elsewhere = {"model/case.py": 'class Other:\n    ok = {"lammps": 1}\n',
                 "physics/laws.py": 'TABLE = {"liggghts": 0.33}\n'}
    assert len(_scan(tmp_path / "elsewhere", elsewhere)) == 2
