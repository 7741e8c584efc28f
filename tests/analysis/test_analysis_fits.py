"""Eq. (10) fits on Mohr-Coulomb points with known phi and c."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from shearbox.reduction import analysis, statistics

SIGMA = np.array([100.0, 200.0, 300.0, 400.0])


def test_exact_points_are_recovered_by_both_fits():
    phi, c = 24.0, 12.0
    tau = c + SIGMA * math.tan(math.radians(phi))
    free = statistics.fit_free_intercept(SIGMA, tau)
    assert free.phi_deg == pytest.approx(phi, abs=1e-10)
    assert free.intercept == pytest.approx(c, abs=1e-9)
    assert free.phi_se_deg == pytest.approx(0, abs=1e-9)
    through = statistics.fit_through_origin(SIGMA, SIGMA * math.tan(math.radians(phi)))
    assert through.phi_deg == pytest.approx(phi, abs=1e-10)
    assert through.intercept == 0


def test_paper_table3_origin_fit_gives_the_summary_values():
    # shared/paper/SUMMARY.md: through the origin, Table 3 gives 16.9 (spring), 16.4 (distance)
    spring = statistics.fit_through_origin(SIGMA, [46.2, 66.2, 90.0, 116.0])
    distance = statistics.fit_through_origin(SIGMA, [47.0, 66.4, 79.4, 115.9])
    assert round(spring.phi_deg, 1) == 16.9
    assert round(distance.phi_deg, 1) == 16.4


def test_free_fit_standard_errors_match_scipy_linregress():
    rng = np.random.default_rng(7)
    tau = 10 + SIGMA * 0.45 + rng.normal(0, 4, 4)
    fit = statistics.fit_free_intercept(SIGMA, tau)
    reference = stats.linregress(SIGMA, tau)
    assert fit.slope == pytest.approx(reference.slope)
    assert fit.slope_se == pytest.approx(reference.stderr)
    assert fit.intercept == pytest.approx(reference.intercept)
    assert fit.intercept_se == pytest.approx(reference.intercept_stderr)
    assert fit.phi_se_deg == pytest.approx(
        math.degrees(reference.stderr / (1 + reference.slope ** 2)))


def test_origin_fit_standard_error_matches_the_matrix_formula():
    rng = np.random.default_rng(8)
    tau = SIGMA * 0.45 + rng.normal(0, 4, 4)
    fit = statistics.fit_through_origin(SIGMA, tau)
    design = SIGMA[:, None]
    coef, residual_ss, *_ = np.linalg.lstsq(design, tau, rcond=None)
    covariance = residual_ss[0] / (len(SIGMA) - 1) * np.linalg.inv(design.T @ design)
    assert fit.slope == pytest.approx(coef[0])
    assert fit.slope_se == pytest.approx(math.sqrt(covariance[0, 0]))


def test_phi_standard_error_matches_the_spread_over_many_noisy_repeats():
    rng = np.random.default_rng(9)
    phi_true, c_true, noise = 25.0, 8.0, 3.0
    slope = math.tan(math.radians(phi_true))
    sigma = np.repeat(SIGMA, 3)
    free_phis, free_ses, origin_phis = [], [], []
    for _ in range(4000):
        tau = c_true + slope * sigma + rng.normal(0, noise, len(sigma))
        free = statistics.fit_free_intercept(sigma, tau)
        free_phis.append(free.phi_deg)
        free_ses.append(free.phi_se_deg)
        origin_phis.append(statistics.fit_through_origin(sigma, tau - c_true).phi_deg)
    dx = sigma - sigma.mean()
    se_true = math.degrees(noise / math.sqrt(dx @ dx) / (1 + slope ** 2))
    assert np.mean(free_phis) == pytest.approx(phi_true, abs=0.05)
    assert np.std(free_phis) == pytest.approx(se_true, rel=0.05)
    assert math.sqrt(np.mean(np.square(free_ses))) == pytest.approx(se_true, rel=0.05)
    se_origin = math.degrees(noise / math.sqrt(sigma @ sigma) / (1 + slope ** 2))
    assert np.std(origin_phis) == pytest.approx(se_origin, rel=0.05)


def test_too_few_points_give_nan_errors_not_a_crash():
    one = statistics.fit_through_origin([100.0], [50.0])
    assert one.phi_deg == pytest.approx(math.degrees(math.atan(0.5)))
    assert math.isnan(one.phi_se_deg)
    two = statistics.fit_free_intercept([100.0, 200.0], [50.0, 90.0])
    assert two.slope == pytest.approx(0.4)
    assert math.isnan(two.slope_se)
    assert math.isnan(statistics.fit_free_intercept([100.0, 100.0], [1.0, 2.0]).slope)
    assert math.isnan(statistics.fit_through_origin([], []).slope)


def test_seed_interval_is_a_t_interval():
    phis = [22.0, 23.5, 24.1, 22.9]
    mean, sd, low, high = analysis.seed_interval(phis, 0.95)
    reference = stats.t.interval(0.95, len(phis) - 1, loc=np.mean(phis),
                                 scale=stats.sem(phis))
    assert (low, high) == pytest.approx(reference)
    assert sd == pytest.approx(np.std(phis, ddof=1))
    single = analysis.seed_interval([22.0])
    assert single[0] == 22.0 and math.isnan(single[2])


def results_frame(phi_deg=20.0, c_kpa=0.0, seeds=(1, 2, 3), incomplete=()):
    rng = np.random.default_rng(1)
    rows = []
    for seed in seeds:
        for sigma in SIGMA:
            tau = c_kpa + sigma * math.tan(math.radians(phi_deg)) + rng.normal(0, 1)
            complete = (seed, sigma) not in incomplete
            rows.append({"law": "spring", "n_particles": 1500, "seed": seed, "sigma_kpa": sigma,
                         "tau_f_kpa": tau if complete else 0.3 * tau,
                         "tau_cv_kpa": 0.8 * tau if complete else 0.3 * tau,
                         "strength_state": "critical_state" if complete else "incomplete",
                         "complete": complete})
    return pd.DataFrame(rows)


def test_friction_angles_pool_seeds_and_exclude_incomplete_tests():
    results = results_frame(incomplete={(2, 300.0)})
    phi = analysis.friction_angles(results)
    row = phi.iloc[0]
    assert row["n_tests"] == 11 and row["n_incomplete_excluded"] == 1
    assert "1 incomplete test(s) excluded" in row["note"]
    assert row["phi_origin_deg"] == pytest.approx(20.0, abs=0.3)
    assert row["phi_free_deg"] == pytest.approx(20.0, abs=0.5)
    # the one per-specimen rule (shearbox.reduction.statistics.specimen_phis): seed 2,
    # without a usable test at 300 kPa, is kept out of the seed interval (it used to enter
    # with a fit over its other three loads)
    assert row["n_seeds"] == 2
    assert "1 specimen(s) without a usable test at every load" in row["note"]
    assert row["phi_seed_ci_low_deg"] < row["phi_origin_deg"] < row["phi_seed_ci_high_deg"]
    included = analysis.friction_angles(results, analysis.Settings(include_incomplete=True))
    assert included.iloc[0]["n_seeds"] == 3
    assert included.iloc[0]["n_tests"] == 12
    assert included.iloc[0]["n_incomplete_excluded"] == 0
    assert included.iloc[0]["phi_origin_deg"] < row["phi_origin_deg"]


def test_free_fit_finds_the_cohesion():
    phi = analysis.friction_angles(results_frame(phi_deg=18.0, c_kpa=20.0)).iloc[0]
    assert phi["c_free_kpa"] == pytest.approx(20.0, abs=2.0)
    assert phi["phi_free_deg"] == pytest.approx(18.0, abs=0.5)
    assert phi["phi_origin_deg"] > phi["phi_free_deg"]      # c forced to 0 tilts the line
    assert phi["c_free_se_kpa"] > 0


def test_phi_cv_comes_from_the_critical_state_and_no_steady_strength_is_kept_out():
    results = results_frame()
    # a fourth seed whose tests have no steady strength: never in a fit, even on request
    for sigma in SIGMA:
        results.loc[len(results)] = {"law": "spring", "n_particles": 1500, "seed": 4,
                                     "sigma_kpa": sigma, "tau_f_kpa": math.nan,
                                     "tau_cv_kpa": -5.0, "strength_state": "no_steady_strength",
                                     "complete": True}
    for settings in (analysis.Settings(), analysis.Settings(include_incomplete=True)):
        row = analysis.friction_angles(results, settings).iloc[0]
        assert row["n_tests"] == 12 and row["n_no_steady_strength"] == 4 and row["n_seeds"] == 3
        assert "4 test(s) without steady strength kept out" in row["note"]
        # tau_cv = 0.8 tau_f in results_frame: phi_cv = atan(0.8 tan 20 deg) = 16.24 deg
        assert row["phi_cv_deg"] == pytest.approx(math.degrees(math.atan(0.8 * math.tan(math.radians(20)))), abs=0.3)
        assert row["phi_cv_seed_ci_low_deg"] < row["phi_cv_deg"] < row["phi_cv_seed_ci_high_deg"]


def test_a_law_without_any_steady_strength_gets_no_phi():
    results = results_frame(seeds=(1,))
    results["strength_state"] = "no_steady_strength"
    results["tau_f_kpa"] = math.nan
    row = analysis.friction_angles(results).iloc[0]
    assert row["n_tests"] == 0 and math.isnan(row["phi_origin_deg"]) and math.isnan(row["phi_cv_deg"])
    assert "no test with a steady strength: no phi" in row["note"]


def test_unfinished_tests_are_excluded_unless_asked():
    results = results_frame(seeds=(1,))
    results.loc[0, "strength_state"] = "unfinished"
    row = analysis.friction_angles(results).iloc[0]
    assert row["n_tests"] == 3 and row["n_unfinished_excluded"] == 1
    asked = analysis.friction_angles(results, analysis.Settings(include_incomplete=True)).iloc[0]
    assert asked["n_tests"] == 4 and asked["n_unfinished_excluded"] == 0
