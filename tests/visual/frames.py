"""Hand-made visual frames (LAMMPS text dumps) and run folders for the visual tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from shearbox.storage import runfolder

BOX = "ITEM: BOX BOUNDS ff ff pp\n-0.01 0.07\n-0.01 0.07\n-0.002 0.002\n"


def write_atoms(path: Path, step: int, atoms: pd.DataFrame) -> None:
    """atoms: id type x_m y_m diameter_m rot_rad (omegaz 0)."""
    lines = [f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(atoms)}\n{BOX}"
             "ITEM: ATOMS id type x y radius omegaz f_visual_rot"]
    for r in atoms.itertuples(index=False):
        lines.append(f"{int(r.id)} {int(r.type)} {r.x_m:.10g} {r.y_m:.10g} "
                     f"{r.diameter_m / 2:.10g} 0 {r.rot_rad:.10g}")
    path.write_text("\n".join(lines) + "\n")


def write_contacts(path: Path, step: int, contacts: pd.DataFrame) -> None:
    lines = [f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(contacts)}\n{BOX}"
             "ITEM: ENTRIES index c_visual_ids[1] c_visual_ids[2] c_visual_force "]
    for k, r in enumerate(contacts.itertuples(index=False), start=1):
        lines.append(f"{k} {int(r.id_i)} {int(r.id_j)} {r.fn_n:.8g} ")
    path.write_text("\n".join(lines) + "\n")


def grid_atoms(n_side: int = 6, d: float = 0.004) -> pd.DataFrame:
    """n_side x n_side grains on a square lattice, and a row of wall discs under them."""
    ids, types, xs, ys = [], [], [], []
    for j in range(n_side):
        for i in range(n_side):
            ids.append(len(ids) + 1), types.append(1)
            xs.append((i + 0.5) * d), ys.append((j + 0.5) * d)
    for i in range(2 * n_side):
        ids.append(len(ids) + 1), types.append(2)
        xs.append((i + 0.5) * d / 2), ys.append(-d / 4)
    n = len(ids)
    return pd.DataFrame({"id": ids, "type": types, "x_m": xs, "y_m": ys,
                         "diameter_m": [d if t == 1 else d / 2 for t in types],
                         "rot_rad": np.zeros(n)})


def make_run(tmp: Path, test_id: str = "n36-s1-spring-100kpa", frames: int = 12,
             with_frames: bool = True) -> Path:
    """A run folder with one sheared test: test.json, shear.csv and (with_frames) the
    atoms and contacts dumps of ``frames`` frames, 1000 steps apart, the lower half of the
    grains moving right and turning."""
    run = tmp / "run"
    test = run / "tests" / test_id
    (test / "visual").mkdir(parents=True)
    v, dt = 0.01, 4e-7
    meta = {"test_id": test_id, "specimen_id": "n36-s1", "law": "spring", "n_particles": 36,
            "seed": 1, "sigma_pa": 1e5, "width_m": 0.024, "thickness_m": 0.01,
            "velocity_m_s": v, "shear_distance_m": frames * 1000 * v * dt, "dt_s": dt,
            "d50_m": 0.004, "grain_density_kg_m3": 2650.0, "split_height_m": 0.012}
    runfolder.write_test(test, meta)
    steps = np.arange(0, frames * 1000 + 1, 250)
    disp = steps * v * dt
    tau = 5e4 * (1 - np.exp(-disp / 1e-5))
    pd.DataFrame({"step": steps, "time_s": steps * dt, "disp_m": disp, "tau_pa": tau,
                  "plate_y_m": 0.03 + 0 * disp}).to_csv(test / "shear.csv", index=False)
    if with_frames:
        base = grid_atoms()
        for k in range(frames + 1):
            step = 1000 * k
            atoms = base.copy()
            lower = atoms["y_m"] < 0.012
            atoms.loc[lower, "x_m"] += step * v * dt
            atoms.loc[(atoms["type"] == 1) & (atoms["y_m"].between(0.010, 0.014)), "rot_rad"] = 0.01 * k
            write_atoms(test / "visual" / f"atoms.{step}.dump", step, atoms)
            contacts = pd.DataFrame({"id_i": [1, 2, 3], "id_j": [2, 3, 9], "fn_n": [1.0, 2.0, 3.0 + k]})
            write_contacts(test / "visual" / f"contacts.{step}.dump", step, contacts)
    return run
