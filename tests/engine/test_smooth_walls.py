"""Smooth side walls (box.side_walls = "smooth"; gran/distance keyword ``smooth GROUP``): a
grain pressed against a frictionless wall disc and sliding along it feels only the normal
force, which passes through its centre: no torque (its spin stays exactly zero) and no
tangential deceleration. Against the same wall left rough, friction spins it up until it
rolls at 2/3 of its speed."""

from __future__ import annotations

import math

import pytest

from engine_helpers import AREAL_DENSITY, KN, KS, MU, run_lammps, thermo_table
from shearbox.physics.laws import ContactSpec, pair_commands

pytestmark = pytest.mark.lammps

R_GRAIN, R_WALL = 0.0015, 0.1      # a big wall disc: its curvature is negligible here
PUSH_N, V0, DT, STEPS = 1.0, 0.01, 1e-7, 2000


def deck(law: str, smooth: bool) -> str:
    spec = ContactSpec(law=law, kn_n_per_m=KN, ks_n_per_m=KS, mu=MU,
                       damping_ratio_normal=0.2, damping_ratio_tangential=0.2,
                       max_contact_distance_m=2 * R_WALL,
                       smooth_group="wallg" if smooth else None)
    overlap = PUSH_N / KN
    x_grain = R_GRAIN - overlap          # the wall disc's surface is at x = 0
    lines = [
        "units si", "dimension 2", "boundary f f p", "atom_style sphere", "atom_modify map array",
        "region box block -0.21 0.02 -0.02 0.02 -0.001 0.001", "create_box 2 box",
        f"create_atoms 2 single {-R_WALL!r} 0.0 0.0 units box",
        f"create_atoms 1 single {x_grain!r} 0.0 0.0 units box",
        f"set type 1 diameter {2 * R_GRAIN!r}", f"set type 2 diameter {2 * R_WALL!r}",
        f"set type 1 density/disc {AREAL_DENSITY!r}", f"set type 2 density/disc {AREAL_DENSITY * 1e3!r}",
        "group grain type 1", "group wallg type 2",
        *pair_commands(spec),
        "neighbor 0.001 bin", "neigh_modify delay 0 every 1 check yes",
        f"timestep {DT!r}",
        "fix move grain nve/sphere disc", f"fix push grain addforce {-PUSH_N!r} 0.0 0.0",
        "fix flat all enforce2d",
        f"velocity grain set 0.0 {V0!r} 0.0",
        "variable vy equal vy[2]",
        "compute spin grain property/atom omegaz", "compute wz grain reduce sum c_spin",
        "thermo_style custom step v_vy c_wz", "thermo 500",
        f"run {STEPS}",
    ]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("law", ["spring", "distance"])
def test_a_grain_slides_freely_along_a_smooth_wall_and_is_stopped_by_a_rough_one(engine, tmp_path, law):
    smooth = thermo_table(run_lammps(engine, tmp_path / "smooth", deck(law, True)))[-1]
    rough = thermo_table(run_lammps(engine, tmp_path / "rough", deck(law, False)))[-1]
    # smooth: the normal force passes through the centre: no torque at all
    assert (smooth["c_wz"] == 0.0).all()
    # and nothing along the wall but the normal force's own turn on the big disc: at height
    # y = V0 t it has a component F y / (R_wall + R_grain) along the slide, so
    # vy = V0 (1 + F t^2 / (2 (R_wall + R_grain) m))
    mass = AREAL_DENSITY * math.pi * R_GRAIN ** 2
    t = STEPS * DT
    expected = V0 * (1 + PUSH_N * t ** 2 / (2 * (R_WALL + R_GRAIN) * mass))
    assert smooth["v_vy"][-1] == pytest.approx(expected, rel=2e-5)
    assert expected / V0 - 1 > 1e-3       # the check resolves that turn
    # rough: friction (0.51 N on 0.19 g) spins the disc up until it rolls, within 0.01 ms:
    # momentum about the contact point is kept, m V0 = m v + I w / a with I = m a^2 / 2 and
    # w a = v at rolling, so v = 2/3 V0 (the distance law's slight rolling resistance,
    # docs/distance_law.md, is within the tolerance here)
    assert rough["v_vy"][-1] == pytest.approx(2 / 3 * V0, rel=0.02)
    if law == "spring":   # the spring rolls without slip; the distance law does not settle
        assert abs(rough["c_wz"][-1]) * R_GRAIN == pytest.approx(rough["v_vy"][-1], rel=0.02)
    else:                 # on rolling (eq. 7 acts on v_t + v_theta/2, not on the slip)
        assert abs(rough["c_wz"][-1]) > 0.5 * V0 / R_GRAIN


def test_pair_granular_laws_refuse_smooth_walls():
    with pytest.raises(ValueError, match="cannot make some walls frictionless"):
        ContactSpec(law="spring_builtin", kn_n_per_m=KN, ks_n_per_m=KS, mu=MU,
                    damping_ratio_normal=0.2, damping_ratio_tangential=0.2,
                    max_contact_distance_m=0.004, smooth_group="sides")
