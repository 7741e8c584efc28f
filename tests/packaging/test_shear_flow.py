"""One shear stage goes down the layers once: the engine runs a segment, its raw output is
appended, the series is read, the stop rule and the diagnostics are computed from what was
read, and the results are written; the module that owns the segment loop does the run
folder's reading and writing, and what it calls for a computation gets data, not the folder.

The flow is traced (sys.setprofile) through a real shear of the 120-disc tiny case in two
segments (a few seconds; skipped without lmp_shearbox): every call from one shearbox module
into another is recorded, with whether it was handed a path inside the run folder. A
profile sees every call, so a helper passed down as a callback, or a module that goes back
to the folder for a record the stage already holds, shows in the trace."""

from __future__ import annotations

import sys
import tomllib
import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest

from executors.executor_helpers import tiny_case_dict
from sim_helpers import engine_has_pair

pytestmark = pytest.mark.lammps

REPO = Path(__file__).resolve().parents[2]
#: the run-folder layer and the layers below it: the code that opens a folder's files
#: (with the runner, whose engine process runs in the folder)
FILE_LAYERS_FROM = "shearbox.storage.readers"
#: the records a shear stage reads once and then holds
RECORD_READERS = ("read_test", "read_status", "read_segments")


def layer_ranks() -> dict[str, tuple[int, int]]:
    """shearbox module (or package) -> (its folder's layer, its layer inside the folder),
    0 the top: pyproject's contracts, the first on the folders, the others inside them."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    contracts = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]

    def names(layer: str) -> list[str]:
        return [name.strip() for name in layer.replace("|", ":").split(":")]

    folders = {name: rank for rank, layer in enumerate(contracts[0]["layers"])
               for name in names(layer)}
    # inside engines/ the interface calls its engine's methods (Engine.checked_executable
    # calls executable()): a dispatch through the interface, not a climb, so the engines
    # are one layer here
    inner = {name: rank for contract in contracts[1:]
             if not contract["name"].startswith("engines/")
             for rank, layer in enumerate(contract["layers"]) for name in names(layer)}
    ranks = {name: (rank, 0) for name, rank in folders.items()}
    for name, rank in inner.items():
        ranks[name] = (rank_of(name, ranks)[0], rank)
    return ranks


def rank_of(module: str, ranks: dict[str, tuple[int, int]]) -> tuple[int, int]:
    while module not in ranks:
        module = module.rpartition(".")[0]
        assert module, "a shearbox module outside every layer"
    return ranks[module]


@dataclass(frozen=True)
class Call:
    caller: str
    callee: str
    function: str
    stack: tuple[str, ...]   # the shearbox modules above it, outermost first
    handed_folder: bool      # an argument is a path in the run folder


def _inside(value, root: str) -> bool:
    return isinstance(value, (str, Path)) and str(value).startswith(root)


def trace(call, root: Path) -> list[Call]:
    """The calls between shearbox modules while ``call()`` runs. Frames of other code
    (pydantic running a validator, pandas a callback) count as the shearbox frame below them."""
    calls: list[Call] = []
    stack: list[str] = []            # one entry per frame: its shearbox module or None
    prefix = str(root)

    def profile(frame, event, arg):
        if event == "call":
            module = frame.f_globals.get("__name__", "")
            mine = module if module.startswith("shearbox") else None
            outer = next((m for m in reversed(stack) if m), None)
            if mine and outer and mine != outer:
                arguments = [frame.f_locals[name] for name in
                             frame.f_code.co_varnames[:frame.f_code.co_argcount]
                             if name in frame.f_locals]
                modules = tuple(dict.fromkeys(m for m in stack if m))
                calls.append(Call(outer, mine, frame.f_code.co_qualname, modules,
                                  any(_inside(a, prefix) for a in arguments)))
            stack.append(mine)
        elif event == "return" and stack:
            stack.pop()

    sys.setprofile(profile)
    try:
        call()
    finally:
        sys.setprofile(None)
    return calls


@pytest.fixture(scope="module")
def shear_trace(tmp_path_factory):
    if not engine_has_pair("gran/distance"):
        pytest.skip("engine has no pair style gran/distance (build lmp_shearbox)")
    from shearbox.run import study
    from shearbox.model.case import TimeStepWarning, parse_case

    raw = tiny_case_dict(stresses=("100 kPa",))
    root = tmp_path_factory.mktemp("flow")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, str(root / "tiny.toml"))
    out = study.build(case, root / "run")
    spec, test = case.specimens()[0], case.tests()[0]
    assert study.pack_specimen(case, spec, out, progress=False).ok
    assert study.run_compaction(case, test, out, progress=False).ok
    outcome = []
    calls = trace(lambda: outcome.append(study.run_shear(case, test, out, progress=False)), out)
    assert outcome[0].ok, outcome[0].message
    return calls


def _shown(calls: list[Call]) -> str:
    return "\n".join(f"  {c.caller} -> {c.callee}.{c.function}" for c in calls)


def _stage_module(calls: list[Call]) -> str:
    """The module that owns the segment loop: the one that starts the engine."""
    return next(c.caller for c in calls if c.callee == "shearbox.run.runner" and c.function == "run_deck")


def test_no_call_climbs_to_a_higher_layer_or_back_into_a_module_on_the_stack(shear_trace):
    ranks = layer_ranks()
    up = [c for c in shear_trace if rank_of(c.callee, ranks) < rank_of(c.caller, ranks)]
    assert not up, "calls up the layers:\n" + _shown(up)
    again = [c for c in shear_trace if c.callee in c.stack]
    assert not again, "modules entered again through another:\n" + _shown(again)


def test_only_the_stage_and_the_file_layers_are_handed_the_folder(shear_trace):
    ranks = layer_ranks()
    stage = _stage_module(shear_trace)
    # the stage, the runner (its engine process runs in the folder) and the file layers;
    # the stop rule and the diagnostics are handed what the stage read
    allowed = {stage, "shearbox.run.study", "shearbox.run.runner"}

    def handles_files(module: str) -> bool:
        return module in allowed or rank_of(module, ranks) >= ranks[FILE_LAYERS_FROM]

    wrong = [c for c in shear_trace if c.handed_folder
             and not (handles_files(c.caller) and handles_files(c.callee))]
    assert not wrong, f"handed the folder, though {stage} reads and writes it:\n" + _shown(wrong)


def test_each_record_is_read_once(shear_trace):
    reads = Counter(c.function for c in shear_trace
                    if c.callee == "shearbox.storage.runfolder" and c.function in RECORD_READERS)
    assert all(n <= 1 for n in reads.values()), reads


def test_each_segment_goes_engine_raw_series_rule_record(shear_trace):
    stage = _stage_module(shear_trace)
    own = [(c.callee.rpartition(".")[2], c.function) for c in shear_trace if c.caller == stage]
    steps = [("runner", "run_deck"), ("runfolder", "write_segments"),
             ("runfolder", "raw_to_series"), ("stop_check", "check"),
             ("runfolder", "write_stop_check")]
    found = [call for call in own if call in steps + [("diagnostics", "diagnose"),
                                                       ("runfolder", "write_diagnostics")]]
    # two segments, then the diagnostics of the finished shear and their record
    assert found == steps * 2 + [("diagnostics", "diagnose"),
                                 ("runfolder", "write_diagnostics")], own
