"""shearbox.model.cost: atoms counted from the geometry, the one dt ratio, atom-steps."""

import math
import warnings
from pathlib import Path

import pytest

from shearbox.physics import geometry
from shearbox.model import cost
from shearbox.reduction import diagnostics
from shearbox.model.case import TimeStepWarning, dt_figures, load_case

ROOT = Path(__file__).resolve().parents[1]


def _case(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return load_case(ROOT / "cases" / name)


def test_box_atoms_of_a_small_box_counted_by_hand():
    # quick.toml (4 cm box): each row and column counted from the case's own figures
    case = _case("quick.toml")
    m = case.model
    n = m.study.sizes[0]
    d_w, width = case.wall_disc_diameter_m, m.box.width_m
    top = 0.5 * m.box.height_m           # a specimen well inside the box
    bottom = geometry.bottom_count(width, d_w)
    plate = geometry.plate_count(width, d_w, case.plate_gap_m)
    k_top = geometry.lattice_index(m.box.height_m, d_w)   # side columns, both halves
    # a flange: discs from d_w beyond its column to flange_length from the wall, spacing d_w
    flange = math.ceil((case.flange_length_m - d_w) / d_w - 1e-9) + 1
    by_hand = n + bottom + plate + 2 * k_top + 2 * flange
    assert cost.box_atoms(case, n, height_m=top) == by_hand


def test_box_atoms_match_an_assembled_full_size_box():
    # maru2019_cs's n1500-s1 box, as shearbox assembled it: 2141 atoms
    assert cost.box_atoms(_case("maru2019_cs.toml"), 1500, height_m=0.07310097259061682) == 2141
    # 2000 discs in the 10 cm box: the walls are raised above the tall specimen, so the box
    # holds more wall discs than the 1500-disc one
    walls_1500 = cost.box_atoms(_case("maru2019_cs.toml"), 1500) - 1500
    walls_2000 = cost.box_atoms(_case("maru2019_cs_n2000.toml"), 2000) - 2000
    assert walls_2000 > walls_1500


def test_one_dt_ratio_everywhere():
    case = _case("quick.toml")
    m = case.model
    m_min = 2650.0 * 0.01 * math.pi * 0.001 ** 2        # a 2 mm disc, 1 cm thick
    unit = math.sqrt(m_min / 1e8)
    assert cost.case_contact_time_unit_s(case) == pytest.approx(unit)
    assert cost.case_dt_ratio(case) == pytest.approx(m.time.dt_s / unit)
    assert dt_figures(m.time.dt_s, m_min, 1e8)["dt_ratio"] == pytest.approx(m.time.dt_s / unit)
    meta = {"grain_density_kg_m3": 2650.0, "thickness_m": 0.01, "d_min_m": 0.002,
            "kn_n_per_m": 1e8, "dt_s": 4e-7, "sigma_pa": 1e5, "d50_m": 0.003}
    assert diagnostics.dt_ratio(meta) == pytest.approx(4e-7 / unit)
    assert math.isnan(cost.record_dt_ratio({"dt_s": 1e-6}))


def test_atom_steps_of_a_protocol():
    found = cost.test_cost(atoms=2000, dt_s=1e-6, velocity_m_s=1e-3, shear_m=3e-3,
                           compaction_s=0.05)
    assert (found.shear_steps, found.compaction_steps) == pytest.approx((3e6, 5e4))
    assert found.atom_steps == pytest.approx(2000 * 3.05e6)
    assert found.hours(2000 * 3.05e6 / 3600) == pytest.approx(1.0)
    case = _case("quick.toml")
    m = case.model
    tests = len(m.study.laws) * len(m.study.seeds) * len(m.study.normal_stresses_pa)
    atoms = cost.box_atoms(case, m.study.sizes[0])
    one = cost.test_cost(atoms, m.time.dt_s, m.shear.velocity_m_s, m.shear.distance_m,
                         m.compaction.max_time_s)
    assert cost.study_atom_steps(case) == pytest.approx(tests * one.atom_steps)


def test_a_ramped_start_up_costs_the_steps_of_its_length_at_v():
    """A ramp over R steps reaches the hard limit (R - 1) / 2 steps later (deck.shear_plan),
    about the steps the box would need at V for ramp_m: the estimate counts the same steps
    as the decks (to their rounding up to a whole step)."""
    import tomllib
    from shearbox.model.case import parse_case
    from shearbox.paths import REPO_DIR
    from shearbox.run import deck

    raw = tomllib.loads((REPO_DIR / "cases" / "quick.toml").read_text())
    steady = parse_case(raw, "quick.toml")
    raw.setdefault("shear", {})["ramp_m"] = 0.001
    ramped = parse_case(raw, "quick.toml")
    m = steady.model
    tests = len(m.study.laws) * len(m.study.seeds) * len(m.study.normal_stresses_pa)
    atoms = cost.box_atoms(steady, m.study.sizes[0])
    extra_steps = deck.shear_plan(ramped).max_steps - deck.shear_plan(steady).max_steps
    assert extra_steps == pytest.approx(0.001 / (m.shear.velocity_m_s * m.time.dt_s), abs=1)
    assert cost.study_atom_steps(ramped) - cost.study_atom_steps(steady) == pytest.approx(
        tests * atoms * extra_steps, abs=tests * atoms * 1.0)
    # by hand: R = 2 ramp_m / (V dt) steps of ramp, (R - 1) / 2 of them late
    ramp = round(2 * 0.001 / (m.shear.velocity_m_s * m.time.dt_s))
    assert cost.study_atom_steps(ramped) - cost.study_atom_steps(steady) == pytest.approx(
        tests * atoms * (ramp - 1) / 2, rel=1e-9)
