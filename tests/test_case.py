"""Case files: defaults are the paper's, every bad input is refused with one line naming
the file, the field and the value."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import pytest

from shearbox.model.case import (HARD_DT_RATIO, CaseError, TimeStepWarning, dt_figures, load_case,
                           parse_case)
from shearbox.units import parse_quantity


def quiet_parse(raw, source="case.toml"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, source)


def refused(raw, field, value_text, reason_part=""):
    with pytest.raises(CaseError) as info:
        quiet_parse(raw, "bad.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("bad.toml: ")
    assert field in message, message
    assert value_text in message, message
    assert reason_part in message, message
    return message


def test_defaults_are_the_papers_table_1_and_2_in_si():
    case = quiet_parse({})
    m = case.model
    assert m.contact.kn_n_per_m == 1.0e8       # 1.0e6 N/cm
    assert m.contact.ks_n_per_m == 2.5e7       # 2.5e5 N/cm
    assert m.contact.mu == 0.51
    assert m.particles.density_kg_m3 == 2650.0  # 2.65e-3 kg/cm^3
    assert (m.particles.d_min_m, m.particles.d_max_m) == (0.002, 0.004)
    assert m.particles.thickness_m == 0.01
    assert m.packing.damping_ratio == 1.0 and m.shear.damping_ratio == 0.215
    assert m.compaction.damping_ratio == 0.215
    assert m.time.dt_s == 1e-6 and m.shear.velocity_m_s == 1e-3
    assert (m.box.width_m, m.box.height_m) == (0.2, 0.1)
    assert m.study.sizes == [1500, 2000]
    assert m.study.normal_stresses_pa == [1e5, 2e5, 3e5, 4e5]


def test_paper_time_step_is_allowed_with_a_warning_giving_the_figures():
    with pytest.warns(TimeStepWarning) as record:
        case = parse_case({}, "paper.toml")
    text = str(record[0].message)
    assert "time.dt_s = 1e-06" in text and "paper.toml" in text
    # independent figures: m_min = 2650 * 0.01 * pi * 0.001^2
    m_min = 2650 * 0.01 * math.pi * 0.001**2
    ratio = 1e-6 / math.sqrt(m_min / 1e8)
    steps = math.pi * math.sqrt(m_min / 2 / 1e8) / 1e-6
    assert f"{ratio:.3g}" in text and f"{steps:.3g}" in text
    assert 1.0 < ratio < 1.2 and 1.9 < steps < 2.2
    assert case.warnings


def test_time_step_warning_names_the_laws_it_is_unstable_for():
    from shearbox.physics.laws import law
    spring, hertz = law("spring").stable_dt_ratio, law("hertz_mindlin").stable_dt_ratio
    # a ratio between the two laws' limits: inside for spring, beyond for hertz_mindlin
    ratio = 0.5 * (spring + hertz)
    m_min = 2650 * 0.01 * math.pi * 0.001**2
    dt = ratio * math.sqrt(m_min / 1e8)
    mixed = quiet_parse({"time": {"dt_s": dt}, "study": {"laws": ["spring", "hertz_mindlin"]}})
    text = " ".join(mixed.warnings)
    assert f"hertz_mindlin ({hertz:g})" in text and "spring (" not in text
    # inside the map of every law of the study: no warning (the threshold is the map's)
    spring_only = quiet_parse({"time": {"dt_s": dt}, "study": {"laws": ["spring"]}})
    assert not spring_only.warnings


def test_time_step_warning_follows_each_laws_stable_ratio():
    from shearbox.physics.laws import LAWS
    m_min = 2650 * 0.01 * math.pi * 0.001**2
    for name, record in LAWS.items():
        raw = {"study": {"laws": [name]}, "packing": {"dt_s": 2e-7}}
        inside = quiet_parse({**raw, "time": {"dt_s": 0.95 * record.stable_dt_ratio
                                              * math.sqrt(m_min / 1e8)}})
        assert not inside.warnings, (name, inside.warnings)
        beyond = quiet_parse({**raw, "time": {"dt_s": 1.05 * record.stable_dt_ratio
                                              * math.sqrt(m_min / 1e8)}})
        assert f"{name} ({record.stable_dt_ratio:g})" in " ".join(beyond.warnings) or \
            "damped stability limit" in " ".join(beyond.warnings), (name, beyond.warnings)


def test_on_liggghts_hertz_mindlin_is_warned_about_at_its_own_smaller_limit():
    """LIGGGHTS's Mindlin spring is 3.4 x stiffer (docs/engines.md): its Hertz/Mindlin lost
    atoms at ratio 0.44 where LAMMPS's ran, and its limit is the 0.33 at which it ran
    clean. A ratio between that and LAMMPS's 0.4 is warned about on LIGGGHTS only."""
    from shearbox.physics.laws import law
    on_liggghts = law("hertz_mindlin").stable_ratio("linear", "liggghts")
    assert on_liggghts == 0.33 < law("hertz_mindlin").stable_ratio("linear", "lammps") == 0.4
    m_min = 2650 * 0.01 * math.pi * 0.001**2
    raw = {"study": {"laws": ["hertz_mindlin"]}, "packing": {"dt_s": 2e-7},
           "time": {"dt_s": 0.37 * math.sqrt(m_min / 1e8)}}
    assert not quiet_parse(raw).warnings
    text = " ".join(quiet_parse({**raw, "engine": {"name": "liggghts"}}).warnings)
    assert "hertz_mindlin (0.33 on liggghts, docs/engines.md)" in text, text
    # the spring law has no limit of its own there: the LAMMPS map's
    assert law("spring").stable_ratio("linear", "liggghts") == law("spring").stable_dt_ratio


def test_under_power15_the_warning_follows_the_power15_map():
    """Under normal_reading power15 the limits are the records' stable_dt_ratio_power15,
    on the ratio with the tangent stiffness at sigma_max d50 t, computed here by hand."""
    from shearbox.physics.laws import law
    spring15, distance15 = (law("spring").stable_dt_ratio_power15,
                            law("distance").stable_dt_ratio_power15)
    assert distance15 < spring15 < law("spring").stable_dt_ratio
    m_min = 2650 * 0.01 * math.pi * 0.001**2
    force = 2e5 * 0.003 * 0.01                       # sigma_max d50 t (d50 of 2-4 mm)
    k_tan = 1.5 * 1e9 ** (2 / 3) * force ** (1 / 3)  # dF/d(delta) of F = kn delta^1.5
    ratio = 0.5 * (spring15 + distance15)            # inside spring's map, beyond distance's
    raw = {"study": {"laws": ["spring", "distance"], "normal_stresses_pa": [1e5, 2e5]},
           "contact": {"normal_reading": "power15", "kn_n_per_m": 1e9, "ks_n_per_m": 2.5e8},
           "packing": {"dt_s": 2e-7},
           "time": {"dt_s": ratio * math.sqrt(m_min / k_tan)}}
    text = " ".join(quiet_parse(raw).warnings)
    assert f"distance ({distance15:g})" in text and "spring (" not in text
    assert f"{ratio:.3g}" in text
    # the same ratio under the linear reading is inside both laws' maps
    linear = {**raw, "contact": {}, "time": {"dt_s": ratio * math.sqrt(m_min / 1e8)}}
    assert not quiet_parse(linear).warnings


def test_packing_time_step_is_judged_by_the_packing_law():
    from shearbox.physics.laws import law
    m_min = 2650 * 0.01 * math.pi * 0.001**2
    # hertz_mindlin packs (h = 0.2, so the damped limit is far): beyond its own limit
    dt = 1.05 * law("hertz_mindlin").stable_dt_ratio * math.sqrt(m_min / 1e8)
    case = quiet_parse({"study": {"laws": ["spring"]}, "time": {"dt_s": 2e-7},
                        "packing": {"law": "hertz_mindlin", "dt_s": dt, "damping_ratio": 0.2}})
    assert any("packing.dt_s" in w and "hertz_mindlin (" in w for w in case.warnings)


def test_the_demo_case_loads_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", TimeStepWarning)
        case = load_case(Path(__file__).resolve().parents[1] / "cases" / "quick.toml")
    assert not case.warnings


def test_time_step_past_the_hard_limit_is_refused_unless_insisted():
    message = refused({"time": {"dt_s": 3e-6}}, "time.dt_s", "3e-06", "allow_unstable_dt")
    assert str(HARD_DT_RATIO) in message
    case = quiet_parse({"time": {"dt_s": 3e-6, "allow_unstable_dt": True}})
    assert case.model.time.dt_s == 3e-6


def test_packing_time_step_is_checked_too():
    refused({"packing": {"dt_s": 5e-6}}, "packing.dt_s", "5e-06", "beyond stability")


def test_dt_figures_independent():
    fig = dt_figures(1e-7, 4.0e-4, 1e8)
    assert fig["dt_ratio"] == pytest.approx(1e-7 / math.sqrt(4e-12))
    assert fig["contact_steps"] == pytest.approx(math.pi * math.sqrt(2e-12) / 1e-7)


@pytest.mark.parametrize("raw, field, value", [
    ({"box": {"widht_m": 0.2}}, "box.widht_m", "0.2"),
    ({"colour": "red"}, "colour", "'red'"),
    ({"shear": {"velocity": 1e-3}}, "shear.velocity", "0.001"),
])
def test_unknown_keys_are_refused(raw, field, value):
    refused(raw, field, value, "unknown key")


@pytest.mark.parametrize("raw, field, value", [
    ({"study": {"sizes": [1.5]}}, "study.sizes.0", "1.5"),
    ({"study": {"sizes": "300"}}, "study.sizes", "'300'"),
    ({"study": {"seeds": ["a"]}}, "study.seeds.0", "'a'"),
    ({"box": {"width_m": True}}, "box.width_m", "True"),
    ({"time": {"allow_unstable_dt": "maybe"}}, "time.allow_unstable_dt", "'maybe'"),
    ({"output": {"record_every_steps": 10.5}}, "output.record_every_steps", "10.5"),
])
def test_wrong_types_are_refused(raw, field, value):
    refused(raw, field, value)


@pytest.mark.parametrize("raw, field, value, reason", [
    ({"box": {"width_m": "20 kPa"}}, "box.width_m", "'20 kPa'", "is a stress, expected a length"),
    ({"contact": {"kn_n_per_m": "1e6 Pa"}}, "contact.kn_n_per_m", "'1e6 Pa'", "expected a stiffness"),
    ({"shear": {"velocity_m_s": "1 mm"}}, "shear.velocity_m_s", "'1 mm'", "expected a velocity"),
    ({"particles": {"d_min_m": "2 furlongs"}}, "particles.d_min_m", "'2 furlongs'", "unknown unit"),
])
def test_wrong_units_are_refused(raw, field, value, reason):
    refused(raw, field, value, reason)


def test_units_are_converted_to_si():
    case = quiet_parse({"box": {"width_m": "20 cm"}, "contact": {"kn_n_per_m": "1.0e6 N/cm"},
                        "study": {"normal_stresses_pa": ["100 kPa", 2e5]},
                        "shear": {"velocity_m_s": "1 mm/s"}})
    assert case.model.box.width_m == pytest.approx(0.2)
    assert case.model.contact.kn_n_per_m == pytest.approx(1e8)
    assert case.model.study.normal_stresses_pa == pytest.approx([1e5, 2e5])
    assert case.model.shear.velocity_m_s == pytest.approx(1e-3)
    assert parse_quantity("2.65 g/cm3", "density") == pytest.approx(2650)


@pytest.mark.parametrize("raw, field, value", [
    ({"box": {"width_m": -0.2}}, "box.width_m", "-0.2"),
    ({"box": {"height_m": 0}}, "box.height_m", "0"),
    ({"particles": {"density_kg_m3": -2650}}, "particles.density_kg_m3", "-2650"),
    ({"particles": {"thickness_m": 0.0}}, "particles.thickness_m", "0.0"),
    ({"contact": {"mu": -0.1}}, "contact.mu", "-0.1"),
    ({"study": {"normal_stresses_pa": [1e5, -2e5]}}, "study.normal_stresses_pa.1", "-200000.0"),
    ({"study": {"sizes": [0]}}, "study.sizes.0", "0"),
    ({"time": {"dt_s": 0}}, "time.dt_s", "0"),
    ({"shear": {"distance_m": "-1 mm"}}, "shear.distance_m", "'-1 mm'"),
    ({"box": {"split_fraction": 1.2}}, "box.split_fraction", "1.2"),
])
def test_non_positive_or_out_of_range_values_are_refused(raw, field, value):
    refused(raw, field, value)


def test_a_compaction_damping_ratio_of_its_own_is_refused_not_ignored():
    # compaction and shear run one pair style, whose dashpots take shear.damping_ratio
    refused({"compaction": {"damping_ratio": 0.5}}, "compaction.damping_ratio", "0.5",
            "shear.damping_ratio = 0.215")
    both = quiet_parse({"compaction": {"damping_ratio": 0.5}, "shear": {"damping_ratio": 0.5}})
    assert both.model.shear.damping_ratio == 0.5
    # the shear's own ratio alone is the one of both stages: accepted
    assert quiet_parse({"shear": {"damping_ratio": 0.05}}).model.shear.damping_ratio == 0.05


def test_impossible_geometry_is_refused():
    refused({"box": {"width_m": 0.03}}, "box.width_m", "0.03", "narrower than 10 largest diameters")
    refused({"study": {"sizes": [5000]}}, "box.height_m", "0.1", "cannot fit")
    refused({"particles": {"d_min_m": 0.005, "d_max_m": 0.004}}, "particles.d_min_m", "0.005",
            "larger than particles.d_max_m")
    refused({"box": {"plate_gap_m": 0.0015}}, "box.plate_gap_m", "0.0015", "below d_min/2")
    refused({"box": {"wall_disc_diameter_m": 0.003}}, "box.wall_disc_diameter_m", "0.003")
    refused({"shear": {"distance_m": 0.15}}, "shear.distance_m", "0.15", "half the box width")


def test_bad_law_and_repeats_are_refused():
    refused({"study": {"laws": ["springy"]}}, "study.laws.0", "'springy'", "'spring'")
    refused({"study": {"laws": ["spring", "spring"]}}, "study.laws", "['spring', 'spring']", "repeated")


def test_the_paper_fits_its_own_box():
    """2000 discs of 2-4 mm in 20 x 10 cm: the paper's largest specimen must be accepted."""
    case = quiet_parse({"study": {"sizes": [2000]}})
    assert case.model.study.sizes == [2000]


def test_bad_toml_and_missing_file(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[box\nwidth_m = 1\n")
    with pytest.raises(CaseError) as info:
        load_case(bad)
    assert str(bad) in str(info.value) and "TOML" in str(info.value)
    with pytest.raises(FileNotFoundError):
        load_case(tmp_path / "nope.toml")


def test_error_names_the_file_it_came_from(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[box]\nwidth_m = -1\n")
    with pytest.raises(CaseError) as info:
        load_case(path)
    assert str(info.value).startswith(f"{path}: box.width_m = -1")


def test_study_is_the_product_of_its_choices(repo):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        full = load_case(repo / "cases" / "maru2019.toml")
        quick = load_case(repo / "cases" / "quick.toml")
    assert len(full.specimens()) == 2 and len(full.tests()) == 2 * 4 * 3
    assert len({t.test_id for t in full.tests()}) == 24
    assert {t.law for t in full.tests()} == {"spring", "distance", "hertz_mindlin"}
    assert full.model.time.dt_s == 1e-6 and full.model.shear.velocity_m_s == 1e-3
    q = quick.model
    # the demo's answer is an interval over specimens: at least 3 of them
    assert 200 <= q.study.sizes[0] <= 400 and len(q.study.seeds) >= 3
    assert len(q.study.normal_stresses_pa) >= 1
    assert {"spring", "distance"} <= set(q.study.laws)
    assert q.box.width_m >= 10 * q.particles.d_max_m
    assert q.time.dt_s <= 1e-6


def test_a_key_added_later_leaves_the_digest_of_older_studies_alone():
    """packing.stiffness_scale came after run folders existed: at its default (what those
    folders ran) it is left out of case.json and the digest, so they stay the same study;
    set, it is in both."""
    plain = quiet_parse({})
    assert "stiffness_scale" not in plain.to_dict()["packing"]
    again = quiet_parse({"packing": {"stiffness_scale": 1.0}})
    assert again.digest() == plain.digest()
    soft = quiet_parse({"packing": {"stiffness_scale": 0.0625, "dt_s": 8e-7}})
    assert soft.to_dict()["packing"]["stiffness_scale"] == 0.0625
    assert soft.digest() != quiet_parse({"packing": {"dt_s": 8e-7}}).digest()


def test_a_folder_made_while_side_walls_was_written_is_the_same_study():
    """box.side_walls was written into case.json whatever its value for a while; a folder
    of that time, or one from before the key existed, holds the same study."""
    case = quiet_parse({})
    assert "side_walls" not in case.to_dict()["box"]
    written = case.digest(frozenset({("box", "side_walls")}))
    assert written != case.digest()
    assert {written, case.digest()} <= case.accepted_digests()
    smooth = quiet_parse({"box": {"side_walls": "smooth"}})
    assert smooth.to_dict()["box"]["side_walls"] == "smooth"
    assert not smooth.accepted_digests() & case.accepted_digests()


# --------------------------------------------------------------------------- units as SI writes them
@pytest.mark.parametrize("text, kind, si", [
    ("100 mPa", "stress", 0.1), ("100 MPa", "stress", 1e8), ("100 kPa", "stress", 1e5),
    ("2 mm", "length", 2e-3), ("2 Mm", "length", 2e6), ("3 ms", "time", 3e-3),
    ("3 Ms", "time", 3e6), ("2 µm", "length", 2e-6), ("2 um", "length", 2e-6),
    ("2.65 g/cm3", "density", 2650.0), ("1 kN/m^2", "stress", 1e3),
    ("9.81 m/s2", "acceleration", 9.81), ("1e6 N/cm", "stiffness", 1e8), ("5 g", "mass", 5e-3),
])
def test_units_are_read_exactly_as_si_writes_them(text, kind, si):
    assert parse_quantity(text, kind) == pytest.approx(si, rel=1e-15)


@pytest.mark.parametrize("text, kind, meant", [
    ("100 kpa", "stress", "'kPa'"), ("2 MM", "length", "'Mm' or 'mm'"), ("1 S", "time", "'s'"),
    ("100 KPA", "stress", "'kPa'"),
])
def test_a_unit_in_the_wrong_case_is_refused_with_what_it_may_mean(text, kind, meant):
    with pytest.raises(ValueError, match="case-sensitive") as info:
        parse_quantity(text, kind)
    assert meant in str(info.value)


def test_milli_pascal_is_never_mega_pascal_and_is_refused_as_implausible():
    """A case at "100 mPa" was built at 100 MPa when units were read case-insensitively:
    it is 0.1 Pa, far below the specimen's own weight per width, and refused."""
    message = refused({"study": {"normal_stresses_pa": ["100 mPa"]}},
                      "study.normal_stresses_pa.0", "'100 mPa'", "own weight")
    assert "0.1 Pa" in message


def test_an_overflowing_number_is_refused():
    refused({"study": {"normal_stresses_pa": ["1e400 Pa"]}}, "study.normal_stresses_pa.0",
            "1e400", "finite")


# --------------------------------------------------------------------------- plausibility bounds
@pytest.mark.parametrize("raw, field, value, reason", [
    ({"study": {"normal_stresses_pa": [1e300]}}, "study.normal_stresses_pa.0", "1e+300", "overlaps"),
    ({"study": {"normal_stresses_pa": [1e5, 5e8]}}, "study.normal_stresses_pa.1", "500000000.0", "overlaps"),
    ({"study": {"normal_stresses_pa": [10.0]}}, "study.normal_stresses_pa.0", "10.0", "own weight"),
    ({"time": {"dt_s": 1e-30}}, "time.dt_s", "1e-30", "below 0.001"),
    ({"packing": {"dt_s": 1e-12}}, "packing.dt_s", "1e-12", "below 0.001"),
    ({"shear": {"velocity_m_s": 1e-300}}, "shear.velocity_m_s", "1e-300", "2147483647"),
    ({"shear": {"velocity_m_s": 100.0}}, "shear.velocity_m_s", "100.0", "inertial number"),
    ({"output": {"record_every_steps": 10**15}}, "output.record_every_steps", "1000000000000000", "32-bit"),
    ({"output": {"record_every_steps": 10**6}}, "output.record_every_steps", "1000000", "segment"),
    ({"study": {"sizes": [2_000_000]}}, "study.sizes.0", "2000000", "1,000,000"),
    ({"study": {"sizes": [5]}}, "study.sizes.0", "5", "discs"),
    ({"study": {"sizes": [20]}}, "study.sizes.0", "20", "split"),
    ({"box": {"plate_mass_kg": float("inf")}}, "box.plate_mass_kg", "inf", "finite"),
    ({"box": {"plate_mass_kg": 1e300}}, "box.plate_mass_kg", "1e+300", "period"),
    ({"box": {"plate_mass_kg": 1e-9}}, "box.plate_mass_kg", "1e-09", "smallest grain"),
    ({"box": {"width_m": "0.2 Mm"}}, "box.width_m", "'0.2 Mm'", "10000 largest diameters"),
    ({"box": {"height_m": 5.0}}, "box.height_m", "5.0", "need"),
    ({"box": {"wall_disc_diameter_m": 1e-5}}, "box.wall_disc_diameter_m", "1e-05", "smooth plane"),
    ({"box": {"plate_gap_m": 1e-7}}, "box.plate_gap_m", "1e-07", "side walls"),
    ({"box": {"flange_margin_m": 1e-6}}, "box.flange_margin_m", "1e-06", "flange"),
    ({"box": {"wall_mass_factor": 0.01}}, "box.wall_mass_factor", "0.01", "time-step"),
    ({"particles": {"d_min_m": 2.0, "d_max_m": 4.0}}, "particles.d_min_m", "2.0", "metres"),
    ({"particles": {"d_min_m": 2e-4}}, "particles.d_max_m", "0.004", "10 x"),
    ({"particles": {"density_kg_m3": 2.65}}, "particles.density_kg_m3", "2.65", "g/cm3"),
    ({"particles": {"thickness_m": 10.0}}, "particles.thickness_m", "10.0", "d_max"),
    ({"contact": {"ks_n_per_m": 1e9}}, "contact.ks_n_per_m", "1000000000.0", "ks / kn"),
    ({"contact": {"mu": 51.0}}, "contact.mu", "51.0", "tan 84"),
    ({"contact": {"xi": 200.0}, "study": {"laws": ["distance"]}}, "contact.xi", "200.0", "paper"),
    ({"contact": {"cohesion_n": 1e6}}, "contact.cohesion_n", "1000000.0", "overlaps"),
    ({"shear": {"damping_ratio": 21.5}}, "shear.damping_ratio", "21.5", "percentage"),
    ({"packing": {"gravity_m_s2": 981.0}}, "packing.gravity_m_s2", "981.0", "cm/s^2"),
    ({"packing": {"fill_fraction": 0.9}}, "packing.fill_fraction", "0.9", "jams"),
    ({"packing": {"ke_ratio": 0.5}}, "packing.ke_ratio", "0.5", "hop"),
    ({"packing": {"max_time_s": 1e6}}, "packing.max_time_s", "1000000.0", "largest run"),
    ({"packing": {"check_every_steps": 10**8}}, "packing.check_every_steps", "100000000", "never"),
    ({"packing": {"stiffness_scale": 1e-9}}, "packing.stiffness_scale", "1e-09", "overlap"),
    ({"compaction": {"ramp_time_s": 1e-5}}, "compaction.ramp_time_s", "1e-05", "at once"),
    ({"compaction": {"window_s": 5.0}}, "compaction.window_s", "5.0", "means"),
    ({"compaction": {"plate_speed_m_s": 0.1}}, "compaction.plate_speed_m_s", "0.1", "at rest"),
    ({"shear": {"segment_m": 1e-9}}, "shear.segment_m", "1e-09", "segments"),
    ({"shear": {"tau_trend": 5.0}}, "shear.tau_trend", "5.0", "any series"),
    ({"output": {"snapshots": True, "snapshot_every_steps": 10}}, "output.snapshot_every_steps", "10", "snapshots"),
    ({"output": {"visual_every_m": 1e-9}}, "output.visual_every_m", "1e-09", "frames"),
    ({"contact": {"hertz_reference_radius_m": 0.1}, "study": {"laws": ["hertz_mindlin"]}},
     "contact.hertz_reference_radius_m", "0.1", "radii"),
])
def test_implausible_values_are_refused_with_their_reason(raw, field, value, reason):
    refused(raw, field, value, reason)


def test_every_shipped_case_and_sweep_variant_is_inside_the_bounds(repo):
    """The bounds are set around the shipped studies: a shipped case that failed one would
    mean the bound is wrong."""
    from shearbox.studies import sweep
    for path in sorted((repo / "cases").glob("*.toml")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            load_case(path)
    for path in sorted((repo / "sweeps").glob("*.toml")):
        assert sweep.load_sweep(path).variants
