"""A study on disk: build its run folder, run its stages, resume where it stopped.

Layout (docs/CONTRACTS.md): DIR/study.json, DIR/case.json (the resolved case),
DIR/specimens/<id>/ (in.pack, initial.data -> packed.data), DIR/tests/<id>/ (test.json,
manifest.json, in.compact, in.shear -> assembled.data, compacted.data, compact.csv,
shear.csv, sheared.data). Every folder has a status.json. Every record in it is read and
written through shearbox.storage.runfolder; this module decides what to write, never how.

Rules:
- a stage whose status is "done" and whose output file exists is never rerun;
- stage outputs are written under temporary names and renamed on success, so a partial
  file never looks finished; the shear series is the exception: its raw file grows as the
  run goes and is converted to shear.csv even when the run fails (status says so);
- one failed test (or specimen) does not stop the others.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import fnmatch
import hashlib
import json
import platform
import re
import shlex
import shutil
import sys
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shearbox import engines, paths, provenance, units
from shearbox.io import rawfiles
from shearbox.physics import geometry
from shearbox.model import cost
from shearbox.storage import readers, runfolder
from shearbox.reduction import strength
from shearbox.run import deck, shear_stage
from shearbox.model.case import Case, SpecimenSpec, TestSpec, case_from_dict, load_case
from shearbox.errors import OutputError, ShearboxError, os_error_line
from shearbox.storage import locks
from shearbox.storage.runfolder import ErrorKind, StageError, StageState, Status
from shearbox.run.runner import RunError, RunInterrupted, engine_arguments, engine_version, run_deck

STAGE_OUTPUT = {"pack": rawfiles.PACKED_DATA, "compact": rawfiles.COMPACTED_DATA,
                "shear": rawfiles.SERIES_FILES["shear"]}


class StudyError(ShearboxError, ValueError):
    """A run folder that cannot be used as asked (one line)."""


def stage_done(folder: Path, status: Status, stage: str) -> bool:
    """Done in the status and its output on disk (a status alone may outlive its files)."""
    outputs = [STAGE_OUTPUT[stage]] + ([rawfiles.COMPACTED_RESTART] if stage == "compact" else [])
    return (status.state(stage) == StageState.done
            and all((folder / f).exists() for f in outputs))


# --------------------------------------------------------------------------- test.json
def test_record(case: Case, test: TestSpec,
                split_height: float | None = None) -> runfolder.TestRecord:
    case = case.for_law(test.law)     # the law's own [per_law] keys, where it has them
    m = case.model
    spec = deck.test_contact_spec(case, test)
    return runfolder.TestRecord(**{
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
    })


def _parameters_hash(record: runfolder.TestRecord) -> str:
    data = {k: v for k, v in record.as_dict().items() if k != "split_height_m"}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def manifest(case: Case, record: runfolder.TestRecord | None,
             engine_line: str | None, pack_np_ranks: int | None = None) -> runfolder.Manifest:
    import jinja2
    import pydantic

    source = Path(case.source)
    revision, dirty = provenance.git_revision()
    return runfolder.Manifest(**{
        "shearbox_version": provenance.version(), "git_revision": revision, "git_dirty": dirty,
        "pack_np_ranks": pack_np_ranks,
        "python": sys.version.split()[0], "platform": platform.platform(),
        "numpy": np.__version__, "jinja2": jinja2.__version__, "pydantic": pydantic.__version__,
        "engine": case.engine.manifest_name(),
        "engine_version": engine_line,
        "case_file": str(source),
        "case_file_sha256": hashlib.sha256(source.read_bytes()).hexdigest() if source.is_file() else None,
        "case_sha256": case.digest(),
        "parameters_sha256": _parameters_hash(record) if record else None,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    })


# --------------------------------------------------------------------------- build
def _folders_and_files(case: Case, out_dir: Path) -> tuple[list[Path], list[Path]]:
    """The folders a build creates and the records it writes in them."""
    folders = [runfolder.specimens_dir(out_dir), runfolder.tests_dir(out_dir)]
    files = [out_dir / runfolder.CASE_FILE, out_dir / runfolder.STUDY_FILE]
    for spec in case.specimens():
        folder = runfolder.specimen_folder(out_dir, spec.specimen_id)
        folders.append(folder)
        files += [folder / name for name in (rawfiles.DECKS["pack"], rawfiles.INITIAL_DATA,
                                             runfolder.MANIFEST_FILE, runfolder.STATUS_FILE)]
    for test in case.tests():
        folder = runfolder.test_folder(out_dir, test.test_id)
        folders.append(folder)
        files += [folder / name for name in (rawfiles.DECKS["compact"], rawfiles.DECKS["shear"],
                                             runfolder.TEST_FILE, runfolder.MANIFEST_FILE,
                                             runfolder.STATUS_FILE)]
    return folders, files


def check_output_folder(case: Case, out_dir: Path) -> None:
    """Everything :func:`build` can know about its folder before it writes anything: the
    folder is a folder (or does not exist yet) of no other study, nothing stands where a
    folder or record of the study must go, and the nearest existing folder can be written.
    One line (StudyError) naming the path and what to do otherwise."""
    out_dir = Path(out_dir)
    quoted = shlex.quote(str(out_dir))
    if out_dir.exists() and not out_dir.is_dir():
        raise StudyError(f"{quoted} is a file, not a folder: give -o a new folder or a run "
                         "folder of this study")
    if runfolder.is_run_folder(out_dir):
        old = runfolder.read_study(out_dir)
        if old.case_sha256 not in case.accepted_digests():
            raise StudyError(f"{quoted} holds another study (case hash differs): "
                             "use a new output folder")
    folders, files = _folders_and_files(case, out_dir)
    for folder in folders:
        if folder.exists() and not folder.is_dir():
            raise StudyError(f"{shlex.quote(str(folder))} is a file where the study's folder "
                             "must go: move it away or choose another -o")
    for path in files:
        if path.is_dir():
            raise StudyError(f"{shlex.quote(str(path))} is a folder where the study writes a "
                             "file: move it away or choose another -o")
    paths.check_writable(out_dir)


def build(case: Case, out_dir: Path) -> Path:
    """Write the run folder of a study (decks, resolved case, manifests). Building again
    into a folder of the same study rewrites the decks and keeps every result; a folder
    of another study is refused.

    Everything that can be checked is checked before the first write
    (:func:`check_output_folder`; the case itself was checked when it was read), so a
    refused build leaves the folder as it was. The study's records (case.json, then
    study.json, which makes the folder a run folder) are written last: a build that fails
    half-way (a full disk) leaves no folder that a corrected case is refused from as
    "another study". A failed write is one line naming the path (OutputError)."""
    out_dir = Path(out_dir)
    check_output_folder(case, out_dir)
    try:
        engine_line = engine_version(case.engine.executable())
    except FileNotFoundError:   # the engine absent: the decks can still be built
        engine_line = None
    # the first folder of out_dir's path that this build creates: a build that fails in
    # spite of the checks (a full disk, a specimen the random cloud cannot place) takes it
    # away again, so that a new folder is left as it was: absent
    created = out_dir
    while not created.parent.exists() and created.parent != created:
        created = created.parent
    created = None if created.exists() else created
    try:
        _write_run_folder(case, out_dir, engine_line)
    except BaseException as error:
        if created is not None:
            shutil.rmtree(created, ignore_errors=True)
        if isinstance(error, OSError) and not isinstance(error, ShearboxError):
            raise OutputError(os_error_line(error, out_dir, "cannot write")) from None
        raise
    return out_dir


def _write_run_folder(case: Case, out_dir: Path, engine_line: str | None) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    for spec in case.specimens():
        folder = runfolder.specimen_folder(out_dir, spec.specimen_id)
        folder.mkdir(parents=True, exist_ok=True)
        if not stage_done(folder, runfolder.read_status(folder, runfolder.SPECIMEN_STAGES), "pack"):
            deck.write_pack_deck(case, spec, folder)
        if not (folder / rawfiles.INITIAL_DATA).exists():
            deck.write_initial_data(case, spec, folder)
        runfolder.write_manifest(folder, manifest(
            case, None, engine_line,
            pack_np_ranks=runfolder.packed_ranks(folder) or case.model.packing.np_ranks))
        runfolder.ensure_status(folder, runfolder.SPECIMEN_STAGES)
    for test in case.tests():
        folder = runfolder.test_folder(out_dir, test.test_id)
        folder.mkdir(parents=True, exist_ok=True)
        status = runfolder.read_status(folder, runfolder.TEST_STAGES)
        deck.write_test_decks(case, test, folder,
                              skip=tuple(s for s in runfolder.TEST_STAGES if stage_done(folder, status, s)))
        record = test_record(case, test)
        # keeps the split height found after packing
        runfolder.write_test_keeping_split(folder, record)
        runfolder.write_manifest(folder, manifest(case, record, engine_line))
        runfolder.ensure_status(folder, runfolder.TEST_STAGES)
    runfolder.write_case(out_dir, case.to_dict())
    runfolder.write_study(out_dir, {
        "name": case.model.study.name, "case_file": case.source, "case_sha256": case.digest(),
        "specimens": [s.specimen_id for s in case.specimens()],
        "tests": [{"test_id": t.test_id, "specimen_id": t.specimen.specimen_id, "law": t.law,
                   "sigma_pa": t.sigma_pa} for t in case.tests()],
        "warnings": list(case.warnings),
    })


def load_run_folder(out_dir: Path) -> Case:
    out_dir = Path(out_dir)
    try:
        data = runfolder.read_case_data(out_dir)
    except FileNotFoundError as error:
        raise StudyError(str(error)) from None
    study = runfolder.read_study(out_dir)
    # checked as what it is, the folder's case.json (a message naming the case file it was
    # once built from would send the user to a file that may have changed since); the
    # Case keeps that file as its source, which the decks and manifests name
    case = case_from_dict(data, str(out_dir / runfolder.CASE_FILE))
    return dataclasses.replace(case, source=study.case_file) if study.case_file else case


# --------------------------------------------------------------------------- stages
@dataclass
class Outcome:
    name: str
    ok: bool
    message: str = ""
    wall_s: dict = field(default_factory=dict)


def _kind(error: BaseException) -> ErrorKind:
    """The ErrorKind of what a stage raised (the runner names its own failures)."""
    if isinstance(error, (KeyboardInterrupt, RunInterrupted)):
        return ErrorKind.interrupted
    if isinstance(error, RunError):
        return ErrorKind(error.kind)
    if isinstance(error, FileNotFoundError):
        return ErrorKind.engine_missing
    if isinstance(error, StudyError):
        return ErrorKind.assembly
    return ErrorKind.other


def _fail(folder: Path, status: Status, stage: str, kind: ErrorKind, text: str) -> str:
    status.mark_failed(stage, kind, text)
    runfolder.write_status(folder, status)
    return text


def _run_stage(case: Case, folder: Path, status: Status, stage: str, name: str, np_ranks: int,
               progress: bool | None, position: int):
    """Mark a stage running, run its deck (in.<stage> -> log.<stage>) and record its wall
    seconds and last step in the status. The engine's errors and interrupts propagate:
    what a failed stage leaves behind differs by stage, so the callers handle them."""
    status.mark_running(stage)
    runfolder.write_status(folder, status)
    result = run_deck(folder, rawfiles.DECKS[stage], rawfiles.LOGS[stage], np=np_ranks,
                      total_steps=deck.stage_steps(case, stage), label=f"{stage} {name}",
                      position=position, progress=progress, **engine_arguments(case))
    status.wall_s[stage] = round(result.wall_s, 2)
    status.steps[stage] = result.last_step
    status.np_ranks[stage] = np_ranks
    return result


def pack_specimen(case: Case, spec: SpecimenSpec, out_dir: Path,
                  progress: bool | None = None, position: int = 0) -> Outcome:
    """Pour one specimen on the case's packing.np_ranks (never on whatever cores are free:
    another rank count pours another packing)."""
    folder = runfolder.specimen_folder(out_dir, spec.specimen_id)
    status = runfolder.read_status(folder, runfolder.SPECIMEN_STAGES)
    if stage_done(folder, status, "pack"):
        return Outcome(spec.specimen_id, True, "already packed", status.wall_s)
    np_ranks = case.model.packing.np_ranks
    status.np_ranks["pack"] = np_ranks
    try:
        result = _run_stage(case, folder, status, "pack", spec.specimen_id, np_ranks,
                            progress, position)
    except (KeyboardInterrupt, RunInterrupted):
        _fail(folder, status, "pack", ErrorKind.interrupted, "interrupted")
        return Outcome(spec.specimen_id, False, "interrupted")
    except (RunError, FileNotFoundError) as error:
        return Outcome(spec.specimen_id, False,
                       _fail(folder, status, "pack", _kind(error), str(error)))
    if result.halted_at is None:
        return Outcome(spec.specimen_id, False, _fail(
            folder, status, "pack", ErrorKind.not_settled,
            f"not settled: the settling criterion (KE per grain < {case.model.packing.ke_ratio} "
            f"m50 g d50) was not met within packing.max_time_s = {case.model.packing.max_time_s} s; "
            "raise it or check the log"))
    (folder / rawfiles.part(rawfiles.PACKED_DATA)).replace(folder / rawfiles.PACKED_DATA)
    status.mark_done("pack")
    runfolder.write_status(folder, status)
    return Outcome(spec.specimen_id, True, f"packed in {result.wall_s:.1f} s", status.wall_s)


#: the files of a packed specimen that another run folder may take over (and its status,
#: read and written through the layer)
_PACKED_FILES = (rawfiles.PACKED_DATA, rawfiles.LOGS["pack"])


#: deck lines of earlier versions that are known to change nothing, so that a specimen
#: packed by them is still this version's: ``fix ... enforce2d`` zeroed only components that
#: are exactly zero (a 1.16-million-step pour with and without it wrote byte-identical
#: packed.data; tests/golden/CHANGES.md)
_NO_OP_LINES = (re.compile(r"^fix\s+\S+\s+all\s+enforce2d\s*$"),)


def _without_comments(path: Path) -> list[str]:
    """The lines of a deck or data file that LAMMPS reads (its '#' comments name the
    case file the deck came from, which may differ between equal decks), less the
    :data:`_NO_OP_LINES`."""
    return [line for line in path.read_text().splitlines()
            if not line.lstrip().startswith("#")
            and not any(p.match(line.strip()) for p in _NO_OP_LINES)]


def _pour_recipe(case: Case, spec: SpecimenSpec) -> dict:
    """What a pour is, engine aside: the numbers the packing deck is rendered from (less
    the version and the case file's name, which name where a deck came from)."""
    return {key: value for key, value in deck.pack_context(case, spec).items()
            if key not in ("version", "source")}


def check_specimen_source(source_dir: Path) -> None:
    """Refuse (StudyError, one line) a --specimens-from folder that is no run folder with
    specimens, before the command builds anything."""
    source_dir = Path(source_dir)
    if not runfolder.specimens_dir(source_dir).is_dir():
        raise StudyError(f"--specimens-from {shlex.quote(str(source_dir))} is not a run folder "
                         "with specimens: name a folder that `shearbox run` packed specimens in")
    load_run_folder(source_dir)


def adopt_specimens(case: Case, out_dir: Path, source_dir: Path) -> list[str]:
    """Take over packed specimens from another run folder (built) instead of packing
    them again. A specimen is taken only when its initial state (initial.data) and its
    packing deck (in.pack) are, comments aside, the ones this case wrote, so the packed state
    is the one this case would produce. From a folder of the other engine (the cross-engine
    check, docs/engines.md) the decks cannot be equal: there the pour's numbers must be
    (:func:`_pour_recipe`), and the line says which engine packed it. Returns one line per
    specimen taken or refused (specimens already packed here, or not packed there, are
    passed over in silence)."""
    out_dir, source_dir = Path(out_dir), Path(source_dir)
    if not runfolder.specimens_dir(source_dir).is_dir():
        raise StudyError(f"{source_dir} is not a run folder with specimens")
    source_case = load_run_folder(source_dir)
    their_specs = {s.specimen_id: s for s in source_case.specimens()}

    lines = []
    for spec in case.specimens():
        mine = runfolder.specimen_folder(out_dir, spec.specimen_id)
        theirs = runfolder.specimen_folder(source_dir, spec.specimen_id)
        # under the specimen's stage lock: a second process adopting (or packing) the same
        # specimen waits, then finds it done
        with locks.stage_lock(mine, "adopt"):
            line = _adopt_one(case, spec, mine, theirs, source_dir, source_case, their_specs)
        if line:
            lines.append(line)
    return lines


def _adopt_one(case: Case, spec, mine: Path, theirs: Path, source_dir: Path,
               source_case: Case, their_specs: dict) -> str | None:
    """Take one packed specimen over (adopt_specimens); its line, or None when there is
    nothing to take (packed here already, or not packed there)."""
    packed_on = source_case.model.engine.name
    cross_engine = packed_on != case.model.engine.name
    if (stage_done(mine, runfolder.read_status(mine, runfolder.SPECIMEN_STAGES), "pack")
            or not stage_done(theirs, runfolder.read_status(theirs, runfolder.SPECIMEN_STAGES), "pack")):
        return None   # nothing to take, or nothing to take it from
    compared = ((rawfiles.INITIAL_DATA,) if cross_engine
                else (rawfiles.DECKS["pack"], rawfiles.INITIAL_DATA))
    differs = [name for name in compared
               if not (theirs / name).is_file()
               or _without_comments(theirs / name) != _without_comments(mine / name)]
    ranks = runfolder.packed_ranks(theirs)
    if ranks != case.model.packing.np_ranks:
        differs.append(f"the rank count it was packed on ({ranks or 'unknown'}, this case "
                       f"packs on {case.model.packing.np_ranks})")
    if cross_engine and (spec.specimen_id not in their_specs or _pour_recipe(
            source_case, their_specs[spec.specimen_id]) != _pour_recipe(case, spec)):
        differs.insert(0, f"the pour's numbers (packed on {packed_on})")
    if differs:
        return (f"{spec.specimen_id}: {' and '.join(differs)} differ from "
                f"{source_dir}'s; will pack")
    for name in _PACKED_FILES:
        if not (theirs / name).is_file():
            continue
        tmp = mine / (name + ".adopt")
        tmp.write_bytes((theirs / name).read_bytes())
        tmp.replace(mine / name)
    # the status last: "done" only once the data is here
    runfolder.write_status(mine, runfolder.read_status(theirs, runfolder.SPECIMEN_STAGES))
    engine_note = f" (packed on {packed_on})" if cross_engine else ""
    return f"{spec.specimen_id}: packed specimen taken from {theirs}{engine_note}"


def assemble(case: Case, test: TestSpec, out_dir: Path) -> geometry.BoxLayout:
    """packed.data of the test's specimen -> assembled.data (the shear box around it)."""
    case = case.for_law(test.law)
    m = case.model
    packed = runfolder.specimen_folder(out_dir, test.specimen.specimen_id) / rawfiles.PACKED_DATA
    atoms = readers.read_atoms(packed)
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
    folder = runfolder.test_folder(out_dir, test.test_id)
    geometry.write_data(folder / rawfiles.ASSEMBLED_DATA, box, layout.bounds,
                        deck.areal_densities(case), title=f"shearbox assembled box for {test.test_id}")
    runfolder.write_layout(folder, layout.to_dict())
    runfolder.set_split_height(folder, layout.split_height_m)
    return layout


def _specimen_ready(test: TestSpec, out_dir: Path, folder: Path, status: Status) -> str | None:
    spec_status = runfolder.read_status(
        runfolder.specimen_folder(out_dir, test.specimen.specimen_id), runfolder.SPECIMEN_STAGES)
    if spec_status.state("pack") == StageState.done:
        return None
    text = (f"specimen {test.specimen.specimen_id} is not packed: "
            f"{spec_status.error_text() or None}")
    # the folder's error, not one stage's: no stage of this test ran
    status.error = StageError(stage=None, kind=ErrorKind.specimen_not_packed, message=text)
    runfolder.write_status(folder, status)
    return text


def _write_series(folder: Path, record: runfolder.TestRecord, stage: str) -> tuple[list, int]:
    """A stage's raw series (compact.raw, shear.raw) -> its tidy series (compact.csv,
    shear.csv), the sliding share from where the engine recorded it; returns the rows
    and the count of lines cut short."""
    rows, dropped = runfolder.raw_to_series(folder / rawfiles.RAW_FILES[stage], record,
                                            runfolder.sliding_source(folder, record, stage))
    runfolder.write_series(rows, runfolder.series_path(folder, stage))
    return rows, dropped


def run_compaction(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
                   progress: bool | None = None, position: int = 0) -> Outcome:
    """The compaction stage of one test (assemble the box, load the plate until at rest);
    done already: nothing to do. A new compaction voids any earlier shear."""
    case = case.for_law(test.law)
    folder = runfolder.test_folder(out_dir, test.test_id)
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    if stage_done(folder, status, "compact"):
        return Outcome(test.test_id, True, "already compacted", status.wall_s)
    if (text := _specimen_ready(test, out_dir, folder, status)) is not None:
        return Outcome(test.test_id, False, text)
    record = runfolder.read_test(folder)
    notes = []
    status.stages["shear"] = StageState.pending
    status.compaction_settled = None
    (status.model_extra or {}).pop("shear_segments", None)
    # a new compaction voids the shear's finished segments: they continued another state
    (folder / runfolder.SEGMENTS_FILE).unlink(missing_ok=True)
    try:
        layout = assemble(case, test, out_dir)
        status.warnings = list(layout.notes)
        result = _run_stage(case, folder, status, "compact", test.test_id, np_ranks,
                            progress, position)
    except (KeyboardInterrupt, RunInterrupted):
        _fail(folder, status, "compact", ErrorKind.interrupted, "interrupted")
        return Outcome(test.test_id, False, "interrupted")
    except (RunError, FileNotFoundError, StudyError, ValueError) as error:
        _write_series(folder, record, "compact")
        return Outcome(test.test_id, False,
                       _fail(folder, status, "compact", _kind(error), str(error)))
    _write_series(folder, record, "compact")
    status.compaction_settled = result.halted_at is not None
    if result.halted_at is None:
        c = case.model.compaction
        text = (f"compaction criterion not met within compaction.max_time_s = {c.max_time_s} s "
                f"(plate force within {c.force_tolerance} of sigma W t, plate speed < "
                f"{c.plate_speed_m_s} m/s, KE ratio < {c.ke_ratio}); sheared anyway")
        status.warnings.append(text)
        notes.append(text)
    for name in (rawfiles.COMPACTED_DATA, rawfiles.COMPACTED_RESTART):
        (folder / rawfiles.part(name)).replace(folder / name)
    status.mark_done("compact")
    runfolder.write_status(folder, status)
    return Outcome(test.test_id, True, "; ".join(notes) or "compacted", status.wall_s)


def run_shear(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
              progress: bool | None = None, position: int = 0) -> Outcome:
    """The shear stage of one compacted test (shearbox.run.shear_stage: its segments one engine
    process each, the stop rule checked between them, a resume from the last finished
    segment); done already: nothing to do."""
    folder = runfolder.test_folder(out_dir, test.test_id)
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    if stage_done(folder, status, "shear"):
        return Outcome(test.test_id, True, "already sheared", status.wall_s)
    if not stage_done(folder, status, "compact"):
        return Outcome(test.test_id, False, f"test {test.test_id} is not compacted")
    ok, message = shear_stage.shear(case, test, folder, status, np_ranks, progress, position)
    # a shear that did not finish reports no time: its status keeps what it cost
    return Outcome(test.test_id, ok, message, status.wall_s if ok else {})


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
                   runfolder.read_status(runfolder.test_folder(out_dir, test.test_id),
                                         runfolder.TEST_STAGES).wall_s)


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


@dataclass(frozen=True)
class Target:
    """What a command was asked to run, read and checked, before anything is written: the
    case, its run folder, and whether that is a folder built before (else the case comes
    from a case file and is built)."""

    case: Case
    out_dir: Path
    built: bool


def target(source: Path, out_dir: Path | None, engine: str | None = None) -> Target:
    """A case file (to be built into out_dir, default runs/<study name>) or a run folder,
    read and checked; nothing is written.

    ``engine`` (--engine) runs a case file on another engine than its ``[engine]`` table
    names; its default folder is then runs/<study name>-<engine>, beside the other
    engine's. A run folder keeps the engine it was built for."""
    source = Path(source)
    if source.is_dir():
        if out_dir is not None and Path(out_dir).resolve() != source.resolve():
            raise StudyError(f"-o {shlex.quote(str(out_dir))} given with a run folder "
                             f"{shlex.quote(str(source))}: run the folder itself")
        case = load_run_folder(source)
        if engine is not None and engine != case.model.engine.name:
            raise StudyError(f"--engine {engine} given with the run folder {source}, built for "
                             f"{case.model.engine.name}: run the case file with --engine "
                             "into a new folder")
        return Target(case, source, built=True)
    case = load_case(source, engine=engine)
    default_name = case.model.study.name
    if engine is not None and engine != named_engine(source):
        default_name = f"{default_name}-{engine}"
    out = Path(out_dir) if out_dir is not None else Path("runs") / default_name
    check_output_folder(case, out)
    return Target(case, out, built=False)


def prepare(found: Target, accept_cost: bool = False, log=print) -> None:
    """Build a case file's target after its cost is estimated (``log`` gets the line) and
    found within the limit or accepted (cost.CostError otherwise, nothing written); a run
    folder was built and accepted before."""
    if found.built:
        return
    estimate = cost.study_estimate(found.case)
    log(estimate.line())
    cost.check_cost(estimate, found.case.source, accept_cost)
    build(found.case, found.out_dir)


def resolve(source: Path, out_dir: Path | None, engine: str | None = None,
            accept_cost: bool = False, log=print) -> tuple[Case, Path]:
    """:func:`target`, then :func:`prepare`: a case file built (within the cost limit, or
    accepted) or a run folder, and its folder."""
    found = target(source, out_dir, engine)
    prepare(found, accept_cost, log)
    return found.case, found.out_dir


def named_engine(source: Path) -> str:
    """The engine a case file or run folder names (the default engine unless its [engine]
    table says otherwise; an unreadable source is left to :func:`resolve` to report)."""
    import tomllib

    default = engines.default().name
    source = Path(source)
    try:
        if source.is_dir():
            return runfolder.engine_name(source)
        return str(tomllib.loads(source.read_text()).get("engine", {}).get("name", default))
    except (OSError, ValueError, AttributeError):
        return default
