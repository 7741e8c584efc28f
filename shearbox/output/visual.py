"""The visual frames of a sheared test (docs/visualise.md): reading them, and choosing the
frames that the report draws.

A test whose case names it in ``output.visual_tests`` writes, every ``visual_every``
steps of its shear (templates/visual.lmp.j2), two LAMMPS text dumps into
``tests/<id>/visual/``, each named by its step:

- ``atoms.<step>.dump`` (dump custom): ``id type x y radius omegaz f_visual_rot``, the
  last being the disc's rotation accumulated since the start of the shear (rad, +
  counterclockwise; 0 for walls and plate), kept by ``fix store/state`` in the restart
  files from one segment of the shear to the next;
- ``contacts.<step>.dump`` (dump local): ``index c_visual_ids[1] c_visual_ids[2]
  c_visual_force``, the two atom ids of every contact and its normal force (N, + in
  compression).

The shear starts at step 0 (the first segment resets the clock), and the lower box moves
at V from there, so a frame's shear displacement is step x V x dt.
"""

from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox.io import dumps, rawfiles
from shearbox.storage import runfolder
from shearbox.errors import MissingFileError

#: an atoms frame's name, its step captured
ATOMS_RE = re.compile("^" + re.escape(rawfiles.VISUAL_ATOMS).replace(re.escape("{step}"), r"(\d+)")
                      + "$")
ROTATION_COLUMN = "f_visual_rot"

#: without a distinct peak (shearbox.reduction.strength) the key frame is the start of the plateau:
#: the first displacement where the smoothed tau reaches (1 - PLATEAU_TOLERANCE) tau_cv
PLATEAU_TOLERANCE = 0.05


class NoFramesError(MissingFileError):
    """A test without visual frames: the message is one line saying how to get them."""


@dataclass
class Frame:
    step: int
    disp_m: float               # shear displacement of the lower box at this step
    atoms: pd.DataFrame         # id type x_m y_m diameter_m omegaz_rad_s rot_rad, by id
    contacts: pd.DataFrame | None = None   # id_i id_j fn_n


# --------------------------------------------------------------------------- files
def visual_dir(test_dir: Path) -> Path:
    return Path(test_dir) / rawfiles.VISUAL_DIR


def frame_steps(test_dir: Path) -> list[int]:
    """The steps of the atom frames in tests/<id>/visual/, ascending."""
    folder = visual_dir(test_dir)
    if not folder.is_dir():
        return []
    steps = [int(m.group(1)) for p in folder.iterdir() if (m := ATOMS_RE.match(p.name))]
    return sorted(steps)


def no_frames_message(test_dir: Path) -> str:
    """One line: this test has no frames, and how to get them."""
    test_dir = Path(test_dir)
    test_id = test_dir.name
    run_dir = runfolder.run_folder_of(test_dir)
    return (f"test {test_id} has no visual frames ({visual_dir(test_dir)}/ is empty or "
            f"missing): its case did not ask for them; add visual_tests = [\"{test_id}\"] to "
            f"the [output] table of the case file and shear it again into a new folder, e.g. "
            f"`shearbox run CASE.toml -o NEW_DIR --tests {shlex.quote(test_id)} "
            f"--specimens-from {shlex.quote(str(run_dir))}`")


def read_atoms(path: Path) -> tuple[int, pd.DataFrame] | None:
    found = dumps.read_frame(path)
    if found is None:
        return None
    step, raw = found
    atoms = pd.DataFrame({
        "id": raw["id"].astype(int).to_numpy(), "type": raw["type"].astype(int).to_numpy(),
        "x_m": raw["x"].to_numpy(float), "y_m": raw["y"].to_numpy(float),
        "diameter_m": 2 * raw["radius"].to_numpy(float),
        "omegaz_rad_s": raw["omegaz"].to_numpy(float) if "omegaz" in raw else np.nan,
        "rot_rad": (raw[ROTATION_COLUMN].to_numpy(float) if ROTATION_COLUMN in raw
                    else np.zeros(len(raw))),
    }).sort_values("id", kind="stable").reset_index(drop=True)
    return step, atoms


def read_contacts(path: Path) -> pd.DataFrame | None:
    found = dumps.read_frame(path)
    if found is None:
        return None
    _, raw = found
    cols = list(raw.columns)
    ids = [c for c in cols if c.startswith("c_visual_ids")]
    force = [c for c in cols if c.startswith("c_visual_force")]
    if len(ids) != 2 or len(force) != 1:
        return None
    return pd.DataFrame({"id_i": raw[ids[0]].astype(int).to_numpy(),
                         "id_j": raw[ids[1]].astype(int).to_numpy(),
                         "fn_n": raw[force[0]].to_numpy(float)})


def step_length_m(test_dir: Path) -> float:
    """Shear displacement per step (V dt) from test.json."""
    record = runfolder.read_test(test_dir)
    return abs(float(record.velocity_m_s)) * float(record.dt_s)


def last_series_step(test_dir: Path) -> int | None:
    """The last step of shear.csv (frames beyond it are left over from an earlier shear)."""
    path = runfolder.series_path(test_dir, "shear")
    if not path.exists():
        return None
    try:
        steps = pd.read_csv(path, usecols=["step"])["step"].dropna()
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError):
        return None
    return int(steps.max()) if len(steps) else None


def usable_steps(test_dir: Path) -> list[int]:
    """frame_steps, without any beyond the last step of shear.csv."""
    steps = frame_steps(test_dir)
    last = last_series_step(test_dir)
    if last is not None:
        steps = [s for s in steps if s <= last]
    return steps


def load_frame(test_dir: Path, step: int, contacts: bool = True,
               step_m: float | None = None) -> Frame | None:
    folder = visual_dir(test_dir)
    found = read_atoms(folder / rawfiles.VISUAL_ATOMS.format(step=step))
    if found is None:
        return None
    step_m = step_length_m(test_dir) if step_m is None else step_m
    frame = Frame(step=step, disp_m=step * step_m, atoms=found[1])
    if contacts:
        path = folder / rawfiles.VISUAL_CONTACTS.format(step=step)
        frame.contacts = read_contacts(path) if path.exists() else None
    return frame


# --------------------------------------------------------------------------- frames to draw
def with_positions(frame: Frame) -> pd.DataFrame:
    """frame.contacts with the centres of both discs (x_i, y_i, x_j, y_j, in m)."""
    if frame.contacts is None or not len(frame.contacts):
        return pd.DataFrame(columns=["id_i", "id_j", "fn_n", "x_i", "y_i", "x_j", "y_j"])
    where = frame.atoms.set_index("id")[["x_m", "y_m"]]
    c = frame.contacts
    c = c[c["id_i"].isin(where.index) & c["id_j"].isin(where.index)]
    a, b = where.loc[c["id_i"]].to_numpy(), where.loc[c["id_j"]].to_numpy()
    return c.assign(x_i=a[:, 0], y_i=a[:, 1], x_j=b[:, 0], y_j=b[:, 1]).reset_index(drop=True)


def key_displacement(curve: pd.DataFrame, distinct_peak: bool, disp_at_peak_mm: float,
                     tau_cv_kpa: float) -> tuple[float, str]:
    """(displacement in mm, label) of the frame the report draws before the end: the
    distinct peak where the test has one (shearbox.reduction.strength decides, results.csv records),
    else the start of the plateau, where the smoothed tau first comes within
    PLATEAU_TOLERANCE of tau_cv. ``curve``: analysis.shear_curve (disp_mm, tau_smooth_kpa)."""
    d = curve["disp_mm"].to_numpy(float)
    tau = curve["tau_smooth_kpa"].to_numpy(float)
    if len(d) == 0:
        return math.nan, "no shear samples"
    if distinct_peak and math.isfinite(disp_at_peak_mm):
        return float(disp_at_peak_mm), "peak"
    if not math.isfinite(tau_cv_kpa):
        return math.nan, "no critical state"
    reached = np.nonzero(tau >= (1 - PLATEAU_TOLERANCE) * tau_cv_kpa)[0]
    i = int(reached[0]) if len(reached) else int(np.nanargmax(tau))
    return float(d[i]), "start of the plateau (no distinct peak)"


def nearest_step(steps: list[int], disp_mm: float, step_m: float) -> int:
    disp = np.asarray(steps, float) * step_m * 1e3
    return int(steps[int(np.argmin(np.abs(disp - disp_mm)))])


def report_frames(test_dir: Path, curve: pd.DataFrame, distinct_peak: bool = False,
                  disp_at_peak_mm: float = math.nan,
                  tau_cv_kpa: float = math.nan) -> list[tuple[str, Frame]]:
    """[(label, frame)]: the frame nearest the key displacement (key_displacement) and the
    last frame of the shear, with their contacts; [] without frames."""
    steps = usable_steps(test_dir)
    if not steps:
        return []
    step_m = step_length_m(test_dir)
    target, label = key_displacement(curve, distinct_peak, disp_at_peak_mm, tau_cv_kpa)
    chosen = []
    if math.isfinite(target):
        chosen.append((label, nearest_step(steps, target, step_m)))
    if not chosen or chosen[-1][1] != steps[-1]:
        chosen.append(("end of the shear", steps[-1]))
    out = []
    for text, step in chosen:
        frame = load_frame(test_dir, step, contacts=True, step_m=step_m)
        if frame is not None:
            out.append((f"{text}, {frame.disp_m * 1e3:.2f} mm", frame))
    return out


def displacement_since(frame: Frame, first: Frame) -> pd.DataFrame:
    """frame.atoms with ux_mm, uy_mm since ``first`` (matched by id) and rot_deg."""
    before = first.atoms.set_index("id")[["x_m", "y_m"]]
    atoms = frame.atoms
    x0 = before["x_m"].reindex(atoms["id"]).to_numpy()
    y0 = before["y_m"].reindex(atoms["id"]).to_numpy()
    return atoms.assign(ux_mm=(atoms["x_m"].to_numpy() - x0) * 1e3,
                        uy_mm=(atoms["y_m"].to_numpy() - y0) * 1e3,
                        rot_deg=np.degrees(atoms["rot_rad"].to_numpy()))


def rotation_profile(atoms: pd.DataFrame, slice_m: float | None = None) -> pd.DataFrame:
    """Median |accumulated rotation| of the grains (degrees) in horizontal slices of the
    specimen, each ``slice_m`` high (default: the grains' mean diameter): y_mm (slice
    centre), median_abs_rot_deg, grains. The median, because a few caged rattlers spin far
    more than the band does."""
    grains = atoms[atoms["type"] == 1]
    if not len(grains):
        return pd.DataFrame(columns=["y_mm", "median_abs_rot_deg", "grains"])
    y = grains["y_m"].to_numpy()
    slice_m = slice_m or float(grains["diameter_m"].mean())
    bins = max(1, int(round((y.max() - y.min()) / slice_m)))
    edges = np.linspace(y.min(), y.max(), bins + 1)
    which = np.clip(np.digitize(y, edges) - 1, 0, bins - 1)
    rot = np.abs(np.degrees(grains["rot_rad"].to_numpy()))
    medians = [float(np.median(rot[which == k])) if np.any(which == k) else np.nan
               for k in range(bins)]
    return pd.DataFrame({"y_mm": 0.5 * (edges[:-1] + edges[1:]) * 1e3,
                         "median_abs_rot_deg": medians,
                         "grains": np.bincount(which, minlength=bins)})
