"""Synthetic run folders with known answers, written in the layout of docs/CONTRACTS.md
through the run-folder layer (shearbox.storage.runfolder), as shearbox itself writes them."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shearbox.storage import runfolder

SERIES_HEADER = ("step,time_s,disp_m,fx_box_n,fx_upper_n,tau_pa,fy_plate_n,sigma_plate_pa,"
                 "fy_bottom_n,plate_y_m,ke_j,contacts,sliding_fraction")
WIDTH_M = 0.20
THICKNESS_M = 0.01
VELOCITY_M_S = 1.0e-3
SPACING_M = 1.0e-5            # one sample every 0.01 mm of shear


def tau_shape(d_m, tau_peak, tau_residual, d_peak_m=1.5e-3, decay_m=0.5e-3):
    """A rise to tau_peak at d_peak (zero slope there), then an exponential softening
    towards tau_residual."""
    d = np.asarray(d_m, float)
    rising = tau_peak * (1 - (1 - d / d_peak_m) ** 2)
    falling = tau_residual + (tau_peak - tau_residual) * np.exp(-(d - d_peak_m) / decay_m)
    return np.where(d <= d_peak_m, rising, falling)


def plate_shape(d_m, psi_deg, start_m=1.0e-3, end_m=3.0e-3, y0_m=0.1):
    """Plate height: flat, then rising at angle psi between start and end, then flat."""
    d = np.clip(np.asarray(d_m, float), start_m, end_m)
    return y0_m + math.tan(math.radians(psi_deg)) * (d - start_m)


def series_text(d_m, tau_pa, plate_y_m, sigma_pa) -> str:
    lines = [SERIES_HEADER]
    area = WIDTH_M * THICKNESS_M
    for i, (d, tau, y) in enumerate(zip(d_m, tau_pa, plate_y_m)):
        fx = tau * area
        fy = sigma_pa * area
        lines.append(f"{i * 10},{d / VELOCITY_M_S:.6g},{d:.8g},{fx:.8g},{-fx:.8g},{tau:.8g},"
                     f"{fy:.8g},{sigma_pa:.8g},{-fy:.8g},{y:.10g},1e-6,1000,0.05")
    return "\n".join(lines) + "\n"


def data_text(atoms, box, velocities=True) -> str:
    """A write_data file of atom_style sphere. atoms: (id, type, diameter, x, y, ix)."""
    lines = ["LAMMPS data file via write_data, synthetic", "", f"{len(atoms)} atoms",
             "4 atom types", "",
             f"{box[0]} {box[1]} xlo xhi", f"{box[2]} {box[3]} ylo yhi", "-0.005 0.005 zlo zhi",
             "", "Atoms # sphere", ""]
    for atom_id, kind, diameter, x, y, ix in atoms:
        density = 2650.0
        lines.append(f"{atom_id} {kind} {diameter:.6g} {density:.6g} {x:.8g} {y:.8g} 0 {ix} 0 0")
    if velocities:
        lines += ["", "Velocities", ""]
        lines += [f"{atom_id} 0 0 0 0 0 0.5" for atom_id, *_ in atoms]
    return "\n".join(lines) + "\n"


def specimen_atoms(rng, n_columns=20, n_rows=8, shift=None):
    """Grains on a jittered grid in a 20 cm box, box walls (types 2, 3) and a plate (4).
    shift(x, y) -> (dx, dy) moves the grains (for compaction and shear)."""
    atoms = []
    atom_id = 1
    pitch = WIDTH_M / n_columns
    for row in range(n_rows):
        for column in range(n_columns):
            x = (column + 0.5) * pitch + rng.uniform(-1e-4, 1e-4)
            y = (row + 0.5) * pitch
            dx, dy = shift(x, y) if shift else (0.0, 0.0)
            atoms.append((atom_id, 1, rng.uniform(0.002, 0.004), x + dx, y + dy, 0))
            atom_id += 1
    height = n_rows * pitch
    for k in range(12):                                  # side walls, lower and upper
        y = (k + 0.5) * height / 12
        kind = 2 if y < height / 2 else 3
        dx = shift(0.0, y)[0] if (shift and kind == 2) else 0.0
        atoms.append((atom_id, kind, 0.003, -0.0015 + dx, y, 0))
        atoms.append((atom_id + 1, kind, 0.003, WIDTH_M + 0.0015 + dx, y, 0))
        atom_id += 2
    for k in range(40):                                  # plate
        atoms.append((atom_id, 4, 0.005, (k + 0.5) * WIDTH_M / 40, height + 0.0025, 0))
        atom_id += 1
    return atoms


def write_test(run_dir: Path, *, test_id, law, n_particles, seed, sigma_pa, phi_deg,
               shear_distance_m=5e-3, noise=0.02, rng=None, stop_at_m=None,
               state="done", cut_last_line=False, psi_deg=8.0, data_files=True):
    """One test folder whose peak is sigma tan(phi) and residual 0.8 of it."""
    rng = rng or np.random.default_rng(0)
    specimen_id = f"n{n_particles}_seed{seed}"
    folder = run_dir / "tests" / test_id
    folder.mkdir(parents=True, exist_ok=True)
    meta = {
        "test_id": test_id, "specimen_id": specimen_id, "law": law, "n_particles": n_particles,
        "seed": seed, "sigma_pa": sigma_pa, "width_m": WIDTH_M, "thickness_m": THICKNESS_M,
        "box_height_m": 0.1, "split_height_m": 0.05, "velocity_m_s": VELOCITY_M_S,
        "shear_distance_m": shear_distance_m, "dt_s": 1e-6, "d_min_m": 0.002,
        "d_max_m": 0.004, "d50_m": 0.003, "grain_density_kg_m3": 2650.0, "mu": 0.51,
        "kn_n_per_m": 1e8, "ks_n_per_m": 2.5e7, "damping_ratio": 0.215,
        "contact": {"law": law},
        # the stop rule scaled to these 5 mm curves (peak at 1.5 mm, softening over 0.5 mm)
        "shear_stop": "critical_state",
        "stop_rule": {"min_distance_m": 4e-3, "post_peak_m": 2e-3, "window_fraction": 0.5,
                      "window_m": 2e-3, "tau_trend": 0.05, "tau_se_fraction": 0.03,
                      "height_trend_d50": 0.1, "d50_m": 0.003},
    }
    runfolder.write_test(folder, meta)
    end = stop_at_m if stop_at_m is not None else shear_distance_m
    d = np.arange(0.0, end + SPACING_M / 2, SPACING_M)
    tau_peak = sigma_pa * math.tan(math.radians(phi_deg))
    tau = tau_shape(d, tau_peak, 0.8 * tau_peak) + rng.normal(0, noise * tau_peak, len(d))
    plate = plate_shape(d, psi_deg) + rng.normal(0, 1e-7, len(d))
    text = series_text(d, tau, plate, sigma_pa)
    if cut_last_line:
        text = text[: len(text) - 25]
    (folder / "shear.csv").write_text(text)
    runfolder.write_status(folder, runfolder.Status(stages={"compact": "done", "shear": state}))
    if data_files:
        box = (-0.005, 0.205, -0.01, 0.12)
        specimen_dir = run_dir / "specimens" / specimen_id
        specimen_dir.mkdir(parents=True, exist_ok=True)
        geometry = np.random.default_rng(seed)
        packed = specimen_atoms(np.random.default_rng(seed))
        if not (specimen_dir / "packed.data").exists():
            (specimen_dir / "packed.data").write_text(data_text(packed, box))
        compacted = specimen_atoms(geometry, shift=lambda x, y: (0.0, -0.01 * y))
        (folder / "compacted.data").write_text(data_text(compacted, box))
        band = lambda x, y: (end / (1 + math.exp((y - 0.045) / 0.004)), 0.0)  # noqa: E731
        sheared = specimen_atoms(np.random.default_rng(seed),
                                 shift=lambda x, y: (band(x, y)[0], -0.01 * y))
        (folder / "sheared.data").write_text(data_text(sheared, box))
    return meta


def make_run(run_dir: Path, laws=None, sigmas_kpa=(100, 200, 300, 400), seeds=(1, 2),
             n_particles=1500, **kwargs):
    """A run folder: each law with its true phi, every load and seed."""
    laws = laws or {"spring": 20.0, "distance": 25.0}
    rng = np.random.default_rng(42)
    run_dir.mkdir(parents=True, exist_ok=True)
    runfolder.write_study(run_dir, {"command": "shearbox run cases/synthetic.toml -o X"})
    metas = []
    for law, phi in laws.items():
        for sigma in sigmas_kpa:
            for seed in seeds:
                test_id = f"{law}_n{n_particles}_s{sigma}_seed{seed}"
                metas.append(write_test(run_dir, test_id=test_id, law=law,
                                        n_particles=n_particles, seed=seed,
                                        sigma_pa=sigma * 1e3, phi_deg=phi, rng=rng, **kwargs))
    return metas


def write_case(run_dir: Path, overrides: dict | None = None) -> dict:
    """case.json (the resolved case) of a synthetic folder: cases/quick.toml with dotted-key
    ``overrides``, resolved as `shearbox build` writes it (for `shearbox compare`, which
    compares the folders' cases)."""
    from shearbox.studies import sweep
    root = Path(__file__).resolve().parents[2]
    case = sweep.variant_case(root / "cases" / "quick.toml",
                              sweep.Variant("synthetic", dict(overrides or {})))
    data = case.to_dict()
    run_dir.mkdir(parents=True, exist_ok=True)
    runfolder.write_case(run_dir, data)
    return data
