"""One disc on a fixed disc of radius 1 m, in tiny hand-written decks run on
lmp_shearbox: the set-up of docs/distance_law.md's measurements
(shearbox.studies.pages.distance_creep, shearbox.studies.pages.distance_rolling), and the deck header,
runner and thermo reader that they and the engine tests (tests/engine/) share.

Disc A (id 1, radius 1.5 mm, 1 cm thick quartz) rests on disc B (id 2) of radius 1 m,
which over the few micrometres A moves is a flat floor, loaded by F_N = 1000 N.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np

# Discs of the paper's sand: 1 cm thick, quartz 2650 kg/m^3 -> 26.5 kg/m^2 for density/disc.
AREAL_DENSITY = 26.5
KN, KS, MU = 1.0e8, 2.5e7, 0.51


def disc_mass(radius: float) -> float:
    return AREAL_DENSITY * math.pi * radius**2


class EngineError(RuntimeError):
    pass


def run_lammps(engine: Path, folder: Path, deck: str, nprocs: int = 1, expect_error=False):
    """Run `deck` in `folder`; return the log text. Raises EngineError on failure unless
    expect_error, in which case the failing run's log/stdout is returned."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "in.test").write_text(deck)
    cmd = [str(engine), "-in", "in.test", "-log", "log.lammps", "-screen", "none"]
    if nprocs > 1:
        mpirun = shutil.which("mpirun")
        if mpirun is None:
            raise EngineError("mpirun not found")
        cmd = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs)] + cmd
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, timeout=300)
    log_path = folder / "log.lammps"
    log = log_path.read_text() if log_path.exists() else ""
    text = log + proc.stdout + proc.stderr
    failed = proc.returncode != 0 or "ERROR" in text
    if expect_error:
        if not failed:
            raise EngineError(f"expected the run in {folder} to fail; it did not:\n{text[-2000:]}")
        return text
    if failed:
        raise EngineError(f"lmp_shearbox failed (rc {proc.returncode}) in {folder}:\n{text[-3000:]}")
    return log


def thermo_table(log: str) -> list[dict[str, np.ndarray]]:
    """Every thermo block of a log as a dict of columns."""
    blocks = []
    lines = log.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].split()[:1] == ["Step"]:
            names = lines[i].split()
            rows = []
            i += 1
            while i < len(lines) and not lines[i].startswith("Loop time"):
                parts = lines[i].split()
                if len(parts) == len(names):
                    try:
                        rows.append([float(p) for p in parts])
                    except ValueError:
                        pass
                i += 1
            data = np.array(rows)
            blocks.append({n: data[:, k] for k, n in enumerate(names)})
        i += 1
    if not blocks:
        raise EngineError("no thermo output in the log")
    return blocks


HEADER = """\
units si
dimension 2
atom_style sphere
atom_modify map array
boundary p p p
newton {newton}
region box block {lo} {hi} {lo} {hi} -0.001 0.001
create_box {ntypes} box
"""


def header(lo=-0.01, hi=0.01, ntypes=1, newton="on") -> str:
    return HEADER.format(lo=lo, hi=hi, ntypes=ntypes, newton=newton)


# --------------------------------------------------------------------------- the two discs
RA = 1.5e-3  # the grain: a 3 mm disc
RB = 1.0  # the fixed disc: a floor at the grain's scale
FN = 1000.0  # normal load on A [N]; cap mu F_N = 510 N
H = 0.215  # the paper's damping ratio (h_n = h_s)
M_A = disc_mass(RA)


def placed(mass_b: float) -> list[str]:
    """The deck's two discs: A at rest on B at the overlap F_N / k_n, B of ``mass_b``."""
    delta0 = FN / KN
    return [
        f"create_atoms 1 single 0 {RA + RB - delta0!r} 0",
        "create_atoms 2 single 0 0 0",
        f"set atom 1 diameter {2 * RA!r}",
        f"set atom 2 diameter {2 * RB!r}",
        "set atom 1 density/disc 26.5",
        f"set atom 2 mass {mass_b!r}",
        "velocity all set 0 0 0",
    ]


def run_variables(engine: Path, folder: Path, deck: str) -> dict[str, np.ndarray]:
    """Run ``deck``; every step of its last thermo block's ``v_`` columns, by variable name."""
    data = thermo_table(run_lammps(engine, folder, deck))[-1]
    return {k[2:]: v for k, v in data.items() if k.startswith("v_")}
