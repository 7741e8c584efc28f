"""Run-folder outputs -> Python objects and pandas DataFrames (layout: docs/CONTRACTS.md).

What is read, and with what:
- ``test.json`` and ``status.json`` through the run-folder layer (shearbox.storage.runfolder),
  which checks them against their models;
- the tidy series ``shear.csv`` / ``compact.csv`` with pandas, after a check of the text for
  a last line cut off by a killed run;
- LAMMPS ``write_data`` files of ``atom_style sphere`` with the small parser below;
- the "Loop time" lines of a LAMMPS or LIGGGHTS log (:func:`loop_times`, for benchmarks).
- what a test's stability diagnostics judge (:func:`read_stability_files`): the ``dump
  local`` frames of diag.local, the atoms' radii, shear.csv and compact.csv.

Every problem names the file, the field and the value. A test whose run stopped early is
not an error here: :func:`read_series` reports ``truncated`` and the analysis flags it.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox import paths
from shearbox.io import dumps, rawfiles
from shearbox.physics import geometry
from shearbox.storage import runfolder
from shearbox.errors import MissingFileError, TextFileError
from shearbox.storage.runfolder import RunFolderError

#: the tidy series' columns, as the run-folder layer writes them
# Without these a shear series cannot be analysed at all.
REQUIRED_SERIES_COLUMNS = ("disp_m", "tau_pa", "plate_y_m")

ATOM_TYPE_GRAIN = 1
ATOM_TYPE_LOWER_BOX = 2
ATOM_TYPE_UPPER_BOX = 3
ATOM_TYPE_PLATE = 4


# test.json and status.json are the run-folder layer's (shearbox.storage.runfolder); its error
# type is the one every reader here raises


# --------------------------------------------------------------------------- CSV series
@dataclass
class Series:
    """One tidy time series and what was wrong with its file, if anything."""

    frame: pd.DataFrame
    path: Path
    truncated: bool = False
    problems: list[str] = field(default_factory=list)


def _text(path: Path, what: str) -> str:
    """A run folder file's text; a byte that is not UTF-8 (a damaged file) is a
    RunFolderError naming the file and where."""
    try:
        return paths.read_text(path, what)
    except TextFileError as error:
        raise RunFolderError(f"{error} (the file is damaged)") from None
    except FileNotFoundError:
        raise MissingFileError(f"{path}: {what} not found") from None
    except OSError as error:
        raise RunFolderError(f"{path}: cannot be read: {error.strerror or error}") from None


#: the columns whose values must increase strictly from row to row (the first one found)
ORDER_COLUMNS = ("step", "time_s")


def read_series(path: str | Path, required: tuple[str, ...] = REQUIRED_SERIES_COLUMNS) -> Series:
    """A ``shear.csv`` / ``compact.csv``. A last line cut off (no newline at the end, or the
    wrong number of fields) and rows that are not numbers are dropped and reported in
    ``problems``, with ``truncated`` set; a missing or repeated header column is an error,
    and so is a series whose steps repeat or go back (rows copied or out of order: the run
    folder layer writes each step once, in order), named by its first bad line."""
    path = Path(path)
    text = _text(path, "series file")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise RunFolderError(f"{path}: empty file, no header line")
    header = [name.strip() for name in lines[0].split(",")]
    missing = [name for name in required if name not in header]
    if missing:
        raise RunFolderError(
            f"{path}: missing column(s) {', '.join(missing)} (header: {','.join(header)[:200]})")
    repeated = sorted({name for name in header if header.count(name) > 1})
    if repeated:
        raise RunFolderError(f"{path}: the header repeats column(s) {', '.join(repeated)[:200]} "
                             "(the file is damaged)")
    problems: list[str] = []
    body = [(number, line) for number, line in enumerate(lines[1:], start=2) if line.strip()]
    if body and not text.endswith("\n"):
        problems.append(f"last line has no newline (cut off): {body[-1][1][:60]!r}")
        body = body[:-1]
    kept, numbers = [], []
    for number, line in body:
        fields = line.split(",")
        if len(fields) != len(header):
            problems.append(f"line {number}: {len(fields)} fields, header has {len(header)}")
            continue
        kept.append(fields)
        numbers.append(number)
    frame = pd.DataFrame(kept, columns=header)
    frame = frame.apply(pd.to_numeric, errors="coerce").astype(float) if kept else \
        pd.DataFrame({name: pd.Series(dtype=float) for name in header})
    lines_of = np.array(numbers, dtype=int)
    order = next((name for name in ORDER_COLUMNS if name in header), None)
    checked = list(required) + ([order] if order else [])
    values = frame[checked].to_numpy(dtype=float) if len(frame) else np.empty((0, len(checked)))
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        problems.append(f"{int(bad.sum())} row(s) with non-numeric or non-finite "
                        f"{'/'.join(checked)} dropped (first: line {int(lines_of[bad][0])})")
        frame = frame[~bad].reset_index(drop=True)
        lines_of = lines_of[~bad]
    if order and len(frame) > 1:
        column = frame[order].to_numpy()
        back = np.flatnonzero(np.diff(column) <= 0)
        if len(back):
            i = int(back[0]) + 1
            raise runfolder.damaged_series(path, column[i], column[i - 1], order,
                                           where=f"line {int(lines_of[i])}: ")
    return Series(frame=frame, path=path, truncated=bool(problems), problems=problems)


# --------------------------------------------------------------------------- data files
@dataclass
class DataFile:
    """A LAMMPS data file of atom_style sphere: the atoms and the box."""

    atoms: pd.DataFrame     # id, type, diameter_m, density_kg_m3, x_m, y_m, z_m, ix, iy, iz
    box: dict[str, float]   # xlo, xhi, ylo, yhi, zlo, zhi
    path: Path

    def unwrapped_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions with periodic images undone (image flags are 0 where absent)."""
        lx = self.box["xhi"] - self.box["xlo"]
        ly = self.box["yhi"] - self.box["ylo"]
        x = self.atoms["x_m"].to_numpy() + self.atoms["ix"].to_numpy() * lx
        y = self.atoms["y_m"].to_numpy() + self.atoms["iy"].to_numpy() * ly
        return x, y


ATOM_COLUMNS = ("id", "type", "diameter_m", "density_kg_m3", "x_m", "y_m", "z_m")
VELOCITY_COLUMNS = ("id", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s")
_SECTION_NAMES = {
    "Atoms", "Velocities", "Masses", "Bonds", "Angles", "Dihedrals", "Impropers",
    "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs", "Angle Coeffs", "Ellipsoids", "Lines",
    "Triangles", "Bodies",
}


def _section_name(line: str) -> str | None:
    name = line.split("#", 1)[0].strip()
    return name if name in _SECTION_NAMES else None


def read_data_file(path: str | Path) -> DataFile:
    """Atoms (and Velocities, when present) of a ``write_data`` file of atom_style sphere:
    ``id type diameter density x y z [ix iy iz]``; ``vx vy vz wx wy wz``."""
    path = Path(path)
    lines = _text(path, "data file").splitlines()
    box: dict[str, float] = {}
    n_atoms = None
    sections: dict[str, list[str]] = {}
    current = None
    style_note = None
    for number, raw in enumerate(lines[1:], start=2):   # line 1 is a free title
        line = raw.strip()
        if not line:
            continue
        name = _section_name(line)
        if name is not None:
            current = name
            sections[current] = []
            if name == "Atoms" and "#" in line:
                style_note = line.split("#", 1)[1].strip()
            continue
        if current is None:
            words = line.split("#", 1)[0].split()
            try:
                if len(words) == 2 and words[1] == "atoms":
                    n_atoms = int(words[0])
                for axis in "xyz":
                    if len(words) == 4 and words[2:] == [f"{axis}lo", f"{axis}hi"]:
                        lo, hi = float(words[0]), float(words[1])
                        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                            raise ValueError
                        box[f"{axis}lo"], box[f"{axis}hi"] = lo, hi
            except ValueError:
                raise RunFolderError(f"{path}: line {number}: cannot read {line[:60]!r} (an "
                                     "atom count or finite box bounds lo < hi)") from None
        else:
            row = line.split("#", 1)[0]
            if row.strip():
                sections[current].append(row)
    if style_note is not None and style_note != "sphere":
        raise RunFolderError(f"{path}: Atoms section is '# {style_note}', expected '# sphere'")
    if "Atoms" not in sections:
        raise RunFolderError(f"{path}: no Atoms section")
    for key in ("xlo", "xhi", "ylo", "yhi"):
        if key not in box:
            raise RunFolderError(f"{path}: box bound {key} missing from the header")
    box.setdefault("zlo", -0.5)
    box.setdefault("zhi", 0.5)
    rows = [line.split() for line in sections["Atoms"]]
    widths = {len(row) for row in rows}
    if not rows or not widths <= {7, 10}:
        raise RunFolderError(f"{path}: Atoms lines must have 7 or 10 fields "
                             f"(id type diameter density x y z [ix iy iz]), found {sorted(widths)}")
    atoms = pd.DataFrame([row + ["0", "0", "0"] if len(row) == 7 else row for row in rows],
                         columns=[*ATOM_COLUMNS, "ix", "iy", "iz"])
    atoms = atoms.apply(pd.to_numeric, errors="coerce").astype(float)
    if not np.isfinite(atoms.to_numpy()).all():
        raise RunFolderError(f"{path}: non-numeric or non-finite value in the Atoms section")
    whole = atoms[["id", "type", "ix", "iy", "iz"]].to_numpy()
    if (whole != np.round(whole)).any() or (np.abs(whole) > 2**31).any():
        raise RunFolderError(f"{path}: an id, type or image flag in the Atoms section is not "
                             "a (32-bit) whole number")
    for name in ("id", "type", "ix", "iy", "iz"):
        atoms[name] = atoms[name].astype(int)
    if atoms["id"].duplicated().any():
        raise RunFolderError(f"{path}: atom id {int(atoms['id'][atoms['id'].duplicated()].iloc[0])} "
                             "appears twice in the Atoms section")
    if n_atoms is not None and n_atoms != len(atoms):
        raise RunFolderError(f"{path}: header says {n_atoms} atoms, Atoms section has {len(atoms)}")
    if "Velocities" in sections and sections["Velocities"]:
        velocity_rows = [line.split() for line in sections["Velocities"]]
        if {len(row) for row in velocity_rows} != {7}:
            raise RunFolderError(f"{path}: Velocities lines must have 7 fields (id vx vy vz wx wy wz)")
        velocities = pd.DataFrame(velocity_rows, columns=VELOCITY_COLUMNS).apply(
            pd.to_numeric, errors="coerce").astype(float)
        ids = velocities["id"].to_numpy()
        if (not np.isfinite(velocities.to_numpy()).all() or (ids != np.round(ids)).any()
                or (np.abs(ids) > 2**31).any() or velocities["id"].duplicated().any()):
            raise RunFolderError(f"{path}: a non-numeric or non-finite value, or a repeated "
                                 "or fractional id, in the Velocities section")
        velocities["id"] = velocities["id"].astype(int)
        atoms = atoms.merge(velocities, on="id", how="left")
    atoms = atoms.sort_values("id").reset_index(drop=True)
    return DataFile(atoms=atoms, box=box, path=path)


def read_atoms(path: str | Path) -> geometry.Atoms:
    """The atoms of a LAMMPS data file (as written by write_data, ours or LAMMPS's)."""
    frame = read_data_file(path).atoms
    get = lambda name: frame[name].to_numpy(dtype=float) if name in frame else None  # noqa: E731
    return geometry.Atoms(type=frame["type"].to_numpy(dtype=int), diameter=get("diameter_m"),
                 x=get("x_m"), y=get("y_m"), vx=get("vx_m_s"), vy=get("vy_m_s"),
                 omegaz=get("wz_rad_s"))


# --------------------------------------------------------------------------- run folders
@dataclass
class TestOutput:
    """Everything read from one ``DIR/tests/<test_id>/`` folder."""

    folder: Path
    meta: dict
    status: runfolder.Status | None   # None: no readable status.json
    shear: Series | None          # None when shear.csv does not exist (yet)
    compact: Series | None = None  # compact.csv, when present

    def atoms(self, name: str) -> pd.DataFrame | None:
        """The atoms of a data file of the test (compacted.data, sheared.data), or None."""
        path = self.folder / name
        return read_data_file(path).atoms if path.exists() else None


def find_test_folders(run_dir: str | Path) -> list[Path]:
    """The test folders of a run folder, sorted; an error when there are none."""
    run_dir = Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise RunFolderError(f"{run_dir} is a file, not a run folder: give the folder "
                             "`shearbox run` or `build` wrote")
    if not run_dir.is_dir():
        raise MissingFileError(f"{run_dir}: run folder not found")
    tests_dir = runfolder.tests_dir(run_dir)
    if not tests_dir.is_dir():
        raise MissingFileError(f"{tests_dir}: no tests/ folder (is {run_dir} a run folder?)")
    folders = sorted(path for path in tests_dir.iterdir() if path.is_dir())
    if not folders:
        raise MissingFileError(f"{tests_dir}: no test folders")
    return folders


def read_test_output(folder: str | Path) -> TestOutput:
    """One test folder: test.json (must be sound), status.json, shear.csv (may be absent)."""
    folder = Path(folder)
    meta = runfolder.read_test(folder).as_dict()
    status = runfolder.read_status(folder)
    status = status if status.known else None
    shear_path = runfolder.series_path(folder, "shear")
    shear = read_series(shear_path) if shear_path.exists() else None
    compact_path = runfolder.series_path(folder, "compact")
    compact = read_series(compact_path, required=()) if compact_path.exists() else None
    return TestOutput(folder=folder, meta=meta, status=status, shear=shear, compact=compact)


def read_run_folder(run_dir: str | Path, strict: bool = False) -> tuple[list[TestOutput], list[str]]:
    """All test folders of a run. A folder whose test.json is missing or unusable is
    skipped with a warning naming the file (or raises, when ``strict``). Returns the tests
    read and the messages about those skipped."""
    outputs, skipped = [], []
    for folder in find_test_folders(run_dir):
        try:
            outputs.append(read_test_output(folder))
        except (RunFolderError, FileNotFoundError) as error:
            if strict:
                raise
            message = f"skipped {folder.name}: {error}"
            warnings.warn(message, stacklevel=2)
            skipped.append(message)
    if not outputs:
        raise RunFolderError(f"{runfolder.tests_dir(run_dir)}: no usable test folder "
                             f"({'; '.join(skipped)})")
    return outputs, skipped


# --------------------------------------------------------------------------- engine logs
@dataclass(frozen=True)
class Loop:
    """One ``run`` of a LAMMPS or LIGGGHTS log, from its "Loop time" line."""
    seconds: float
    procs: int
    steps: int
    atoms: int

    @property
    def atom_steps_per_s(self) -> float:
        return self.atoms * self.steps / self.seconds if self.seconds > 0 else float("nan")


# both engines print "Loop time of T on P procs for N steps with A atoms" (LAMMPS writes
# "proc" for one rank in some versions)
_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs? for (\d+) steps with (\d+) atoms")


def loop_times(log_text: str) -> list[Loop]:
    """Every run of a log, in order (a segmented shear has one per segment)."""
    return [Loop(float(t), int(p), int(n), int(a)) for t, p, n, a in _LOOP.findall(log_text)]


# --------------------------------------------------------------------------- stability files
def _radii(folder: Path) -> dict[int, float] | None:
    """Each atom's radius by id, from the compacted state (else the assembled box)."""
    for name in (rawfiles.COMPACTED_DATA, rawfiles.ASSEMBLED_DATA):
        path = folder / name
        if path.exists():
            atoms = read_data_file(path).atoms
            return dict(zip(atoms["id"].astype(int), 0.5 * atoms["diameter_m"].astype(float)))
    return None


@dataclass
class StabilityFiles:
    """What a test's stability diagnostics read of its folder (shearbox.reduction.diagnostics.diagnose):
    the frames of diag.local, the atoms' radii where there are frames, shear.csv and
    compact.csv as pandas reads them (None: no file; compact.csv also where the test is not
    compacted, or the file is empty)."""

    frames: list[tuple[int, pd.DataFrame]]
    radii: dict[int, float] | None
    shear: pd.DataFrame | None
    compact: pd.DataFrame | None


def read_stability_files(folder: str | Path, status: runfolder.Status) -> StabilityFiles:
    """The files of a test folder that its diagnostics judge, as :class:`StabilityFiles`;
    ``status`` is the test's (a compaction that is not done has no end state to judge)."""
    folder = Path(folder)
    diag = folder / rawfiles.DIAG_FILE
    frames = dumps.read_frames(diag) if diag.exists() else []
    radii = _radii(folder) if frames else None
    shear_csv = runfolder.series_path(folder, "shear")
    shear = pd.read_csv(shear_csv) if shear_csv.exists() else None
    compact = None
    if status.state("compact") == runfolder.StageState.done:
        try:
            compact = pd.read_csv(runfolder.series_path(folder, "compact"))
        except (FileNotFoundError, pd.errors.EmptyDataError):
            compact = None
    return StabilityFiles(frames, radii, shear, compact)
