"""The run-folder layer: the typed records of a run folder and the only code that reads or
writes them (layout: docs/CONTRACTS.md).

Why one module: the same JSON files used to be parsed in about ten places, each with its
own idea of a missing key, a corrupt file or an old format, and modules told each other's
state apart by matching message text. Here every file has one pydantic model, one reader
and one writer:

- ``study.json``: :class:`StudyRecord`, :func:`read_study` / :func:`write_study`;
- ``case.json``: the resolved case as data, :func:`read_case_data` / :func:`write_case`
  (shearbox.model.case validates it into a Case);
- ``test.json``: :class:`TestRecord`, :func:`read_test` / :func:`write_test`;
- ``status.json``: :class:`Status`, :func:`read_status` / :func:`write_status`;
- ``diagnostics.json``: :class:`Diagnostics`, :func:`read_diagnostics` /
  :func:`write_diagnostics`;
- ``manifest.json``: :class:`Manifest`, :func:`read_manifest` / :func:`write_manifest`;
- ``layout.json``: the box layout's dict (shearbox.physics.geometry), :func:`write_layout`;
- ``stop_check.json``: :class:`StopCheck`, :func:`read_stop_check` / :func:`write_stop_check`;
- ``segments.json``: :class:`SegmentLedger`, the shear's finished segments (the restart each
  ended with, its checksum, the sizes of the files appended to), :func:`read_segments` /
  :func:`write_segments`;
- ``analysis.json``: :class:`AnalysisRecord`, :func:`read_analysis` / :func:`write_analysis`;
- ``shear.csv`` / ``compact.csv`` from the raw ``fix print`` files: :func:`raw_to_series`,
  :func:`write_series` (read back by shearbox.storage.readers.read_series).

It owns the run folder's layout too: where a specimen's and a test's folder lie
(:func:`specimen_folder`, :func:`test_folder`; the names of what they hold are
:mod:`shearbox.io.rawfiles`'), and the names of what the analysis, the report and the films
write into the run folder (:func:`results_path`, :func:`phi_path`, :func:`report_path`,
:data:`FIGURES`, :data:`MOVIE_FILE`). No other module spells a path of a run folder.

Rules kept by every writer: a file is replaced whole through a temporary file
(:func:`shearbox.paths.write_atomically`), so no reader sees half of one; a
read-modify-write of a record that another process may update at the same time (the
test record, whose split height is found after packing, while ``shearbox build`` may be
rewriting it) runs under a short flock on the folder (:func:`record_lock`, through
:mod:`shearbox.storage.locks`), and so does every status write. A status is updated
by whoever holds the stage folder's lock (:mod:`shearbox.run.stages`); building a
folder again writes one only where none is usable (:func:`ensure_status`).

Old folders keep loading: a ``status.json`` written before the error became a record holds
``"error": "<stage>: <text>"``; it is mapped once, here (:func:`_error_from_text`), to the
stage and an :class:`ErrorKind`, with ``other`` keeping any text not recognised. Every
problem with a file raises :class:`RunFolderError` naming the file and the field.
"""

from __future__ import annotations

import enum
import json
import math
import re
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, Iterator, Union

from pydantic import (AfterValidator, BaseModel, ConfigDict, Field, PrivateAttr, StrictFloat,
                      StrictInt, ValidationError, model_validator)

from shearbox import engines, paths
from shearbox.io import dumps, rawfiles
from shearbox.physics import laws
from shearbox.storage import locks
from shearbox.errors import MissingFileError, ShearboxError

STUDY_FILE = "study.json"
CASE_FILE = "case.json"
TEST_FILE = "test.json"
STATUS_FILE = "status.json"
DIAGNOSTICS_FILE = "diagnostics.json"
MANIFEST_FILE = "manifest.json"
LAYOUT_FILE = "layout.json"
STOP_CHECK_FILE = "stop_check.json"
SEGMENTS_FILE = "segments.json"
ANALYSIS_FILE = "analysis.json"
RECORD_LOCK = "record.lock"

SPECIMEN_STAGES = ("pack",)
TEST_STAGES = ("compact", "shear")
STAGES = SPECIMEN_STAGES + TEST_STAGES

#: DIR/specimens/<specimen_id>/ and DIR/tests/<test_id>/ (what they hold: shearbox.io.rawfiles)
SPECIMENS_DIR = "specimens"
TESTS_DIR = "tests"
#: what `shearbox analyze` writes into DIR (and analysis.json), and `shearbox report`
RESULTS_FILE = "results.csv"
PHI_FILE = "phi.csv"
REPORT_FILE = "report.md"
#: the report's figures, beside it (shearbox.output.report)
TAU_FIGURE = "tau_n{n}_s{sigma_kpa:g}.png"
MOHR_FIGURE = "mohr_coulomb_n{n}.png"
DILATANCY_FIGURE = "dilatancy_n{n}.png"
SNAPSHOT_FIGURE = "snapshot_{test}.png"
FORCES_FIGURE = "forces_{test}.png"
ROTATION_FIGURE = "rotation_{test}.png"
FIGURES = (TAU_FIGURE, MOHR_FIGURE, DILATANCY_FIGURE, SNAPSHOT_FIGURE, FORCES_FIGURE,
           ROTATION_FIGURE)
#: a test's film (`shearbox movie`; a GIF where ffmpeg is missing)
MOVIE_FILE = "movie_{test_id}_{colour}.mp4"


# --------------------------------------------------------------------------- paths
def specimens_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / SPECIMENS_DIR


def tests_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / TESTS_DIR


def specimen_folder(run_dir: str | Path, specimen_id: str) -> Path:
    return specimens_dir(run_dir) / str(specimen_id)


def test_folder(run_dir: str | Path, test_id: str) -> Path:
    return tests_dir(run_dir) / str(test_id)


def run_folder_of(folder: str | Path) -> Path:
    """The run folder a test's or a specimen's folder lies in (``DIR/tests/<id>``), as
    the folder's path is written (resolve a path such as "." first)."""
    return Path(folder).parent.parent


def series_path(folder: str | Path, stage: str) -> Path:
    """A test stage's tidy series (compact.csv, shear.csv) in the test's folder."""
    return Path(folder) / rawfiles.SERIES_FILES[stage]


def results_path(run_dir: str | Path) -> Path:
    return Path(run_dir) / RESULTS_FILE


def phi_path(run_dir: str | Path) -> Path:
    return Path(run_dir) / PHI_FILE


def report_path(run_dir: str | Path) -> Path:
    return Path(run_dir) / REPORT_FILE


def figure_paths(folder: str | Path) -> list[Path]:
    """The report's figures in ``folder`` (the run folder, or where the report was asked
    to put them), sorted by name."""
    found = set()
    for name in FIGURES:
        found.update(Path(folder).glob(re.sub(r"\{[^}]*\}", "*", name)))
    return sorted(found)


class RunFolderError(ShearboxError, ValueError):
    """A run-folder file that cannot be used as it is (the message names file and field)."""


# --------------------------------------------------------------------------- json text
def _dump(data: Any) -> str:
    # NaN and inf are kept as JSON's common extension (what the files have always held):
    # a measurement that could not be made is NaN, not a missing key
    return json.dumps(data, indent=2, allow_nan=True) + "\n"


def _load(path: Path) -> Any:
    """The JSON value of ``path``; MissingFileError or RunFolderError naming the file."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise MissingFileError(f"{path}: {path.name} not found") from None
    except UnicodeDecodeError as error:
        raise RunFolderError(f"{path}: not valid text ({error.reason})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise RunFolderError(f"{path}: not valid JSON ({error.msg} at line {error.lineno})") from None


def _read_optional(model, path: Path):
    """The record in ``path`` as ``model``, or None where the file was never written."""
    try:
        data = _load(path)
    except FileNotFoundError:
        return None
    return _validate(model, data, path)


def _validate(model: type[BaseModel], data: Any, path: Path) -> Any:
    """``model`` from ``data``; a RunFolderError naming the file and every bad field."""
    if not isinstance(data, dict):
        raise RunFolderError(f"{path}: expected a JSON object, found {type(data).__name__}")
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise RunFolderError(f"{path}: {_explain(error)}") from None


#: pydantic's tags for the branches of a union in an error's location (not field names)
_BRANCH_TAGS = ("int", "float", "str", "bool", "dict", "list")
_NUMBER_ERRORS = ("int_type", "float_type", "int_parsing", "float_parsing", "int_from_float",
                  "finite_number")


def _explain(error: ValidationError) -> str:
    """A pydantic error as one line: the missing keys, else each bad field (once, whatever
    union branch failed) with what it must be and what it holds."""
    missing = [".".join(str(p) for p in e["loc"]) for e in error.errors() if e["type"] == "missing"]
    if missing:
        return f"missing key(s) {', '.join(missing)}"
    said: dict[str, str] = {}
    for e in error.errors():
        loc = [str(p) for p in e["loc"] if not (isinstance(p, str) and (
            p in _BRANCH_TAGS or "[" in p or p.startswith("constrained")))]
        field = ".".join(loc) or "(record)"
        if field in said:
            continue
        what = ("must be a finite number" if e["type"] in _NUMBER_ERRORS
                else e["msg"].removeprefix("Value error, ").lower())
        said[field] = f"field {field!r} {what}, found {e.get('input')!r}"
    return "; ".join(said.values())


# --------------------------------------------------------------------------- value types
def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


def _positive(value: float) -> float:
    if value <= 0:
        raise ValueError("must be > 0")
    return value


def _nonzero(value: float) -> float:
    if value == 0:
        raise ValueError("must not be 0")
    return value


#: a JSON number kept as written (an int stays an int, so a record written again is the
#: same text); text and booleans are refused
Number = Annotated[Union[StrictInt, StrictFloat], AfterValidator(_finite)]
Positive = Annotated[Number, AfterValidator(_positive)]
Count = StrictInt


def _count(value: Any) -> Any:
    # counts written by older code may be floats (1500.0): accepted when whole
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


class _Record(BaseModel):
    """Keys a newer shearbox may add are kept, not refused: an older reader must still
    load a newer folder's files."""

    model_config = ConfigDict(extra="allow", validate_assignment=True)


# --------------------------------------------------------------------------- test.json
class TestRecord(_Record):
    """One test's resolved parameters, in SI (written by :func:`shearbox.run.study.test_record`).

    The keys the analysis cannot do without are required; the others are optional because
    folders from earlier versions lack some (``gravity_m_s2``, ``stop_rule``,
    ``shear_stop``) and stay loadable. :meth:`as_dict` gives exactly the keys the file has."""

    __test__ = False   # not a pytest test class

    test_id: str
    specimen_id: str | None = None
    law: str
    n_particles: Annotated[Count, Field(gt=0)]
    seed: Count
    sigma_pa: Positive
    width_m: Positive
    thickness_m: Positive
    box_height_m: Number | None = None
    split_height_m: Number | None = None
    velocity_m_s: Annotated[Number, AfterValidator(_nonzero)]
    shear_distance_m: Positive
    dt_s: Number | None = None
    d_min_m: Number | None = None
    d_max_m: Number | None = None
    d50_m: Positive
    grain_density_kg_m3: Positive
    mu: Number | None = None
    kn_n_per_m: Number | None = None
    ks_n_per_m: Number | None = None
    damping_ratio: Number | None = None
    contact: dict[str, Any] | None = None
    load_n: Number | None = None
    record_every_steps: Count | None = None
    gravity_m_s2: Number | None = None
    shear_stop: str | None = None
    stop_rule: dict[str, Any] | None = None

    @model_validator(mode="before")
    @classmethod
    def _whole_counts(cls, data: Any) -> Any:
        if isinstance(data, dict):
            data = dict(data)
            for key in ("n_particles", "seed", "record_every_steps"):
                if key in data:
                    data[key] = _count(data[key])
        return data

    def as_dict(self) -> dict:
        """The record as the file holds it (keys absent from the file stay absent)."""
        return self.model_dump(exclude_unset=True)

    @property
    def gravity(self) -> float:
        """g of the test's case [m/s2]; a record from before it was written holds none,
        and ran at the case default of that time, 9.81."""
        return float(self.gravity_m_s2) if self.gravity_m_s2 is not None else 9.81


def read_test(folder: str | Path) -> TestRecord:
    """``folder``/test.json, checked (FileNotFoundError or RunFolderError naming the file)."""
    path = Path(folder) / TEST_FILE
    return _validate(TestRecord, _load(path), path)


def write_test(folder: str | Path, record: TestRecord | dict) -> None:
    record = record if isinstance(record, TestRecord) else TestRecord.model_validate(record)
    paths.write_atomically(Path(folder) / TEST_FILE, _dump(record.as_dict()))


def set_split_height(folder: str | Path, split_height_m: float | None) -> None:
    """Record the split height found when the box is assembled (under the record lock:
    ``shearbox build`` in another process may be rewriting the record meanwhile)."""
    with record_lock(folder):
        record = read_test(folder)
        record.split_height_m = split_height_m
        write_test(folder, record)


def write_test_keeping_split(folder: str | Path, record: TestRecord | dict) -> None:
    """Write a freshly built record, keeping the split height an earlier assembly found."""
    record = record if isinstance(record, TestRecord) else TestRecord.model_validate(record)
    with record_lock(folder):
        if (Path(folder) / TEST_FILE).exists():
            try:
                record.split_height_m = read_test(folder).split_height_m
            except RunFolderError:
                pass   # a broken record is replaced by the new one
        write_test(folder, record)


@contextmanager
def record_lock(folder: str | Path) -> Iterator[None]:
    """A short exclusive lock for a read-modify-write of a folder's records."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    with locks.file_lock(Path(folder) / RECORD_LOCK):
        yield


# --------------------------------------------------------------------------- status.json
class StageState(str, enum.Enum):
    """Where a stage stands, as its folder's status records it."""

    pending = "pending"
    running = "running"
    done = "done"
    failed = "failed"


class ErrorKind(str, enum.Enum):
    """Why a stage failed, so that other modules (diagnostics, status, sweeps) can act on
    the failure without reading its message."""

    lost_atoms = "lost_atoms"            # grains left the simulation box (runner)
    blow_up = "blow_up"                  # NaN/inf in the thermo output (runner)
    engine_error = "engine_error"        # an ERROR line in the log (runner)
    engine_exit = "engine_exit"          # non-zero exit without an ERROR line (runner)
    engine_incomplete = "engine_incomplete"   # the log stops before its end marker (runner)
    engine_missing = "engine_missing"    # the engine or a file it needs was not found
    interrupted = "interrupted"          # stopped from outside (Ctrl-C, SIGTERM)
    not_settled = "not_settled"          # the packing's settling criterion never met
    specimen_not_packed = "specimen_not_packed"   # a test whose specimen is not packed
    assembly = "assembly"                # the shear box could not be assembled
    other = "other"                      # anything else; its message says what


class StageError(BaseModel):
    """A stage's failure: which stage (None: the folder, not one stage), its kind, and the
    message for people."""

    model_config = ConfigDict(extra="forbid")

    stage: str | None = None
    kind: ErrorKind = ErrorKind.other
    message: str = ""

    def text(self) -> str:
        """One string for people: "<stage>: <message>"."""
        return f"{self.stage}: {self.message}" if self.stage else self.message


class ShearStop(BaseModel):
    """What the shear's stop rule found at the end of the run."""

    model_config = ConfigDict(extra="allow")

    rule: str = "distance"
    met: bool = False
    reason: str = ""


#: what the current code's free-text errors start with (after "<stage>: "), and their
#: kind; used only to read folders written before the kind was recorded
_OLD_ERROR_PREFIXES = (
    ("lost atoms", ErrorKind.lost_atoms),
    ("blow-up", ErrorKind.blow_up),
    ("lammps error", ErrorKind.engine_error),
    ("lammps exited with code", ErrorKind.engine_exit),
    ("lammps stopped before the end", ErrorKind.engine_incomplete),
    ("lammps engine not found", ErrorKind.engine_missing),
    ("interrupted", ErrorKind.interrupted),
    ("not settled", ErrorKind.not_settled),
    ("specimen ", ErrorKind.specimen_not_packed),
)
#: the warning the current code wrote when the compaction criterion was not met
_OLD_NOT_SETTLED_WARNING = "compaction criterion not met"


def _error_from_text(text: str) -> StageError:
    """An old free-text error ("compact: lost atoms (370 -> 369 atoms): ...") as a record."""
    stage, message = None, text
    head, sep, rest = text.partition(": ")
    if sep and head in STAGES:
        stage, message = head, rest
    lowered = message.lower()
    kind = next((k for prefix, k in _OLD_ERROR_PREFIXES if lowered.startswith(prefix)),
                ErrorKind.other)
    if kind is ErrorKind.specimen_not_packed and "is not packed" not in lowered:
        kind = ErrorKind.other
    return StageError(stage=stage, kind=kind, message=message)


class Status(_Record):
    """One specimen's or test's progress (``status.json``)."""

    stages: dict[str, StageState] = Field(default_factory=dict)
    error: StageError | None = None
    warnings: list[str] = Field(default_factory=list)
    wall_s: dict[str, float] = Field(default_factory=dict)
    steps: dict[str, int | None] = Field(default_factory=dict)
    #: the MPI ranks each stage ran on (a packing's is part of its specimen: packed_ranks)
    np_ranks: dict[str, int] = Field(default_factory=dict)
    shear_stop: ShearStop | None = None
    #: whether the compaction met its criterion (None: not compacted, or not recorded)
    compaction_settled: bool | None = None
    #: False where no readable file was found (read_status); never written
    _known: bool = PrivateAttr(default=True)

    @model_validator(mode="before")
    @classmethod
    def _old_format(cls, data: Any) -> Any:
        """Folders written before the error kind and the settled flag were recorded."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        if isinstance(data.get("error"), str):
            data["error"] = _error_from_text(data["error"])
        if "compaction_settled" not in data:
            stages = data.get("stages") if isinstance(data.get("stages"), dict) else {}
            if stages.get("compact") == "done":
                data["compaction_settled"] = not any(
                    _OLD_NOT_SETTLED_WARNING in str(w) for w in data.get("warnings") or [])
        return data

    # the stage functions' vocabulary -------------------------------------------------
    def state(self, stage: str) -> StageState:
        return self.stages.get(stage, StageState.pending)

    def failed_stages(self) -> list[str]:
        return [s for s, state in self.stages.items() if state == StageState.failed]

    def mark_running(self, stage: str) -> None:
        self.stages[stage] = StageState.running
        self.error = None

    def mark_done(self, stage: str) -> None:
        self.stages[stage] = StageState.done

    def mark_failed(self, stage: str, kind: ErrorKind, message: str) -> None:
        self.stages[stage] = StageState.failed
        self.error = StageError(stage=stage, kind=kind, message=message)

    def error_text(self) -> str:
        return self.error.text() if self.error else ""

    def stage_error(self, stage: str) -> str:
        """The error's message where it belongs to ``stage`` or to no stage."""
        if self.error is None or self.error.stage not in (None, stage):
            return ""
        return self.error.message

    @property
    def known(self) -> bool:
        """Whether this status came from a readable file (see :func:`read_status`)."""
        return self._known

    @property
    def lost_atoms(self) -> bool:
        return self.error is not None and self.error.kind is ErrorKind.lost_atoms

    def as_dict(self) -> dict:
        """The status as plain JSON values (what the file holds)."""
        return self.model_dump(mode="json")


def read_status(folder: str | Path, stages: tuple[str, ...] = ()) -> Status:
    """``folder``/status.json, with each of ``stages`` present (pending when unrecorded).

    A missing file is a folder nothing has run in yet; an unreadable one (a run killed
    hard) is warned about, naming the file, and counts as nothing done:
    :attr:`Status.known` is False for both."""
    path = Path(folder) / STATUS_FILE
    known = True
    try:
        status = _validate(Status, _load(path), path)
    except FileNotFoundError:
        status, known = Status(), False
    except RunFolderError as error:
        detail = str(error).removeprefix(f"{path}: ")
        warnings.warn(f"{path}: unreadable status file ({detail}); the test counts as not done",
                      stacklevel=2)
        status, known = Status(), False
    for stage in stages:
        status.stages.setdefault(stage, StageState.pending)
    status._known = known
    return status


def write_status(folder: str | Path, status: Status) -> None:
    """Replace the folder's status (under the record lock: ``shearbox build`` in another
    process may be checking it at the same moment, see :func:`ensure_status`)."""
    with record_lock(folder):
        _write_status(folder, status)


def _write_status(folder: str | Path, status: Status) -> None:
    paths.write_atomically(Path(folder) / STATUS_FILE, _dump(status.as_dict()))


def ensure_status(folder: str | Path, stages: tuple[str, ...]) -> Status:
    """The folder's status with every one of ``stages``, written only where the file is
    missing, unreadable or lacks one: building a folder again must not write back a
    status that a stage running in another process is updating."""
    with record_lock(folder):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # an unreadable file is simply replaced
            status = read_status(folder)
        if status.known and all(stage in status.stages for stage in stages):
            return status
        for stage in stages:
            status.stages.setdefault(stage, StageState.pending)
        _write_status(folder, status)
        return status


# --------------------------------------------------------------------------- diagnostics.json
class Diagnostics(_Record):
    """A sheared test's stability diagnostics (written by shearbox.reduction.diagnostics). A file of
    an older version may lack fields: they read as NaN / empty, and its ``version``
    tells the reader to compute it again."""

    version: int | None = None
    test_id: str | None = None
    law: str | None = None
    dt_ratio: float = math.nan
    shear_stage: str | None = None
    chatter_share: float = math.nan
    chatter_windows: list[dict[str, Any]] = Field(default_factory=list)
    max_overlap_share: float = math.nan
    energy_ratio: float = math.nan
    energy_ratio_peak: float = math.nan
    lost_atoms: bool = False
    compaction_settled: bool = False
    compaction_creep_mm_s: float = math.nan
    stable: bool = False
    warnings: list[str] = Field(default_factory=list)
    notes: list[str] = Field(default_factory=list)
    limits: dict[str, float] = Field(default_factory=dict)

    def as_dict(self) -> dict:
        return self.model_dump()


def read_diagnostics(folder: str | Path) -> Diagnostics | None:
    """``folder``/diagnostics.json, or None where there is none."""
    return _read_optional(Diagnostics, Path(folder) / DIAGNOSTICS_FILE)


def write_diagnostics(folder: str | Path, diagnostics: Diagnostics | dict) -> None:
    if not isinstance(diagnostics, Diagnostics):
        diagnostics = Diagnostics.model_validate(diagnostics)
    paths.write_atomically(Path(folder) / DIAGNOSTICS_FILE, _dump(diagnostics.as_dict()))


# --------------------------------------------------------------------------- manifest.json
class Manifest(_Record):
    """How a folder was made: versions, the case file and hashes (provenance, for people)."""

    shearbox_version: str
    python: str | None = None
    platform: str | None = None
    numpy: str | None = None
    jinja2: str | None = None
    pydantic: str | None = None
    engine: str | None = None
    engine_version: str | None = None
    case_file: str | None = None
    case_file_sha256: str | None = None
    case_sha256: str | None = None
    parameters_sha256: str | None = None
    created: str | None = None
    #: the code that wrote the folder: its git revision and whether the tree had changes
    #: (None where shearbox is not run from a git checkout)
    git_revision: str | None = None
    git_dirty: bool | None = None
    #: a specimen's: the MPI ranks it was (or is to be) packed on
    pack_np_ranks: int | None = None


def write_manifest(folder: str | Path, manifest: Manifest | dict) -> None:
    if not isinstance(manifest, Manifest):
        manifest = Manifest.model_validate(manifest)
    paths.write_atomically(Path(folder) / MANIFEST_FILE, _dump(manifest.model_dump()))


def read_manifest(folder: str | Path) -> Manifest:
    path = Path(folder) / MANIFEST_FILE
    return _validate(Manifest, _load(path), path)


# --------------------------------------------------------------------------- study.json, case.json
class StudyTest(_Record):
    test_id: str
    specimen_id: str
    law: str
    sigma_pa: float


class StudyRecord(_Record):
    """The study a run folder holds: its name, case, specimens and tests. Every key is
    optional on reading (a hand-made folder may hold only the command that made it)."""

    name: str | None = None
    case_file: str | None = None
    case_sha256: str | None = None
    specimens: list[str] = Field(default_factory=list)
    tests: list[StudyTest] = Field(default_factory=list)
    warnings: list[str] = Field(default_factory=list)

    def command(self) -> str | None:
        """How the folder was made, where recorded (``command`` or ``argv``)."""
        extra = self.model_extra or {}
        for key in ("command", "argv"):
            value = extra.get(key)
            if isinstance(value, list):
                return " ".join(str(v) for v in value)
            if isinstance(value, str):
                return value
        return None


def is_run_folder(run_dir: str | Path) -> bool:
    return (Path(run_dir) / STUDY_FILE).exists()


def read_study(run_dir: str | Path) -> StudyRecord:
    path = Path(run_dir) / STUDY_FILE
    if not path.exists():
        raise MissingFileError(f"{run_dir} is not a shearbox run folder (no {STUDY_FILE})")
    return _validate(StudyRecord, _load(path), path)


def write_study(run_dir: str | Path, record: StudyRecord | dict) -> None:
    if not isinstance(record, StudyRecord):
        record = StudyRecord.model_validate(record)
    paths.write_atomically(Path(run_dir) / STUDY_FILE,
                           _dump(record.model_dump(exclude_unset=True)))


def read_case_data(run_dir: str | Path) -> dict:
    """The resolved case of a run folder as data (shearbox.model.case.case_from_dict makes the
    Case: the case module owns its validation)."""
    path = Path(run_dir) / CASE_FILE
    if not path.exists():
        raise MissingFileError(f"{run_dir} is not a shearbox run folder (no {CASE_FILE})")
    data = _load(path)
    if not isinstance(data, dict):
        raise RunFolderError(f"{path}: expected a JSON object, found {type(data).__name__}")
    return data


def write_case(run_dir: str | Path, case_data: dict) -> None:
    paths.write_atomically(Path(run_dir) / CASE_FILE, _dump(case_data))


def engine_name(run_dir: str | Path) -> str:
    """The engine a run folder was built for (the default engine, shearbox.engines.default,
    unless its resolved case names another: a case left at the default engine records no
    [engine] table)."""
    engine = read_case_data(run_dir).get("engine") or {}
    default = engines.default().name
    return str(engine.get("name", default)) if isinstance(engine, dict) else default


def engine_of_test(test_dir: str | Path) -> str:
    """The engine of the run folder a test folder lies in (``DIR/tests/<id>``); the default
    engine for a lone test folder."""
    try:
        return engine_name(run_folder_of(Path(test_dir).resolve()))
    except (FileNotFoundError, RunFolderError):
        return engines.default().name


def compaction_criteria(test_dir: str | Path) -> dict:
    """The compaction criterion a test was held to (its case's ``compaction`` table:
    ke_ratio, plate_speed_m_s, ...), from the resolved case of the run folder the test
    folder lies in (``DIR/tests/<id>``); empty where there is none (a lone test folder),
    so that the caller falls back to the case defaults."""
    run_dir = run_folder_of(Path(test_dir).resolve())
    if not (run_dir / CASE_FILE).is_file():
        return {}
    try:
        table = read_case_data(run_dir).get("compaction")
    except (FileNotFoundError, RunFolderError):
        return {}
    return dict(table) if isinstance(table, dict) else {}


# --------------------------------------------------------------------------- analysis.json
class AnalysisRecord(_Record):
    """What ``shearbox analyze`` used on a run folder: its settings (shearbox.reduction.analysis
    validates them), the command, and the tests it skipped; ``shearbox report`` reads it."""

    settings: dict[str, Any]
    command: str | None = None
    skipped: list[str] = Field(default_factory=list)


def read_analysis(run_dir: str | Path) -> AnalysisRecord | None:
    """``DIR/analysis.json``, or None where the folder was never analysed."""
    return _read_optional(AnalysisRecord, Path(run_dir) / ANALYSIS_FILE)


def write_analysis(run_dir: str | Path, record: AnalysisRecord | dict) -> Path:
    if not isinstance(record, AnalysisRecord):
        record = AnalysisRecord.model_validate(record)
    path = Path(run_dir) / ANALYSIS_FILE
    paths.write_atomically(path, _dump(record.model_dump()))
    return path


# --------------------------------------------------------------------------- layout, stop check
def write_layout(folder: str | Path, layout: dict) -> None:
    paths.write_atomically(Path(folder) / LAYOUT_FILE, _dump(layout))


class StopCheck(_Record):
    """What the stop rule found at the last check between two shear segments."""

    step: int | None = None
    rule: str | None = None
    met: bool = False
    reason: str = ""


def read_stop_check(folder: str | Path) -> StopCheck | None:
    return _read_optional(StopCheck, Path(folder) / STOP_CHECK_FILE)


def write_stop_check(folder: str | Path, found: StopCheck | dict) -> None:
    if not isinstance(found, StopCheck):
        found = StopCheck.model_validate(found)
    paths.write_atomically(Path(folder) / STOP_CHECK_FILE, _dump(found.model_dump()))


_PROCESSOR_GRID = re.compile(r"^\s*(\d+) by (\d+) by (\d+) MPI processor grid", re.M)


def packed_ranks(specimen_folder: str | Path) -> int | None:
    """The MPI ranks a specimen was packed on: as its status records them, else (a folder
    packed before they were recorded) from log.pack's processor grid; None if unknown."""
    folder = Path(specimen_folder)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = read_status(folder)
    if "pack" in status.np_ranks:
        return status.np_ranks["pack"]
    log = folder / rawfiles.LOGS["pack"]
    if log.is_file():
        found = _PROCESSOR_GRID.search(log.read_text(errors="replace"))
        if found:
            return int(found.group(1)) * int(found.group(2)) * int(found.group(3))
    return None


# --------------------------------------------------------------------------- segments.json
class Segment(_Record):
    """One finished segment of a shear: the step it ended on, the restart it ended with
    (``shear.restart.<step>``) and that file's sha256, and the byte size of every file the
    segments are appended to once it was appended (a resume cuts them back to it)."""

    end_step: int
    restart: str
    restart_sha256: str
    sizes: dict[str, int] = Field(default_factory=dict)
    wall_s: float = 0.0


class SegmentLedger(_Record):
    """The finished segments of a shear, in order, and the rank count they ran on (a
    restart resumes exactly only on the ranks that wrote it)."""

    np_ranks: int
    segments: list[Segment] = Field(default_factory=list)


def read_segments(folder: str | Path) -> SegmentLedger | None:
    return _read_optional(SegmentLedger, Path(folder) / SEGMENTS_FILE)


def write_segments(folder: str | Path, ledger: SegmentLedger) -> None:
    paths.write_atomically(Path(folder) / SEGMENTS_FILE, _dump(ledger.model_dump(mode="json")))


# --------------------------------------------------------------------------- series
#: the tidy series' columns (shear.csv, compact.csv)
SERIES_COLUMNS = ("step", "time_s", "disp_m", "fx_box_n", "fx_upper_n", "tau_pa", "fy_plate_n",
                  "sigma_plate_pa", "fy_bottom_n", "plate_y_m", "ke_j", "contacts",
                  "sliding_fraction")


def sliding_source(folder: str | Path, record: TestRecord, stage: str) -> bool | dict[int, float]:
    """Where a stage's sliding fraction comes from: the shares of contacts at the Coulomb
    limit per step, counted from the stage's contact dump where the engine wrote one
    (LIGGGHTS: shearbox.io.dumps.sliding_shares), else whether the raw series' own column
    holds it (the law's pair counts its contacts at the cap: ``pair_output``)."""
    dump = Path(folder) / rawfiles.CONTACT_DUMPS[stage]
    if dump.exists() and record.mu is not None:
        return dumps.sliding_shares(dump, float(record.mu))
    return laws.law(record.law).pair_output


def damaged_series(path: Path, value: float, previous: float, column: str = "step",
                   where: str = "") -> RunFolderError:
    """The one error of a series whose ``column`` does not increase (a step written twice,
    rows copied or out of order), for the raw records and the tidy series alike; ``where``
    names the line ("line 503: ")."""
    return RunFolderError(f"{path}: {where}damaged series: {column} {value:g} after "
                          f"{column} {previous:g} (a step repeated or out of order); rerun "
                          "the stage, or restore the file")


def raw_to_series(raw_path: Path, test: TestRecord | dict,
                  sliding_available: bool | dict[int, float]) -> tuple[list[list[float]], int]:
    """Rows of the tidy series from a ``fix print`` file; lines cut short (a killed run)
    are dropped and counted. Stresses are forces over the test's width x thickness.
    ``sliding_available`` (:func:`sliding_source`): True, the raw file's sliding column;
    False, none (NaN); a mapping, the share at each step it has (NaN at the others)."""

    rows, dropped = [], 0
    if not Path(raw_path).exists():
        return rows, 0
    record = test.as_dict() if isinstance(test, TestRecord) else test
    area = record["width_m"] * record["thickness_m"]
    for line in Path(raw_path).read_text(errors="replace").splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        words = line.split()
        if len(words) != len(rawfiles.RAW_COLUMNS):
            dropped += 1
            continue
        try:
            v = dict(zip(rawfiles.RAW_COLUMNS, (float(w) for w in words)))
        except ValueError:
            dropped += 1
            continue
        if rows and int(v["step"]) <= rows[-1][0]:
            raise damaged_series(raw_path, int(v["step"]), rows[-1][0])
        if isinstance(sliding_available, dict):
            sliding = sliding_available.get(int(v["step"]), math.nan)
        else:
            sliding = v["sliding_fraction"] if sliding_available else math.nan
        rows.append([int(v["step"]), v["time_s"], v["disp_m"], v["fx_box_n"], v["fx_upper_n"],
                     v["fx_box_n"] / area, v["fy_plate_n"], v["fy_plate_n"] / area,
                     v["fy_bottom_n"], v["plate_y_m"], v["ke_j"], v["contacts"], sliding])
    return rows, dropped


def write_series(rows: list[list[float]], path: Path) -> None:
    lines = [",".join(SERIES_COLUMNS)]
    lines += [",".join([str(r[0])] + [repr(float(x)) for x in r[1:]]) for r in rows]
    paths.write_atomically(Path(path), "\n".join(lines) + "\n")
