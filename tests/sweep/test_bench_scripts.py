"""The rules of the bench scripts that compare protocols, on hand-made tables (no LAMMPS)."""

import importlib.util
import math
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _bench(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def protocol_check():
    return _bench("protocol_check")


@pytest.fixture(scope="module")
def velocity_pairs():
    return _bench("velocity_pairs")


def _row(variant, law, phi, tau100, tau400, atom_steps, complete=True):
    return {"variant": variant, "law": law, "dt_s": 4e-7, "dt_ratio": 0.44,
            "velocity_m_s": 0.015, "wall_s": atom_steps / 1e6, "atom_steps": atom_steps,
            "phi_origin_deg": phi, "phi_residual_deg": phi - 2.0,
            "tau_peak_100kpa": tau100, "tau_peak_400kpa": tau400,
            "inertial_number_max": 2.4e-4, "stable": True, "complete": complete}


def test_deviations_are_taken_within_one_law(protocol_check):
    table = pd.DataFrame([
        _row("reference_044", "spring", 18.0, 40.0, 130.0, 8e9),
        _row("study", "spring", 17.5, 30.0, 128.0, 1e9),
        _row("hertz_study", "hertz_mindlin", 19.0, 35.0, 140.0, 2e9),
    ])
    rows = protocol_check.compare(table).set_index("protocol")
    assert rows.loc["study", "dphi_vs_reference_044_deg"] == pytest.approx(-0.5)
    assert rows.loc["study", "dtau_100kpa_vs_reference_044_pct"] == pytest.approx(-25.0)
    assert rows.loc["study", "speedup_atom_steps_vs_reference_044"] == pytest.approx(8.0)
    # the spring reference says nothing about another law's error
    assert math.isnan(rows.loc["hertz_study"].get("dphi_vs_reference_044_deg", math.nan))
    assert "–" in protocol_check.markdown(protocol_check.compare(table)).splitlines()[-1]


def test_a_protocol_missing_a_load_has_no_phi(protocol_check):
    table = pd.DataFrame([
        _row("reference_044", "spring", 18.0, 40.0, math.nan, 4e9),
        _row("study", "spring", 17.5, 30.0, 128.0, 1e9),
    ])
    rows = protocol_check.compare(table).set_index("protocol")
    assert math.isnan(rows.loc["reference_044", "phi_deg"])
    assert math.isnan(rows.loc["study", "dphi_vs_reference_044_deg"])


def _test(seed, sigma, velocity, tau, state="critical_state"):
    return {"test_id": f"n1500-s{seed}-spring-{sigma:g}kpa", "law": "spring",
            "n_particles": 1500, "seed": seed, "sigma_kpa": sigma, "velocity_mm_s": velocity,
            "complete": True, "strength_state": state, "tau_f_kpa": tau,
            "tau_cv_kpa": 0.9 * tau, "inertial_number": 1e-5 * velocity}


def test_velocity_pairs_tabulates_loads_usable_at_both_velocities(velocity_pairs):
    slow, fast = math.tan(math.radians(20)), math.tan(math.radians(18))
    rows = [_test(1, s, 5, slow * s) for s in (100, 400)]
    rows += [_test(1, s, 15, fast * s) for s in (100, 400)] + [_test(2, 100, 15, 30.0)]
    rows += [_test(2, 100, 5, 30.0, state="unfinished")]    # not usable: no pair
    table = velocity_pairs.load_table(pd.DataFrame(rows), 5.0, 15.0, "critical_state",
                                      "tau_f_kpa")
    assert list(table["σ (kPa)"]) == ["100", "400"]
    rel = 100 * (slow / fast - 1)
    assert table["mean Δτ (%)"].iloc[0] == f"{rel:+.1f}"


@pytest.fixture(scope="module")
def velocity_slope():
    return _bench("velocity_slope")


def _phis(values):
    """(seed, velocity, phi) triples as specimen_phis returns them."""
    return pd.DataFrame([{"law": "spring", "n_particles": 1500, "specimen": f"n1500-s{s}",
                          "seed": s, "velocity_mm_s": v, "phi_deg": p,
                          "inertial_number": 1e-5 * v} for s, v, p in values])


def test_velocity_slope_uses_the_library_rate_fit(velocity_slope):
    # the fits themselves are tested in tests/analysis/test_statistics.py
    values = [(s, v, 17.0 + s + 0.05 * v) for s in (1, 2, 3) for v in (5, 15, 30)]
    fits = velocity_slope.fit_models(_phis(values), protocol=5.0, target=1.0).set_index("model")
    assert fits.loc["linear in V", "slope"] == pytest.approx(0.05)
    assert velocity_slope.measured_difference(_phis(values), 5.0, 1.0) is None


def test_velocity_slope_leaves_out_a_specimen_short_of_loads(velocity_slope):
    rows = [_test(1, s, v, math.tan(math.radians(19 - 0.01 * v)) * s)
            for v in (5, 30) for s in (100, 400)]
    rows.append(_test(2, 100, 5, 35.0))
    phis = velocity_slope.specimen_phis(pd.DataFrame(rows))
    assert list(phis["seed"]) == [1, 1]
    assert phis["phi_deg"].to_numpy() == pytest.approx([18.95, 18.7])
    assert phis["inertial_number"].to_numpy() == pytest.approx([5e-5, 3e-4])
    # with --loads 100 the second specimen joins
    assert len(velocity_slope.specimen_phis(pd.DataFrame(rows), {100.0})) == 3


def test_velocity_slope_figure(velocity_slope, tmp_path):
    values = [(s, v, 17.0 + s - 0.05 * v + 0.1 * (-1) ** s) for s in (1, 2, 3) for v in (5, 15, 30)]
    path = tmp_path / "slope.png"
    fits = velocity_slope.fit_models(_phis(values), 5.0, 1.0)
    velocity_slope.slope_figure(_phis(values), fits, path, "test", {"target 1 mm/s": 1.0})
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_paper_conclusions_per_seed_rule_is_the_library_one():
    conclusions = _bench("paper_conclusions")
    t = math.tan(math.radians(20))
    rows = [_test(1, s, 5, t * s) for s in (100, 400)] + [_test(2, 100, 5, t * 100)]
    phis = conclusions.per_seed_phi(pd.DataFrame(rows))
    assert list(phis["specimen"]) == ["n1500-s1"] and phis["phi_deg"].iloc[0] == pytest.approx(20.0)


def test_study_cost_counts_the_boxes_from_the_geometry():
    study_cost = _bench("study_cost")
    atoms = study_cost.box_atoms()
    assert atoms[1500] == 2117 and abs(atoms[2000] - 2625) <= 8


def test_spring_pairs_pair_by_specimen_and_load_and_give_a_t_interval():
    pairs = _bench("spring_pairs")
    rows = []
    for specimen, shift in (("n300-s1", 1.0), ("n300-s2", 3.0), ("n300-s3", 2.0)):
        for sigma in (100.0, 200.0):
            for law, extra in (("spring", shift), ("spring_builtin", 0.0)):
                rows.append({"specimen_id": specimen, "sigma_kpa": sigma, "law": law,
                             "tau_peak_kpa": 0.5 * sigma + extra, "complete": True})
    rows.append({"specimen_id": "n300-s4", "sigma_kpa": 100.0, "law": "spring",   # no partner
                 "tau_peak_kpa": 99.0, "complete": True})
    wide = pairs.paired(pd.DataFrame(rows).assign(strength_state="unfinished"), "tau_peak_kpa")
    assert len(wide) == 6
    diff = (wide["spring"] - wide["spring_builtin"]).to_numpy()
    assert sorted(diff) == [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]
    # mean 2, sd sqrt(0.8), t(0.975, 5) = 2.5706: half-width 2.5706 sqrt(0.8 / 6)
    half = 2.5706 * math.sqrt(0.8 / 6)
    text = pairs.interval(diff)
    assert text.startswith("+2.00") and f"{2 - half:+.2f} to {2 + half:+.2f}" in text


def test_packing_speed_band_area_is_the_circle_segment_area():
    """The band's grain area: a disc wholly inside counts pi r^2; cut through its centre,
    half; cut at y_c + r/2, the segment below the line, r^2 (2pi/3 + sqrt(3)/4) by hand."""
    packing_speed = _bench("packing_speed")
    r = 0.001
    atoms = pd.DataFrame({"type": [1, 1, 1, 2], "diameter_m": [2 * r] * 4,
                          "x_m": [0.01, 0.02, 0.03, 0.04], "y_m": [0.05, 0.02, 0.0295, 0.05]})
    # band 0.0200-0.0300 m, 0.04 m wide: the first disc is out, the second is cut through its
    # centre (upper half inside), the third's centre is r/2 below the band's top; the wall
    # disc (type 2) is not a grain
    segment = r**2 * (2 * math.pi / 3 + math.sqrt(3) / 4)
    expected = (0.5 * math.pi * r**2 + segment) / (0.04 * 0.01)
    assert packing_speed.band_area_fraction(atoms, 0.04, 0.02, 0.03) == pytest.approx(expected, rel=1e-12)


def test_scale_tiles_keep_every_grain_and_stack_without_overlap(tmp_path):
    scale = _bench("scale")
    from shearbox import geometry
    d = [0.002, 0.003, 0.004]
    grains = geometry.Atoms(type=[1, 1, 1], diameter=d, x=[0.002, 0.01, 0.017], y=[0.001, 0.0015, 0.002])
    geometry.write_data(tmp_path / "packed.data", grains,
                        {"xlo": 0, "xhi": 0.02, "ylo": 0, "yhi": 0.01, "zlo": -0.5, "zhi": 0.5},
                        {1: 26.5})
    tiled = scale.tiled_grains(tmp_path / "packed.data", 3, 0.02, 1e-5)
    assert len(tiled.diameter) == 27
    assert sorted(set(round(float(x), 9) for x in tiled.x)) == sorted(
        round(x + i * 0.02, 9) for i in range(3) for x in (0.002, 0.01, 0.017))
    # each tile's bottom sits a clearance above the highest top below (0.004 m)
    assert float(max(tiled.y)) == pytest.approx(0.002 + 2 * (0.004 + 1e-5))
    assert geometry.min_gap(tiled) > 0


def test_the_study_page_fits_no_envelope_to_a_law_without_steady_strength():
    """bench/maru2019_page.py's envelopes take what every φ takes (statistics.usable): one
    test in the critical state of a specimen that has no steady strength at another load
    gives no line (it drew φ = 31.5° through the distance law's one 400 kPa test)."""
    page = _bench("maru2019_page")
    rows = []
    for law, states in (("spring", ["critical_state"] * 2),
                        ("distance", ["no_steady_strength", "critical_state"])):
        for sigma, state in zip((200.0, 400.0), states):
            rows.append({"series": law, "law": law, "n_particles": 1500, "seed": 1,
                         "sigma_kpa": sigma, "strength_state": state, "complete": True,
                         "tau_cv_kpa": 0.36 * sigma if law == "spring" else 0.61 * sigma,
                         "tau_cv_se_kpa": 1.0, "tau_f_kpa": 0.36 * sigma})
    figure = page.envelope_figure(pd.DataFrame(rows), {"spring": "C0", "distance": "C1"})
    labels = [line.get_label() for line in figure.axes[0].get_lines()]
    assert any(label.startswith("spring: φ_cv = 19.8°") for label in labels), labels
    assert not any(label.startswith("distance: φ_cv") for label in labels), labels
    assert any(label.startswith("distance: no φ") for label in labels), labels


def test_the_size_series_is_compared_with_the_first_folder_by_welch():
    """The count series' difference of mean φ_cv and its Welch p, against a hand calculation:
    a = (19, 20, 21), b = (18, 19): difference -1.5, s² 1 and 0.5, so t = -1.5 / sqrt(1/3 +
    0.5/2) = -1.964 with Welch-Satterthwaite df = 0.583² / ((1/3)²/2 + 0.25²/1) = 2.88,
    two-sided p = 0.148 (0.144 at 3 df, 0.188 at 2). One specimen a side gives no test."""
    page = _bench("maru2019_page")
    phis = pd.DataFrame({"series": ["a"] * 3 + ["b"] * 2 + ["c"],
                         "admit": ["finished"] * 6,
                         "phi_cv_deg": [19.0, 20.0, 21.0, 18.0, 19.0, 25.0]})
    lines = page.size_differences(phis)
    assert len(lines) == 2
    assert lines[0].startswith("- b − a (finished): -1.50° (Welch p = 0.15;"), lines
    assert lines[1].startswith("- c − a (finished): too few specimens"), lines


def test_two_curves_track_each_other_until_they_part_by_a_tenth_of_sigma():
    """bench/engines_page.tracking_mm on hand-made curves: equal up to 2 mm, then 30 kPa
    apart at sigma = 200 kPa (more than 0.1 sigma = 20 kPa): they part at the first
    displacement past 2 mm; curves that never part track to the end of the shorter one."""
    engines_page = _bench("engines_page")
    disp = [i * 0.25 for i in range(41)]                      # 0 to 10 mm
    ref = pd.DataFrame({"disp_mm": disp, "tau_smooth_kpa": [60.0] * 41})
    parted = pd.DataFrame({"disp_mm": disp,
                           "tau_smooth_kpa": [60.0 if d <= 2.0 else 90.0 for d in disp]})
    assert engines_page.tracking_mm(parted, ref, 200.0) == pytest.approx(2.25)
    close = pd.DataFrame({"disp_mm": disp[:30], "tau_smooth_kpa": [75.0] * 30})   # 15 kPa
    assert engines_page.tracking_mm(close, ref, 200.0) == pytest.approx(disp[29])
