"""The strength rules (shearbox.reduction.strength) on series with known answers: the error of a
correlated mean against the exact AR(1) value, trends, the stop rule, no steady strength."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from shearbox.reduction import analysis, strength

RULE = strength.StopRule(min_distance_m=4e-3, post_peak_m=2e-3, window_fraction=0.5,
                         window_m=2e-3, tau_trend=0.05, tau_se_fraction=0.03,
                         height_trend_d50=0.1, d50_m=3e-3)


def ar1(n: int, rho: float, rng: np.random.Generator) -> np.ndarray:
    """x_k = rho x_(k-1) + e_k, e ~ N(0, 1), started in its stationary law."""
    x = np.empty(n)
    x[0] = rng.normal(0, 1 / math.sqrt(1 - rho ** 2))
    noise = rng.normal(0, 1, n)
    for k in range(1, n):
        x[k] = rho * x[k - 1] + noise[k]
    return x


def exact_sd_of_mean(n: int, rho: float) -> float:
    """The exact standard deviation of the mean of n stationary AR(1) samples:
    Var = (s2/n) [1 + 2 sum_k (1 - k/n) rho^k], s2 = 1/(1 - rho^2)."""
    k = np.arange(1, n)
    factor = 1 + 2 * np.sum((1 - k / n) * rho ** k)
    return math.sqrt(factor / (1 - rho ** 2) / n)


@pytest.mark.parametrize("rho", [0.0, 0.8, 0.95])
def test_standard_error_of_a_correlated_mean_matches_the_exact_ar1_value(rho):
    # the batch-means variance is unbiased but scattered (3 degrees of freedom): compare
    # its mean over many windows with the exact variance of the mean
    rng = np.random.default_rng(7)
    n = 2000
    variances = [strength.mean_with_error(ar1(n, rho, rng)).standard_error ** 2
                 for _ in range(400)]
    exact = exact_sd_of_mean(n, rho)
    assert math.sqrt(np.mean(variances)) == pytest.approx(exact, rel=0.12)
    if rho >= 0.8:   # the naive s / sqrt(n) is several times too small
        naive = math.sqrt(1 / (1 - rho ** 2) / n)
        assert exact > 2.9 * naive


def test_interval_of_the_change_of_pure_correlated_noise_covers_zero_at_its_level():
    rng = np.random.default_rng(3)
    x = np.linspace(0, 3, 1500)
    inside = 0
    for _ in range(400):
        change = strength.trend(x, ar1(len(x), 0.9, rng), confidence=0.95)
        inside += change.low <= 0 <= change.high
    assert inside / 400 == pytest.approx(0.95, abs=0.035)


def test_trend_recovers_a_known_slope():
    x = np.linspace(0, 4, 401)
    change = strength.trend(x, 10 + 0.5 * x + np.random.default_rng(1).normal(0, 0.01, len(x)))
    assert change.change == pytest.approx(2.0, rel=1e-2) and change.standard_error < 0.01
    assert change.low < 2.0 < change.high


def curve_of(d_mm, tau_kpa, dh_mm=None):
    """A shear_curve-shaped frame (no smoothing needed for these clean curves)."""
    d = np.asarray(d_mm, float)
    tau = np.asarray(tau_kpa, float)
    dh = np.zeros_like(d) if dh_mm is None else np.asarray(dh_mm, float)
    return pd.DataFrame({"disp_mm": d, "tau_kpa": tau, "tau_smooth_kpa": tau,
                         "dh_mm": dh, "dh_smooth_mm": dh})


def plateau_with_noise(end_mm, rng, level=50.0, rise_mm=1.0):
    d = np.arange(0, end_mm + 1e-9, 0.01)
    tau = level * np.minimum(d / rise_mm, 1.0) + rng.normal(0, 0.5, len(d))
    frame = pd.DataFrame({"disp_m": d / 1e3, "tau_pa": tau * 1e3, "plate_y_m": 0.1 + 0 * d})
    return analysis.shear_curve(frame)


def test_stop_rule_waits_for_min_distance_and_until_the_peak_is_passed():
    rng = np.random.default_rng(0)
    assert not strength.check_stop(plateau_with_noise(3.5, rng), RULE).met   # < 4 mm
    found = strength.check_stop(plateau_with_noise(6.0, rng), RULE)
    assert found.met, found.reason()
    # still rising at the end: the peak is not passed
    d = np.arange(0, 6.0001, 0.01)
    rising = strength.check_stop(curve_of(d, 10 + 5 * d), RULE)
    assert not rising.met and "new maximum" in rising.reason()


def test_a_trend_in_the_plate_height_keeps_the_test_going():
    d = np.arange(0, 8.0001, 0.01)
    tau = np.full_like(d, 40.0)
    tau[:50] = np.linspace(0, 40, 50)
    sinking = -0.2 * d               # 0.8 mm over the 4 mm window: limit 0.3 mm
    found = strength.check_stop(curve_of(d, tau, sinking), RULE)
    assert not found.met and "plate height changes" in found.reason()


def test_a_sinking_plate_or_a_strength_at_zero_is_no_steady_strength():
    d = np.arange(0, 8.0001, 0.01)
    tau = np.full_like(d, 40.0)
    sinking = strength.strength(curve_of(d, tau, -0.5 * d), RULE)   # 2 mm over 4 mm
    assert sinking.state == strength.NO_STEADY_STRENGTH and "keeps sinking" in sinking.reason
    assert math.isnan(sinking.tau_f_kpa)
    rng = np.random.default_rng(5)
    around_zero = strength.strength(curve_of(d, rng.normal(0, 3, len(d))), RULE)
    assert around_zero.state == strength.NO_STEADY_STRENGTH
    assert "positive plateau" in around_zero.reason
    # a slightly contracting, finished specimen is only unfinished, not without strength
    slight = strength.strength(curve_of(d, tau, -0.1 * d), RULE)   # 0.4 mm over the window
    assert slight.state == strength.UNFINISHED and slight.tau_f_kpa == pytest.approx(40.0)


def test_a_window_that_misses_only_the_precision_target_is_the_critical_state():
    """At the hard limit, a window with no peak ahead and no trend in tau or height whose
    mean is only less precise than tau_se_fraction asks is the critical state (admitted
    with its standard error); a window that also trends stays unfinished."""
    d = np.arange(0, 8.0001, 0.01)
    # slow noise of SD 4 kPa; a seed whose window shows no trend beyond the tolerance and
    # whose standard error lies between the target and twice it (checked below)
    rng = np.random.default_rng(7)
    noise = 4.0 * ar1(len(d), 0.99, rng) * math.sqrt(1 - 0.99 ** 2)
    tau = 50.0 * np.minimum(d / 1.0, 1.0) + noise
    flat = curve_of(d, tau)
    check = strength.check_stop(flat, RULE)
    # the premise: here only the precision is missing (SE above 3 % of the mean)
    assert check.missing == [check.imprecise], check.missing
    assert 0.03 * check.state.tau_kpa < check.state.tau_se_kpa < 0.06 * check.state.tau_kpa
    found = strength.strength(flat, RULE)
    assert found.state == strength.CRITICAL_STATE
    assert "less precise" in found.reason and "not yet precise to 3%" in found.reason
    assert found.tau_f_kpa == pytest.approx(check.state.tau_kpa) or found.distinct_peak
    # the same noise on a rising plateau (5 kPa/mm, 20 kPa across the window): a trend
    # shown beyond the tolerance as well, so unfinished
    rising = strength.strength(curve_of(d, tau + 5.0 * d), RULE)
    assert rising.state == strength.UNFINISHED
    assert "beyond the tolerance" in rising.reason
    # a tighter target, so that the same window misses it by more than twice: unfinished
    se_share = check.state.tau_se_kpa / check.state.tau_kpa
    tight = dataclasses.replace(RULE, tau_se_fraction=0.45 * se_share)
    too_noisy = strength.strength(flat, tight)
    assert strength.check_stop(flat, tight).only_precision_missing
    assert too_noisy.state == strength.UNFINISHED


def test_a_tau_that_falls_to_nothing_has_no_steady_strength_and_one_that_softens_is_unfinished():
    """'tau keeps falling' means falling to nothing: a window whose fitted tau ends near
    zero has no steady strength; one that falls by as much but ends well above zero (a
    softening specimen) is unfinished."""
    d = np.arange(0, 8.0001, 0.01)
    window = d >= 4.0
    collapse = np.where(window, 60.0 - 15.0 * (d - 4.0), 60.0)      # 60 -> 0 over 4 mm
    collapse[:50] = np.linspace(0, 60, 50)
    found = strength.strength(curve_of(d, collapse), RULE)
    # its mean (30 kPa) is a positive plateau's; the fall to nothing is what decides
    assert found.state == strength.NO_STEADY_STRENGTH
    assert "keeps falling" in found.reason and "positive plateau" not in found.reason
    softening = np.where(window, 130.0 - 10.0 * (d - 4.0), 130.0)   # 130 -> 90 over 4 mm
    softening[:50] = np.linspace(0, 130, 50)
    found = strength.strength(curve_of(d, softening), RULE)
    assert found.state == strength.UNFINISHED, found.reason
    assert "changes by" in found.reason
