"""A study on disk: build its run folder, run its stages, resume where it stopped.

Layout (docs/CONTRACTS.md): DIR/study.json, DIR/case.json (the resolved case),
DIR/specimens/<id>/ (in.pack, initial.data -> packed.data), DIR/tests/<id>/ (test.json,
manifest.json, in.compact, in.shear -> assembled.data, compacted.data, compact.csv,
shear.csv, sheared.data). Every folder has a status.json.

Rules:
- a stage whose status is "done" and whose output file exists is never rerun;
- stage outputs are written under temporary names and renamed on success, so a partial
  file never looks finished; the shear series is the exception: its raw file grows as the
  run goes and is converted to shear.csv even when the run fails (status says so);
- one failed test (or specimen) does not stop the others.
"""

from __future__ import annotations

import datetime as _dt
import fnmatch
import hashlib
import json
import math
import os
import platform
import sys
import threading
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shearbox import __version__ as VERSION
from shearbox import deck, geometry, laws, paths, strength, units
from shearbox.case import Case, SpecimenSpec, TestSpec, case_from_dict, load_case
from shearbox.runner import RunError, RunInterrupted, run_deck, engine_version

SERIES_COLUMNS = ("step", "time_s", "disp_m", "fx_box_n", "fx_upper_n", "tau_pa", "fy_plate_n",
                  "sigma_plate_pa", "fy_bottom_n", "plate_y_m", "ke_j", "contacts",
                  "sliding_fraction")
SPECIMEN_STAGES = ("pack",)
TEST_STAGES = ("compact", "shear")
STAGE_OUTPUT = {"pack": "packed.data", "compact": "compacted.data", "shear": "shear.csv"}


class StudyError(ValueError):
    """A run folder that cannot be used as asked (one line)."""


# --------------------------------------------------------------------------- json helpers
def _write_json(path: Path, data: dict) -> None:
    paths.write_atomically(path, json.dumps(data, indent=2, sort_keys=False, allow_nan=True) + "\n")


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text())


_status_lock = threading.Lock()


def read_status(folder: Path, stages: tuple[str, ...]) -> dict:
    path = folder / "status.json"
    if path.exists():
        try:
            status = _read_json(path)
        except json.JSONDecodeError:
            status = {}
    else:
        status = {}
    status.setdefault("stages", {})
    for stage in stages:
        status["stages"].setdefault(stage, "pending")
    status.setdefault("error", None)
    status.setdefault("warnings", [])
    status.setdefault("wall_s", {})
    status.setdefault("steps", {})
    return status


def write_status(folder: Path, status: dict) -> None:
    with _status_lock:
        _write_json(folder / "status.json", status)


def stage_done(folder: Path, status: dict, stage: str) -> bool:
    outputs = [STAGE_OUTPUT[stage]] + (["compacted.restart"] if stage == "compact" else [])
    return status["stages"].get(stage) == "done" and all((folder / f).exists() for f in outputs)


# --------------------------------------------------------------------------- test.json
def test_record(case: Case, test: TestSpec, split_height: float | None = None) -> dict:
    m = case.model
    spec = deck.test_contact_spec(case, test)
    return {
        "test_id": test.test_id, "specimen_id": test.specimen.specimen_id, "law": test.law,
        "n_particles": test.specimen.n_particles, "seed": test.specimen.seed,
        "sigma_pa": test.sigma_pa, "width_m": m.box.width_m,
        "thickness_m": m.particles.thickness_m, "box_height_m": m.box.height_m,
        "split_height_m": split_height, "velocity_m_s": m.shear.velocity_m_s,
        "shear_distance_m": m.shear.distance_m, "dt_s": m.time.dt_s,
        "d_min_m": m.particles.d_min_m, "d_max_m": m.particles.d_max_m, "d50_m": case.d50_m,
        "grain_density_kg_m3": m.particles.density_kg_m3, "mu": m.contact.mu,
        "kn_n_per_m": m.contact.kn_n_per_m, "ks_n_per_m": m.contact.ks_n_per_m,
        "damping_ratio": m.shear.damping_ratio,
        "contact": {k: v for k, v in spec.__dict__.items()},
        "load_n": units.stress_to_force(test.sigma_pa, m.box.width_m, m.particles.thickness_m),
        "record_every_steps": m.output.record_every_steps,
        "gravity_m_s2": m.packing.gravity_m_s2,
        "shear_stop": m.shear.stop,
        "stop_rule": strength.StopRule.from_shear_table(m.shear, case.d50_m).to_dict(),
    }


def _parameters_hash(record: dict) -> str:
    data = {k: v for k, v in record.items() if k != "split_height_m"}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def manifest(case: Case, record: dict | None, engine_line: str | None) -> dict:
    import jinja2
    import pydantic

    source = Path(case.source)
    return {
        "shearbox_version": VERSION,
        "python": sys.version.split()[0], "platform": platform.platform(),
        "numpy": np.__version__, "jinja2": jinja2.__version__, "pydantic": pydantic.__version__,
        "engine": (os.environ.get("SHEARBOX_LMP") or "lmp_shearbox"
                   if case.model.engine.name == "lammps" else case.model.engine.name),
        "engine_version": engine_line,
        "case_file": str(source),
        "case_file_sha256": hashlib.sha256(source.read_bytes()).hexdigest() if source.is_file() else None,
        "case_sha256": case.digest(),
        "parameters_sha256": _parameters_hash(record) if record else None,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


# --------------------------------------------------------------------------- build
def build(case: Case, out_dir: Path) -> Path:
    """Write the run folder of a study (decks, resolved case, manifests). Building again
    into a folder of the same study rewrites the decks and keeps every result; a folder
    of another study is refused."""
    out_dir = Path(out_dir)
    study_file = out_dir / "study.json"
    if study_file.exists():
        old = _read_json(study_file)
        if old.get("case_sha256") != case.digest():
            raise StudyError(f"{out_dir} holds another study (case hash differs): "
                             "use a new output folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        engine_line = engine_version(engine_arguments(case).get("engine"))
    except FileNotFoundError:   # LIGGGHTS absent: the decks can still be built
        engine_line = None
    _write_json(out_dir / "case.json", case.to_dict())
    _write_json(study_file, {
        "name": case.model.study.name, "case_file": case.source, "case_sha256": case.digest(),
        "specimens": [s.specimen_id for s in case.specimens()],
        "tests": [{"test_id": t.test_id, "specimen_id": t.specimen.specimen_id, "law": t.law,
                   "sigma_pa": t.sigma_pa} for t in case.tests()],
        "warnings": list(case.warnings),
    })
    for spec in case.specimens():
        folder = out_dir / "specimens" / spec.specimen_id
        folder.mkdir(parents=True, exist_ok=True)
        if not stage_done(folder, read_status(folder, SPECIMEN_STAGES), "pack"):
            deck.write_pack_deck(case, spec, folder)
        if not (folder / "initial.data").exists():
            deck.write_initial_data(case, spec, folder)
        _write_json(folder / "manifest.json", manifest(case, None, engine_line))
        write_status(folder, read_status(folder, SPECIMEN_STAGES))
    for test in case.tests():
        folder = out_dir / "tests" / test.test_id
        folder.mkdir(parents=True, exist_ok=True)
        status = read_status(folder, TEST_STAGES)
        deck.write_test_decks(case, test, folder,
                              skip=tuple(s for s in TEST_STAGES if stage_done(folder, status, s)))
        record = test_record(case, test)
        if (folder / "test.json").exists():   # keep the split height found after packing
            record["split_height_m"] = _read_json(folder / "test.json").get("split_height_m")
        _write_json(folder / "test.json", record)
        _write_json(folder / "manifest.json", manifest(case, record, engine_line))
        write_status(folder, read_status(folder, TEST_STAGES))
    return out_dir


def load_run_folder(out_dir: Path) -> Case:
    out_dir = Path(out_dir)
    if not (out_dir / "case.json").exists():
        raise StudyError(f"{out_dir} is not a shearbox run folder (no case.json)")
    data = _read_json(out_dir / "case.json")
    study = _read_json(out_dir / "study.json")
    return case_from_dict(data, study.get("case_file", str(out_dir / "case.json")))


# --------------------------------------------------------------------------- series
def raw_to_series(raw_path: Path, test: dict, sliding_available: bool) -> tuple[list[list[float]], int]:
    """Rows of the tidy series from a fix print file; lines cut short (a killed run) are
    dropped and counted."""
    rows, dropped = [], 0
    if not raw_path.exists():
        return rows, 0
    area = test["width_m"] * test["thickness_m"]
    seen: set[int] = set()
    for line in raw_path.read_text(errors="replace").splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        words = line.split()
        if len(words) != len(deck.RAW_COLUMNS):
            dropped += 1
            continue
        try:
            v = dict(zip(deck.RAW_COLUMNS, (float(w) for w in words)))
        except ValueError:
            dropped += 1
            continue
        if int(v["step"]) in seen:
            continue    # a segment's first record repeats the last of the one before
        seen.add(int(v["step"]))
        sliding = v["sliding_fraction"] if sliding_available else math.nan
        rows.append([int(v["step"]), v["time_s"], v["disp_m"], v["fx_box_n"], v["fx_upper_n"],
                     v["fx_box_n"] / area, v["fy_plate_n"], v["fy_plate_n"] / area,
                     v["fy_bottom_n"], v["plate_y_m"], v["ke_j"], v["contacts"], sliding])
    return rows, dropped


def write_series(rows: list[list[float]], path: Path) -> None:
    lines = [",".join(SERIES_COLUMNS)]
    lines += [",".join([str(r[0])] + [repr(float(x)) for x in r[1:]]) for r in rows]
    paths.write_atomically(path, "\n".join(lines) + "\n")


# --------------------------------------------------------------------------- stages
@dataclass
class Outcome:
    name: str
    ok: bool
    message: str = ""
    wall_s: dict = field(default_factory=dict)


def _fail(folder: Path, status: dict, stage: str, error: Exception | str) -> str:
    text = str(error)
    status["stages"][stage] = "failed"
    status["error"] = f"{stage}: {text}"
    write_status(folder, status)
    return text


def engine_arguments(case: Case) -> dict:
    """run_deck's engine and end marker for the case's engine (nothing for LAMMPS, whose
    defaults they are; shearbox.liggghts for LIGGGHTS)."""
    if case.model.engine.name == "lammps":
        return {}
    from shearbox import liggghts
    return {"engine": liggghts.executable(), "end_marker": liggghts.END_MARKER}


def _run_stage(case: Case, folder: Path, status: dict, stage: str, name: str, np_ranks: int,
               progress: bool | None, position: int):
    """Mark a stage running, run its deck (in.<stage> -> log.<stage>) and record its wall
    seconds and last step in the status. The engine's errors and interrupts propagate:
    what a failed stage leaves behind differs by stage, so the callers handle them."""
    status["stages"][stage] = "running"
    status["error"] = None
    write_status(folder, status)
    result = run_deck(folder, f"in.{stage}", f"log.{stage}", np=np_ranks,
                      total_steps=deck.stage_steps(case, stage), label=f"{stage} {name}",
                      position=position, progress=progress, **engine_arguments(case))
    status["wall_s"][stage] = round(result.wall_s, 2)
    status["steps"][stage] = result.last_step
    return result


def pack_specimen(case: Case, spec: SpecimenSpec, out_dir: Path, np_ranks: int = 1,
                  progress: bool | None = None, position: int = 0) -> Outcome:
    folder = out_dir / "specimens" / spec.specimen_id
    status = read_status(folder, SPECIMEN_STAGES)
    if stage_done(folder, status, "pack"):
        return Outcome(spec.specimen_id, True, "already packed", status["wall_s"])
    try:
        result = _run_stage(case, folder, status, "pack", spec.specimen_id, np_ranks,
                            progress, position)
    except (KeyboardInterrupt, RunInterrupted):
        _fail(folder, status, "pack", "interrupted")
        return Outcome(spec.specimen_id, False, "interrupted")
    except (RunError, FileNotFoundError) as error:
        return Outcome(spec.specimen_id, False, _fail(folder, status, "pack", error))
    if result.halted_at is None:
        return Outcome(spec.specimen_id, False, _fail(
            folder, status, "pack",
            f"not settled: the settling criterion (KE per grain < {case.model.packing.ke_ratio} "
            f"m50 g d50) was not met within packing.max_time_s = {case.model.packing.max_time_s} s; "
            "raise it or check the log"))
    (folder / "packed.data.part").replace(folder / "packed.data")
    status["stages"]["pack"] = "done"
    write_status(folder, status)
    return Outcome(spec.specimen_id, True, f"packed in {result.wall_s:.1f} s", status["wall_s"])


#: the files of a packed specimen that another run folder may take over
_PACKED_FILES = ("packed.data", "log.pack", "status.json")


def _without_comments(path: Path) -> list[str]:
    """The lines of a deck or data file that LAMMPS reads (its '#' comments name the
    case file the deck came from, which may differ between equal decks)."""
    return [line for line in path.read_text().splitlines() if not line.lstrip().startswith("#")]


def adopt_specimens(case: Case, out_dir: Path, source_dir: Path) -> list[str]:
    """Take over packed specimens from another run folder (built) instead of packing
    them again. A specimen is taken only when its packing deck (in.pack) and its initial
    state (initial.data) are, comments aside, the ones this case wrote, so the packed state
    is the one this case would produce. Returns one line per specimen taken or refused
(specimens already packed here, or not packed there, are passed over in silence)."""
    out_dir, source_dir = Path(out_dir), Path(source_dir)
    if not (source_dir / "specimens").is_dir():
        raise StudyError(f"{source_dir} is not a run folder with specimens")
    lines = []
    for spec in case.specimens():
        mine = out_dir / "specimens" / spec.specimen_id
        theirs = source_dir / "specimens" / spec.specimen_id
        if (stage_done(mine, read_status(mine, SPECIMEN_STAGES), "pack")
                or not stage_done(theirs, read_status(theirs, SPECIMEN_STAGES), "pack")):
            continue   # nothing to take, or nothing to take it from
        differs = [name for name in ("in.pack", "initial.data")
                   if not (theirs / name).is_file()
                   or _without_comments(theirs / name) != _without_comments(mine / name)]
        if differs:
            lines.append(f"{spec.specimen_id}: {' and '.join(differs)} differ from "
                         f"{source_dir}'s; will pack")
            continue
        for name in _PACKED_FILES:   # status.json last: "done" only once the data is here
            if not (theirs / name).is_file():
                continue
            tmp = mine / (name + ".adopt")
            tmp.write_bytes((theirs / name).read_bytes())
            tmp.replace(mine / name)
        lines.append(f"{spec.specimen_id}: packed specimen taken from {theirs}")
    return lines


def assemble(case: Case, test: TestSpec, out_dir: Path) -> geometry.BoxLayout:
    """packed.data of the test's specimen -> assembled.data (the shear box around it)."""
    m = case.model
    packed = out_dir / "specimens" / test.specimen.specimen_id / "packed.data"
    atoms = geometry.read_atoms(packed)
    grains = geometry.Atoms(type=atoms.type[atoms.type == geometry.GRAIN],
                            diameter=atoms.diameter[atoms.type == geometry.GRAIN],
                            x=atoms.x[atoms.type == geometry.GRAIN],
                            y=atoms.y[atoms.type == geometry.GRAIN])
    if len(grains) != test.specimen.n_particles:
        raise StudyError(f"{packed}: {len(grains)} grains, expected {test.specimen.n_particles}")
    box, layout = geometry.assemble_shear_box(
        grains, m.box.width_m, m.box.height_m, case.wall_disc_diameter_m, m.particles.d_max_m,
        m.box.split_fraction, case.flange_length_m, case.plate_gap_m, m.shear.distance_m)
    expected = deck.compact_context(case, test)
    if layout.n_plate != expected["n_plate"] or layout.bottom_ids != (
            test.specimen.n_particles + 1, test.specimen.n_particles + layout.n_bottom):
        raise StudyError("assembled box does not match the decks (plate or bottom ids)")
    folder = out_dir / "tests" / test.test_id
    geometry.write_data(folder / "assembled.data", box, layout.bounds, deck.areal_densities(case),
                        title=f"shearbox assembled box for {test.test_id}")
    _write_json(folder / "layout.json", layout.to_dict())
    record = _read_json(folder / "test.json")
    record["split_height_m"] = layout.split_height_m
    _write_json(folder / "test.json", record)
    return layout


def _specimen_ready(test: TestSpec, out_dir: Path, folder: Path, status: dict) -> str | None:
    spec_status = read_status(out_dir / "specimens" / test.specimen.specimen_id, SPECIMEN_STAGES)
    if spec_status["stages"]["pack"] == "done":
        return None
    text = f"specimen {test.specimen.specimen_id} is not packed: {spec_status.get('error')}"
    status["error"] = text
    write_status(folder, status)
    return text


def run_compaction(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
                   progress: bool | None = None, position: int = 0) -> Outcome:
    """The compaction stage of one test (assemble the box, load the plate until at rest);
    done already: nothing to do. A new compaction voids any earlier shear."""
    folder = out_dir / "tests" / test.test_id
    status = read_status(folder, TEST_STAGES)
    if stage_done(folder, status, "compact"):
        return Outcome(test.test_id, True, "already compacted", status["wall_s"])
    if (text := _specimen_ready(test, out_dir, folder, status)) is not None:
        return Outcome(test.test_id, False, text)
    record = _read_json(folder / "test.json")
    sliding = laws.law(test.law).pair_output
    notes = []
    status["stages"]["shear"] = "pending"
    status.pop("shear_segments", None)
    try:
        layout = assemble(case, test, out_dir)
        status["warnings"] = list(layout.notes)
        result = _run_stage(case, folder, status, "compact", test.test_id, np_ranks,
                            progress, position)
    except (KeyboardInterrupt, RunInterrupted):
        _fail(folder, status, "compact", "interrupted")
        return Outcome(test.test_id, False, "interrupted")
    except (RunError, FileNotFoundError, StudyError, ValueError) as error:
        rows, _ = raw_to_series(folder / "compact.raw", record, sliding)
        write_series(rows, folder / "compact.csv")
        return Outcome(test.test_id, False, _fail(folder, status, "compact", error))
    rows, dropped = raw_to_series(folder / "compact.raw", record, sliding)
    write_series(rows, folder / "compact.csv")
    if result.halted_at is None:
        c = case.model.compaction
        text = (f"compaction criterion not met within compaction.max_time_s = {c.max_time_s} s "
                f"(plate force within {c.force_tolerance} of sigma W t, plate speed < "
                f"{c.plate_speed_m_s} m/s, KE ratio < {c.ke_ratio}); sheared anyway")
        status["warnings"].append(text)
        notes.append(text)
    (folder / "compacted.data.part").replace(folder / "compacted.data")
    (folder / "compacted.restart.part").replace(folder / "compacted.restart")
    status["stages"]["compact"] = "done"
    write_status(folder, status)
    return Outcome(test.test_id, True, "; ".join(notes) or "compacted", status["wall_s"])


def _truncate_raw(raw: Path, last_step: int) -> None:
    """Drop the rows a killed run wrote after its last restart (at ``last_step``)."""
    if not raw.exists():
        return
    kept = []
    for line in raw.read_text(errors="replace").splitlines():
        words = line.split()
        if line.startswith("#") or not words:
            kept.append(line)
            continue
        try:
            if int(float(words[0])) > last_step:
                continue
        except ValueError:
            continue
        kept.append(line)
    paths.write_atomically(raw, "\n".join(kept) + "\n")


#: what a shear leaves in its folder while it runs (removed when it starts afresh)
_SHEAR_FILES = ("shear.raw", "shear.csv", "sheared.data.part", "diag.local", "stop.lmp",
                "stop_check.json")


def run_shear(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
              progress: bool | None = None, position: int = 0) -> Outcome:
    """The shear stage of one compacted test: one LAMMPS run in segments
    (templates/shear.lmp.j2), the stop rule checked between them by shearbox.stop_check.
    An interrupted or failed shear resumes from the restart of its last segment."""
    from shearbox import stop_check

    folder = out_dir / "tests" / test.test_id
    status = read_status(folder, TEST_STAGES)
    if stage_done(folder, status, "shear"):
        return Outcome(test.test_id, True, "already sheared", status["wall_s"])
    if not stage_done(folder, status, "compact"):
        return Outcome(test.test_id, False, f"test {test.test_id} is not compacted")
    record = _read_json(folder / "test.json")
    sliding = laws.law(test.law).pair_output
    plan = deck.shear_plan(case)
    variables: dict = {"python": sys.executable}
    restarts = stop_check.restart_files(folder)
    if restarts and (folder / "shear.raw").exists():
        step, restart = restarts[-1]
        _truncate_raw(folder / "shear.raw", step)
        variables.update({"resume": "1", "restart_in": restart.name,
                          "segment_end": plan.segment_ends(after=step)})
        status["warnings"].append(f"shear resumed from {restart.name} (step {step})")
    else:
        for stale in _SHEAR_FILES:
            (folder / stale).unlink(missing_ok=True)
        for _, path in restarts:
            path.unlink()
        status["wall_s"]["shear"] = 0.0
    stop_check.write_stop(folder, False)
    status["stages"]["shear"] = "running"
    status["error"] = None
    write_status(folder, status)
    earlier = float(status["wall_s"].get("shear", 0.0))
    try:
        result = run_deck(folder, "in.shear", "log.shear", np=np_ranks,
                          total_steps=plan.max_steps, label=f"shear {test.test_id}",
                          position=position, progress=progress, variables=variables,
                          **engine_arguments(case))
    except (KeyboardInterrupt, RunInterrupted):
        rows, _ = raw_to_series(folder / "shear.raw", record, sliding)
        write_series(rows, folder / "shear.csv")
        _fail(folder, status, "shear", f"interrupted (shear.csv holds the {len(rows)} rows "
              "recorded so far; rerun to resume from the last segment)")
        return Outcome(test.test_id, False, "interrupted")
    except (RunError, FileNotFoundError) as error:
        rows, _ = raw_to_series(folder / "shear.raw", record, sliding)
        write_series(rows, folder / "shear.csv")
        text = _fail(folder, status, "shear", f"{error}\n(shear.csv holds the {len(rows)} "
                     "rows recorded before the failure)")
        _diagnose(folder)
        return Outcome(test.test_id, False, text)
    status["wall_s"]["shear"] = round(earlier + result.wall_s, 2)
    status["steps"]["shear"] = result.last_step
    rows, _ = raw_to_series(folder / "shear.raw", record, sliding)
    write_series(rows, folder / "shear.csv")
    check_file = folder / stop_check.CHECK_FILE
    found = _read_json(check_file) if check_file.exists() else {
        "met": False, "reason": "the stop rule was never checked"}
    status["shear_stop"] = {"rule": record.get("shear_stop", "distance"),
                            "met": bool(found.get("met")), "reason": found.get("reason", "")}
    notes = []
    if record.get("shear_stop") == "critical_state" and not found.get("met"):
        text = ("hard limit shear.distance_m reached before the stop rule was met: "
                + str(found.get("reason", "")))
        status["warnings"].append(text)
        notes.append(text)
    if (folder / "sheared.data.part").exists():
        (folder / "sheared.data.part").replace(folder / "sheared.data")
    for _, path in stop_check.restart_files(folder):
        path.unlink()
    status["stages"]["shear"] = "done"
    write_status(folder, status)
    notes += _diagnose(folder)
    return Outcome(test.test_id, True, "; ".join(notes) or "done", status["wall_s"])


def run_test(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
             progress: bool | None = None, position: int = 0) -> Outcome:
    """Both stages of one test: compaction (unless done), then the shear."""
    compacted = run_compaction(case, test, out_dir, np_ranks, progress, position)
    if not compacted.ok:
        return compacted
    sheared = run_shear(case, test, out_dir, np_ranks, progress, position)
    notes = [o.message for o in (compacted, sheared)
             if o.message and o.message not in ("compacted", "already compacted", "done")]
    return Outcome(test.test_id, sheared.ok, "; ".join(notes) or "done",
                   read_status(out_dir / "tests" / test.test_id, TEST_STAGES)["wall_s"])


def _diagnose(folder: Path) -> list[str]:
    """diagnostics.json of a sheared test (shearbox.stability); its warnings, each
    prefixed 'UNSTABLE' so that the run's log shows them."""
    from shearbox import stability
    try:
        found = stability.diagnose_folder(folder)
    except (OSError, ValueError, KeyError) as error:
        return [f"diagnostics failed: {error}"]
    return [f"UNSTABLE: {w}" for w in found["warnings"]]


# --------------------------------------------------------------------------- the study
def select_tests(case: Case, patterns: list[str] | None) -> tuple[list[SpecimenSpec], list[TestSpec]]:
    """The tests whose id matches one of the glob patterns (all without patterns), and
    the specimens they need. A pattern that matches nothing is an error naming it."""
    tests = case.tests()
    if patterns:
        for pattern in patterns:
            if not any(fnmatch.fnmatchcase(t.test_id, pattern) for t in tests):
                raise StudyError(f"--tests {pattern!r} matches none of the study's "
                                 f"{len(tests)} tests (e.g. {tests[0].test_id})")
        tests = [t for t in tests if any(fnmatch.fnmatchcase(t.test_id, p) for p in patterns)]
    needed = {t.specimen.specimen_id for t in tests}
    return [s for s in case.specimens() if s.specimen_id in needed], tests


def _result(future):
    """future.result(), waiting in short slices: a wait without a timeout does not let
    the main thread see Ctrl-C or SIGTERM until the LAMMPS run ends."""
    while True:
        try:
            return future.result(timeout=0.5)
        except FutureTimeout:
            continue


def run_study(case: Case, out_dir: Path, jobs: int = 1, np_ranks: int = 1,
              progress: bool | None = None, log=print,
              patterns: list[str] | None = None) -> list[Outcome]:
    """Pack every specimen, then run every test; ``jobs`` at a time. ``patterns`` (globs
    on the test id) restrict both to some tests, e.g. to share a study between processes
    that each take other tests. Returns one Outcome per specimen and test; never raises
    for a failed test. This is the local executor (shearbox.executors.local): every stage
    runs under its folder's lock."""
    from shearbox.executors import local

    return local.run_study(case, out_dir, jobs, np_ranks, progress, log, patterns)


def resolve(source: Path, out_dir: Path | None, engine: str | None = None) -> tuple[Case, Path]:
    """A case file (built into out_dir, default runs/<study name>) or a run folder.

    ``engine`` (--engine) runs a case file on another engine than its ``[engine]`` table
    names; its default folder is then runs/<study name>-<engine>, beside the other
    engine's. A run folder keeps the engine it was built for."""
    source = Path(source)
    if source.is_dir():
        if out_dir is not None and Path(out_dir).resolve() != source.resolve():
            raise StudyError(f"-o {out_dir} given with a run folder {source}: run the folder itself")
        case = load_run_folder(source)
        if engine is not None and engine != case.model.engine.name:
            raise StudyError(f"--engine {engine} given with the run folder {source}, built for "
                             f"{case.model.engine.name}: run the case file with --engine "
                             "into a new folder")
        return case, source
    case = load_case(source, engine=engine)
    default_name = case.model.study.name
    if engine is not None and engine != _engine_in_file(source):
        default_name = f"{default_name}-{engine}"
    target = Path(out_dir) if out_dir is not None else Path("runs") / default_name
    build(case, target)
    return case, target


def _engine_in_file(path: Path) -> str:
    """The engine a case file names itself (lammps unless its [engine] table says otherwise)."""
    import tomllib

    table = tomllib.loads(Path(path).read_text()).get("engine", {})
    return str(table.get("name", "lammps")) if isinstance(table, dict) else "lammps"
