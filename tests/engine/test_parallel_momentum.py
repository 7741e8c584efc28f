"""A small dense periodic 2D packing: forces identical serial / 2 ranks and newton on / off;
momentum conserved with mass reduced; the drift of mass neighbor measured and reported."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from engine_helpers import KN, KS, MU, read_dump, run_lammps
from shearbox.physics.laws import ContactSpec, pair_commands

pytestmark = pytest.mark.lammps

L = 0.04  # periodic square box side, m
NX = 10   # 10 x 10 discs


def packing(unequal: bool, seed: int = 7):
    """Deterministic positions on a jittered grid with overlaps, velocities and spins."""
    rng = np.random.default_rng(seed)
    pitch = L / NX
    ij = np.array([(i, j) for i in range(NX) for j in range(NX)], dtype=float)
    xy = (ij + 0.5) * pitch + rng.uniform(-0.05, 0.05, ij.shape) * pitch - L / 2
    if unequal:
        radius = rng.uniform(0.45, 0.56, len(xy)) * pitch
    else:
        radius = np.full(len(xy), 0.53 * pitch)
    vel = rng.normal(0.0, 0.05, xy.shape)
    omega = rng.normal(0.0, 20.0, len(xy))
    return xy, radius, vel, omega


def data_file(path, xy, radius, vel, omega):
    lines = ["shearbox engine test packing", "", f"{len(xy)} atoms", "1 atom types", "",
             f"{-L / 2!r} {L / 2!r} xlo xhi", f"{-L / 2!r} {L / 2!r} ylo yhi",
             "-0.001 0.001 zlo zhi", "", "Atoms # sphere", ""]
    xy, radius, vel, omega = (np.asarray(a).tolist() for a in (xy, radius, vel, omega))
    for k, ((x, y), r) in enumerate(zip(xy, radius), start=1):
        lines.append(f"{k} 1 {2 * r!r} 1000.0 {x!r} {y!r} 0.0")
    lines += ["", "Velocities", ""]
    for k, ((vx, vy), w) in enumerate(zip(vel, omega), start=1):
        lines.append(f"{k} {vx!r} {vy!r} 0.0 0.0 0.0 {w!r}")
    path.write_text("\n".join(lines) + "\n")


def run_packing(engine, folder, pair_lines, unequal, nprocs=1, newton="on", steps=0,
                rebuild=False):
    folder.mkdir(parents=True, exist_ok=True)
    data_file(folder / "packing.data", *packing(unequal))
    deck = "\n".join([
        "units si", "dimension 2", "atom_style sphere", "boundary p p p",
        f"newton {newton}", "read_data packing.data",
        "set atom * density/disc 26.5",  # read_data's density is per volume
        *pair_lines,
        # rebuild the lists every step: the springs pass through the history fix's
        # hand-over (pre_exchange / post_neighbor) every step
        *(["neighbor 0.0002 bin", "neigh_modify every 1 delay 0 check no"] if rebuild else []),
        "fix 1 all nve/sphere disc", "fix 2 all enforce2d",
        "timestep 2e-7",
        "compute p all pair gran/distance" if "gran/distance" in pair_lines[1] else "",
        "thermo_style custom step ke" + (" c_p[1] c_p[2]" if "gran/distance" in pair_lines[1] else ""),
        "dump d all custom 1 forces.dump id mass vx vy fx fy tqz",
        "dump_modify d format float %.17g sort id",
        f"dump_modify d first yes every {max(steps, 1)}",
        f"run {steps}",
    ]) + "\n"
    run_lammps(engine, folder, deck, nprocs=nprocs)
    return read_dump(folder / "forces.dump")


def spec(law, mass=None):
    return ContactSpec(law, KN, KS, MU, 0.215, 0.215, 0.01, mass=mass)


LAWS = [("distance", "neighbor"), ("distance", "reduced"), ("spring_literal", None),
        ("spring", None)]


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
@pytest.mark.parametrize("steps", [0, 20, 300])
@pytest.mark.parametrize("law,mass", LAWS)
def test_serial_parallel_newton_same_forces(engine, tmp_path, law, mass, steps):
    """300 steps rebuild the neighbour lists every step (for the spring: its history
    handed over every step, between ranks too)."""
    if steps == 300 and law != "spring":
        pytest.skip("the long run is for the history of the spring law")
    lines = pair_commands(spec(law, mass))
    runs = {}
    for nprocs in (1, 2):
        for newton in ("on", "off"):
            runs[(nprocs, newton)] = run_packing(engine, tmp_path / f"np{nprocs}_{newton}",
                                                 lines, unequal=True, nprocs=nprocs,
                                                 newton=newton, steps=steps,
                                                 rebuild=steps == 300)
    ref = runs[(1, "on")]
    scale = np.max(np.abs(np.concatenate([ref["fx"], ref["fy"]])))
    assert scale > 0
    for key, out in runs.items():
        for col in ("fx", "fy"):
            assert np.max(np.abs(out[col] - ref[col])) <= 1e-9 * scale, (key, col)
        assert np.max(np.abs(out["tqz"] - ref["tqz"])) <= 1e-9 * scale * 0.01, (key, "tqz")


def momentum(out):
    return np.array([np.sum(out["mass"] * out["vx"]), np.sum(out["mass"] * out["vy"])])


@pytest.mark.parametrize("law,mass", [("distance", "reduced"), ("spring", None)])
def test_momentum_conserved_with_mass_reduced(engine, tmp_path, law, mass):
    """Symmetric laws (distance with mass reduced, the spring) conserve momentum."""
    lines = pair_commands(spec(law, mass))
    start = run_packing(engine, tmp_path / "start", lines, unequal=True, steps=0)
    end = run_packing(engine, tmp_path / "end", lines, unequal=True, steps=500)
    scale = np.sum(start["mass"] * np.hypot(start["vx"], start["vy"]))
    drift = np.max(np.abs(momentum(end) - momentum(start))) / scale
    print(f"{law} {mass}: relative momentum drift after 500 steps = {drift:.3e}")
    assert drift < 1e-12


@pytest.mark.parametrize("unequal", [True, False])
def test_momentum_drift_with_mass_neighbor_measured(engine, tmp_path, unequal, record_property):
    """The paper's eq. (7) uses the neighbour's mass, so for unequal discs the forces on i
    and j differ: total momentum drifts. Measured and reported, not hidden; for equal discs
    it is conserved."""
    lines = pair_commands(spec("distance", "neighbor"))
    start = run_packing(engine, tmp_path / "start", lines, unequal=unequal, steps=0)
    end = run_packing(engine, tmp_path / "end", lines, unequal=unequal, steps=500)
    scale = np.sum(start["mass"] * np.hypot(start["vx"], start["vy"]))
    dp = momentum(end) - momentum(start)
    drift = float(np.max(np.abs(dp)) / scale)
    report = {"unequal_discs": unequal, "steps": 500, "dt_s": 2e-7,
              "momentum_change_kg_m_s": dp.tolist(), "sum_m_abs_v_kg_m_s": float(scale),
              "relative_drift": drift}
    record_property("momentum_drift", json.dumps(report))
    print("mass neighbor momentum drift:", json.dumps(report))
    if unequal:
        assert drift > 1e-9, "unequal discs under mass neighbor should not conserve momentum"
    else:
        assert drift < 1e-12
