"""The rate check's page (shearbox.studies.pages.rate_check) on made-up lever tests whose
phi_cv per specimen and velocity is set by hand: the extrapolated phi(5) - phi(1) is the
least-squares slope with one intercept per specimen, computed here with numpy alone, and
the direct reading the paired t interval, computed here with scipy alone."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from shearbox.studies.pages import rate_check

VELOCITIES = {"v15": 15.0, "v5": 5.0, "v2p5": 2.5, "v1": 1.0}
SPECIMENS = ["n1500-s1", "n1500-s2", "n1500-s3", "n1500-s4"]
NOISE = {  # a fixed, made-up scatter per specimen and velocity (degrees)
    "n1500-s1": {15.0: 0.11, 5.0: -0.07, 2.5: 0.02, 1.0: 0.05},
    "n1500-s2": {15.0: -0.04, 5.0: 0.09, 2.5: -0.12, 1.0: -0.03},
    "n1500-s3": {15.0: 0.06, 5.0: 0.01, 2.5: 0.08, 1.0: -0.09},
    "n1500-s4": {15.0: -0.13, 5.0: -0.03, 2.5: 0.02, 1.0: 0.07},
}


def phi_of(specimen: str, velocity: float, slope: float, jump_at_1: float) -> float:
    offset = {"n1500-s1": 0.0, "n1500-s2": 0.8, "n1500-s3": -0.5, "n1500-s4": 1.3}[specimen]
    return (20.0 + offset + slope * velocity + NOISE[specimen][velocity]
            + (jump_at_1 if velocity == 1.0 else 0.0))


def settings(slope: float = -0.05, jump_at_1: float = 0.0, not_counted=()) -> dict:
    """Per setting, tests at 100 and 400 kPa whose tau_cv puts the fit through the origin
    exactly at phi_of (tau = sigma tan phi at both loads)."""
    found = {}
    for name, velocity in VELOCITIES.items():
        rows = []
        for specimen in SPECIMENS:
            phi = phi_of(specimen, velocity, slope, jump_at_1)
            for sigma in (100.0, 400.0):
                rows.append({"setting": name, "specimen": specimen, "sigma_kpa": sigma,
                             "law": "spring", "velocity_mm_s": velocity,
                             "tau_cv_kpa": sigma * math.tan(math.radians(phi)),
                             "counts": (name, specimen) not in not_counted})
        found[name] = ("base" if name == "v15" else "shear velocity", pd.DataFrame(rows))
    return found


def by_hand_extrapolation(slope: float, jump_at_1: float, level=0.95):
    """OLS phi ~ specimen + b V over 2.5, 5, 15 mm/s with numpy: b (5 - 1) and its interval."""
    rows = [(s, v, phi_of(s, v, slope, jump_at_1)) for s in SPECIMENS for v in (2.5, 5.0, 15.0)]
    x = np.array([[1.0 if s == t else 0.0 for t in SPECIMENS] + [v] for s, v, _ in rows])
    y = np.array([phi for *_, phi in rows])
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    residual = y - x @ beta
    dof = len(y) - x.shape[1]
    s2 = residual @ residual / dof
    se = math.sqrt(s2 * np.linalg.inv(x.T @ x)[-1, -1])
    t = stats.t.ppf(0.5 + level / 2, dof)
    return 4 * beta[-1], 4 * (beta[-1] - t * se), 4 * (beta[-1] + t * se)


def by_hand_direct(slope: float, jump_at_1: float, specimens=SPECIMENS, level=0.95):
    d = np.array([phi_of(s, 5.0, slope, jump_at_1) - phi_of(s, 1.0, slope, jump_at_1)
                  for s in specimens])
    half = stats.t.ppf(0.5 + level / 2, len(d) - 1) * d.std(ddof=1) / math.sqrt(len(d))
    return d.mean(), d.mean() - half, d.mean() + half


def test_an_extrapolation_on_the_line_is_borne_out_with_the_figures_computed_by_hand():
    table = rate_check.check_table(settings(slope=-0.1))
    row = table[(table["tests"] == "default rule") & (table["model"] == "linear in V")].iloc[0]
    dphi, low, high = by_hand_extrapolation(-0.1, 0.0)
    assert row["extrapolated_dphi_deg"] == pytest.approx(dphi, abs=1e-9)
    assert (row["extrapolated_low_deg"], row["extrapolated_high_deg"]) == pytest.approx((low, high), abs=1e-9)
    mean, dlow, dhigh = by_hand_direct(-0.1, 0.0)
    assert row["direct_dphi_deg"] == pytest.approx(mean, abs=1e-9)
    assert (row["direct_low_deg"], row["direct_high_deg"]) == pytest.approx((dlow, dhigh), abs=1e-9)
    assert (row["direct_low90_deg"], row["direct_high90_deg"]) == pytest.approx(
        by_hand_direct(-0.1, 0.0, level=0.90)[1:], abs=1e-9)
    differences = [phi_of(s, 5.0, -0.1, 0.0) - phi_of(s, 1.0, -0.1, 0.0) for s in SPECIMENS]
    assert row["direct_sd_deg"] == pytest.approx(np.std(differences, ddof=1), abs=1e-12)
    assert low <= mean <= high and row["outcome"] == "borne out"
    # phi(5) - phi(1) = -0.4 degree with about 0.1 of scatter: the interval excludes zero
    assert dhigh < 0 and row["direct_verdict"] == "resolved"
    assert row["fit_specimens"] == 4 and row["fit_phis"] == 12 and row["direct_n"] == 4
    assert row["all_velocities"] == "1 2.5 5 15"


def test_a_small_direct_difference_inside_the_margin_is_the_same():
    """-0.2 degree: its 95 % interval reaches zero, its 90 % interval lies inside +-0.5."""
    row = rate_check.check_table(settings(slope=-0.05)).iloc[0]
    _, low, high = by_hand_direct(-0.05, 0.0)
    _, low90, high90 = by_hand_direct(-0.05, 0.0, level=0.90)
    assert low < 0 < high and -0.5 < low90 and high90 < 0.5
    assert row["direct_verdict"] == "the same"


def test_a_jump_below_the_fitted_velocities_contradicts_the_extrapolation():
    """phi at 1 mm/s 1.5 degrees above the line: the direct reading leaves the narrow
    interval of the fit over 2.5 to 15 mm/s, which does not see 1 mm/s."""
    table = rate_check.check_table(settings(jump_at_1=1.5))
    row = table[(table["tests"] == "default rule") & (table["model"] == "linear in V")].iloc[0]
    _, low, high = by_hand_extrapolation(-0.05, 1.5)
    mean = by_hand_direct(-0.05, 1.5)[0]
    assert not low <= mean <= high
    assert row["outcome"] == "contradicted"
    assert row["extrapolated_dphi_deg"] == pytest.approx(by_hand_extrapolation(-0.05, 0.0)[0], abs=1e-9)


def test_the_default_rule_drops_a_specimen_whose_test_does_not_count():
    """A test that does not count takes its specimen out of that setting under the default
    rule only: the direct reading then pairs three specimens, the flagged-included one
    four."""
    table = rate_check.check_table(settings(not_counted={("v1", "n1500-s2")}))
    default = table[(table["tests"] == "default rule") & (table["model"] == "linear in V")].iloc[0]
    flagged = table[(table["tests"] == "flagged included") & (table["model"] == "linear in V")].iloc[0]
    assert default["direct_n"] == 3 and flagged["direct_n"] == 4
    kept = [s for s in SPECIMENS if s != "n1500-s2"]
    assert default["direct_dphi_deg"] == pytest.approx(by_hand_direct(-0.05, 0.0, kept)[0], abs=1e-9)


def test_no_slow_shear_yet_is_no_reading_and_says_what_is_missing():
    found = settings()
    del found["v1"]
    table = rate_check.check_table(found)
    assert set(table["outcome"]) == {"no reading"} and set(table["direct_n"]) == {0}
    notes = rate_check.partial_notes(found, {"v15": 4, "v1": 4})
    assert notes == ["v1 has 0 of its 4 specimens sheared at both loads"]
    text = rate_check.markdown(table, "python bench/rate_check.py X", notes)
    assert "**Partial**: v1 has 0 of its 4 specimens" in text


def by_hand_departure(slope: float, jump_at_1: float, level=0.95):
    """OLS phi ~ specimen + b V + c [V = 1] over every velocity with numpy: c and its
    interval."""
    rows = [(s, v, phi_of(s, v, slope, jump_at_1)) for s in SPECIMENS for v in VELOCITIES.values()]
    x = np.array([[1.0 if s == t else 0.0 for t in SPECIMENS] + [v, float(v == 1.0)]
                  for s, v, _ in rows])
    y = np.array([phi for *_, phi in rows])
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    residual = y - x @ beta
    dof = len(y) - x.shape[1]
    se = math.sqrt(residual @ residual / dof * np.linalg.inv(x.T @ x)[-1, -1])
    t = stats.t.ppf(0.5 + level / 2, dof)
    return beta[-1], beta[-1] - t * se, beta[-1] + t * se


def test_the_departure_at_1_mm_s_is_the_least_squares_level_computed_by_hand():
    table = rate_check.check_table(settings(slope=-0.1, jump_at_1=0.3))
    row = table[(table["tests"] == "default rule") & (table["model"] == "linear in V")].iloc[0]
    c, low, high = by_hand_departure(-0.1, 0.3)
    assert row["departure_deg"] == pytest.approx(c, abs=1e-9)
    assert (row["departure_low_deg"], row["departure_high_deg"]) == pytest.approx((low, high), abs=1e-9)
    assert (row["departure_low90_deg"], row["departure_high90_deg"]) == pytest.approx(
        by_hand_departure(-0.1, 0.3, level=0.90)[1:], abs=1e-9)
    # every specimen ran every velocity: c is the mean at 1 mm/s minus the line through
    # the other velocities' means
    means = {v: np.mean([phi_of(s, v, -0.1, 0.3) for s in SPECIMENS]) for v in VELOCITIES.values()}
    b, a = np.polyfit([2.5, 5.0, 15.0], [means[2.5], means[5.0], means[15.0]], 1)
    assert c == pytest.approx(means[1.0] - (a + b * 1.0), abs=1e-9)
    # a 0.3 degree jump against about 0.1 of scatter: resolved, the extrapolation contradicted
    assert low > 0 and row["departure_verdict"] == "resolved"


def test_no_jump_at_1_mm_s_is_the_same_within_the_margin_and_without_a_slow_shear_no_reading():
    row = rate_check.check_table(settings(slope=-0.1)).iloc[0]
    _, low90, high90 = by_hand_departure(-0.1, 0.0, level=0.90)
    assert -0.5 < low90 and high90 < 0.5 and row["departure_verdict"] == "the same"
    found = settings()
    del found["v1"]
    assert set(rate_check.check_table(found)["departure_verdict"]) == {"no reading"}


def test_the_figure_is_a_png(tmp_path):
    from matplotlib import image

    path = rate_check.figure(settings(), tmp_path / "check.png", settings(slope=0.0))
    assert image.imread(path).shape[:2] == (420, 640)


def test_the_slope_change_between_stiffnesses_is_the_least_squares_one_computed_by_hand(tmp_path):
    """Full stiffness at slope -0.05, the soft grains at -0.12 (each with the made-up
    scatter): d and its interval are those of phi ~ unit + b V + d V soft fitted with
    numpy over 2.5, 5 and 15 mm/s; 1 mm/s, sheared only on the soft grains, is left out,
    and so is the full stiffness's 15 mm/s on a specimen it alone has. The full stiffness
    comes from a levers' tests.csv, read back as the page reads it."""
    soft = settings(slope=-0.12)
    stiff = settings(slope=-0.05)
    del stiff["v1"]
    extra = stiff["v15"][1].assign(specimen="n1500-s9")
    rows = pd.concat([t for _, t in stiff.values()] + [extra], ignore_index=True)
    rows.to_csv(tmp_path / "tests.csv", index=False)
    full = rate_check.full_stiffness_settings(tmp_path / "tests.csv")
    table = rate_check.slope_change_table(soft, full)
    row = table[(table["tests"] == "default rule") & (table["model"] == "linear in V")].iloc[0]

    units, x, y = [], [], []
    for is_soft, slope in ((0.0, -0.05), (1.0, -0.12)):
        for s in SPECIMENS:
            for v in (2.5, 5.0, 15.0):
                units.append((s, is_soft))
                y.append(phi_of(s, v, slope, 0.0))
                x.append((v, v * is_soft))
    names = sorted(set(units))
    design = np.array([[1.0 if u == n else 0.0 for n in names] + list(gv) for u, gv in zip(units, x)])
    y = np.array(y)
    beta, *_ = np.linalg.lstsq(design, y, rcond=None)
    residual = y - design @ beta
    dof = len(y) - design.shape[1]
    se = math.sqrt(residual @ residual / dof * np.linalg.inv(design.T @ design)[-1, -1])
    t = stats.t.ppf(0.975, dof)
    assert row["slope_change"] == pytest.approx(beta[-1], abs=1e-9)
    assert (row["low"], row["high"]) == pytest.approx((beta[-1] - t * se, beta[-1] + t * se), abs=1e-9)
    assert row["slope"] == pytest.approx(beta[-2], abs=1e-9)
    assert row["specimens"] == 4 and row["phis"] == 24 and row["df"] == dof
    # the made-up change, -0.07 degree per mm/s, stands out of its scatter
    assert row["high"] < 0 and "| resolved |" in rate_check.slope_change_markdown(table)


def test_the_reproduction_names_a_test_whose_figures_differ_from_the_levers(tmp_path):
    """The 15 mm/s rows against the levers' k0p03 rows of a tests.csv: equal figures (an
    empty stop equal to an empty stop) are identical; one tau_cv changed in its last digit
    is named with its column."""
    found = settings()
    own = found["v15"][1].assign(tau_cv_valid=True, state="critical_state", stop_mm=math.nan,
                                 tau_cv_study_kpa=lambda t: t["tau_cv_kpa"], atom_steps=9.6e8,
                                 atom_steps_to_stop=9.6e8)
    found["v15"] = ("base", own)
    theirs = own.assign(setting="k0p03")
    theirs.loc[3, "tau_cv_kpa"] = theirs.loc[3, "tau_cv_kpa"] * (1 + 1e-15) + 1e-12
    theirs.to_csv(tmp_path / "tests.csv", index=False)
    table = rate_check.reproduction(found, tmp_path / "tests.csv")
    assert len(table) == 8 and table["identical"].sum() == 7
    odd = table[~table["identical"]].iloc[0]
    assert (odd["specimen"], odd["sigma_kpa"], odd["differs_in"]) == ("n1500-s2", 400.0, "tau_cv_kpa")
    assert "7 of 8 tests" in rate_check.reproduction_markdown(table)


def test_the_cost_line_recovers_a_fixed_cost_and_a_cost_per_atom_step():
    """Tests whose core seconds are 10 s + 50 ns per atom-step exactly, the atom-steps in
    proportion to 1 / V: the fit gives both back, and each velocity's mean its own."""
    found = {}
    for name, (lever, tests) in settings().items():
        steps = 1e9 * 15.0 / tests["velocity_mm_s"]
        found[name] = (lever, tests.assign(atom_steps=steps, core_s=10.0 + 50e-9 * steps))
    text = rate_check.cost_markdown(found)
    assert "core s = 10 + 50.0 ns x atom-steps" in text
    total = sum(float(t["core_s"].sum()) for _, t in found.values())
    assert f"in all {total:.0f} core s ({total / 3600:.2f} core-hours)" in text
    costs = rate_check.cost_table(found).set_index("setting")
    assert costs.loc["v1", "core_s_per_test"] == pytest.approx(10.0 + 50e-9 * 15e9)
    assert list(costs.index) == ["v15", "v5", "v2p5", "v1"]
