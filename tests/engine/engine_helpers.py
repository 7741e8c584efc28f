"""Writing tiny decks, running lmp_shearbox on them and reading what they print."""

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


def read_dump(path: Path) -> dict[str, np.ndarray]:
    """The last frame of a `dump custom` text file, sorted by id."""
    lines = path.read_text().splitlines()
    start = max(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    names = lines[start].split()[2:]
    data = np.array([[float(v) for v in line.split()] for line in lines[start + 1 :]])
    data = data[np.argsort(data[:, names.index("id")])]
    return {n: data[:, k] for k, n in enumerate(names)}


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


def gran_distance(tangential="distance", mass="neighbor", hn=0.215, hs=0.215, extra="",
                  kn=KN, ks=KS, mu=MU, cutoff=0.01) -> list[str]:
    return [
        "comm_modify vel yes",
        f"pair_style gran/distance {kn!r} {ks!r} {hn!r} {hs!r} {mu!r} tangential {tangential} "
        f"mass {mass} cutoff {cutoff!r} {extra}".strip(),
        "pair_coeff * *",
    ]
