"""fix plate/load (custom_pair/fix_plate_load.cpp) against LAMMPS's own three fixes it
replaces — nve, setforce 0.0 NULL 0.0 and aveforce NULL F NULL on the plate: the same bed
of discs under a ramped plate load gives the same atoms, bit for bit, and the same
plate forces (the fixes' global vectors), with atoms re-sorted often so that the fix's
list of plate atoms must follow them, on one MPI rank and on two."""

from __future__ import annotations

import shutil

import pytest

from engine_helpers import run_lammps

SETUP = """units si
dimension 2
boundary f f p
atom_style sphere
atom_modify map array sort 50 0.004
newton off
comm_modify vel yes
region box block 0 0.04 0 0.05 -0.002 0.002
create_box 3 box
lattice sq 0.004
region grains block 0.003 0.037 0.006 0.03 -0.002 0.002 units box
region plate block 0.0005 0.0395 0.0315 0.0325 -0.002 0.002 units box
region floor block 0.0005 0.0395 0.0015 0.0025 -0.002 0.002 units box
create_atoms 1 region grains
lattice sq 0.002
create_atoms 2 region plate
create_atoms 3 region floor
set type 1 diameter 0.003
set type 2*3 diameter 0.002
set type 1*3 density/disc 26.5
displace_atoms all random 0.0003 0.0003 0 4521 units box
group grains type 1
group plate type 2
pair_style gran/hooke/history 1.0e6 NULL 20.0 NULL 0.5 0
pair_coeff * *
neighbor 0.0002 bin
neigh_modify delay 0 every 1 check yes exclude type 2 2 exclude type 3 3 exclude type 2 3
timestep 1e-6
fix integrate grains nve/sphere disc
fix gravity grains gravity 9.81 vector 0 -1 0
fix sides grains wall/reflect xlo EDGE xhi EDGE
variable plate_force equal -0.05*((time<0.004)*time/0.004+(time>=0.004))
"""

BUILT_IN = """fix plate_nve plate nve
fix hold plate setforce 0.0 NULL 0.0
fix load plate aveforce NULL v_plate_force NULL
variable fx_plate equal f_hold[1]
variable fy_plate equal f_load[2]
"""

CUSTOM = """fix plate plate plate/load v_plate_force
variable fx_plate equal f_plate[1]
variable fy_plate equal f_plate[2]
"""

RUN = """fix record all print 500 "${fx_plate} ${fy_plate}" file plate.txt screen no
run 20000
write_data out.data
"""


def _run(engine, folder, fixes, nprocs):
    log = run_lammps(engine, folder, SETUP + fixes + RUN, nprocs=nprocs)
    return log, (folder / "out.data").read_text(), (folder / "plate.txt").read_text()


@pytest.mark.parametrize("nprocs", [1, 2])
def test_plate_load_is_the_three_fixes_bit_for_bit(engine, tmp_path, nprocs):
    if nprocs > 1 and shutil.which("mpirun") is None:
        pytest.skip("no mpirun")
    log_a, data_a, plate_a = _run(engine, tmp_path / "built_in", BUILT_IN, nprocs)
    log_b, data_b, plate_b = _run(engine, tmp_path / "custom", CUSTOM, nprocs)
    builds = [int(line.split("=")[1]) for line in log_b.splitlines()
              if line.startswith("Neighbor list builds")]
    assert builds and builds[-1] > 10, "the atoms must be re-sorted and re-listed during the run"
    assert plate_a == plate_b
    assert data_a == data_b
    # the plate did bear on the bed: the bed's push on it reached half the full load
    pushes = [float(line.split()[1]) for line in plate_b.splitlines() if not line.startswith("#")]
    n_plate = int(log_b.split("Created ")[2].split()[0])
    assert max(pushes) > 0.5 * 0.05 * n_plate


@pytest.mark.parametrize("args, words", [
    ("", "expected 'fix ID group plate/load value'"),
    ("v_missing", "variable missing does not exist"),
])
def test_plate_load_refuses_bad_arguments(engine, tmp_path, args, words):
    deck = SETUP + f"fix plate plate plate/load {args}\nrun 1\n"
    text = run_lammps(engine, tmp_path, deck, expect_error=True)
    assert words in text
