"""The pieces of docs/performance.md's benchmarks that more than one script or a test uses
(bench/shear_overhead.py, bench/scale.py): a shear deck cut before its segment loop, the
loop time of a LAMMPS log, and a packed bed tiled into a larger one."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shearbox.physics import geometry
from shearbox.storage import readers


def deck_lines(in_shear: Path) -> list[str]:
    """The deck up to its segment loop, without comments and blank lines."""
    lines = []
    for line in in_shear.read_text().splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if line.startswith("variable") and line.split()[1] == "segment_end":
            break
        lines.append(line)
    return lines


def loop_time(log: Path) -> float:
    loops = readers.loop_times(log.read_text())
    if not loops:
        raise RuntimeError(f"{log}: no loop time (did the run fail?)")
    return loops[0].seconds


def tiled_grains(packed: Path, k: int, width_m: float, clearance_m: float) -> geometry.Atoms:
    """The grains of a packed bed repeated k times across and k times up (each tile's
    bottom resting a clearance above the tile below's highest grain top)."""
    atoms = readers.read_atoms(packed)
    keep = atoms.type == geometry.GRAIN
    d, x, y = atoms.diameter[keep], atoms.x[keep], atoms.y[keep]
    step_y = float(np.max(y + d / 2)) + clearance_m
    xs = [x + i * width_m for j in range(k) for i in range(k)]
    ys = [y + j * step_y for j in range(k) for i in range(k)]
    n = len(d) * k * k
    return geometry.Atoms(type=np.full(n, geometry.GRAIN), diameter=np.tile(d, k * k),
                          x=np.concatenate(xs), y=np.concatenate(ys))


def core_s_per_mm(outputs: list[readers.TestOutput]) -> float:
    """Measured core-seconds per mm of shear over the tests: each test's recorded shear wall
    time times its rank count, over the shear it ran (steps x dt x V). Wall time on a
    machine that may be shared, so an upper bound."""
    seconds = millimetres = 0.0
    for o in outputs:
        if o.status is None:
            continue
        steps = o.status.steps.get("shear", 0)
        wall = o.status.wall_s.get("shear", 0.0)
        ranks = o.status.np_ranks.get("shear", 1) or 1
        if steps and wall:
            seconds += wall * ranks
            millimetres += steps * float(o.meta["dt_s"]) * float(o.meta["velocity_m_s"]) * 1e3
    return seconds / millimetres if millimetres else float("nan")
