"""The interval of a window's mean and of its change (shearbox.reduction.window), against answers
known without the code: the exact variance of an AR(1) mean, a drift put in by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal, stats

import shearbox
from shearbox.reduction import strength, window


def ar1_windows(replicates: int, n: int, phi: float, rng: np.random.Generator) -> np.ndarray:
    """(replicates, n) stationary AR(1) series of unit innovations, mean 0."""
    burn = int(20 / (1 - phi)) + 100
    e = rng.normal(size=(replicates, n + burn))
    return signal.lfilter([1.0], [1.0, -phi], e, axis=1)[:, burn:]


def exact_variance_of_mean(n: int, phi: float) -> float:
    """Var(mean) of n stationary AR(1) samples, x_t = phi x_(t-1) + e_t, Var(e) = 1:
    (gamma_0 / n) [1 + 2 sum_(k<n) (1 - k/n) phi^k], gamma_0 = 1 / (1 - phi^2)."""
    k = np.arange(1, n)
    return (1 + 2 * np.sum((1 - k / n) * phi ** k)) / (1 - phi ** 2) / n


def expected_batch_variance(n: int, phi: float, batches: int) -> float:
    """E[SE^2] of the batch-means error on n stationary AR(1) samples: SE^2 = x' A x
    with A = G/(G-1) C B C / n^2 (C centres the samples, B sums them within a batch of
    nearly equal, contiguous batches), so E[SE^2] = trace(A Sigma), Sigma_ij =
    phi^|i-j| / (1 - phi^2)."""
    k = np.arange(n)
    sigma = phi ** np.abs(k[:, None] - k[None, :]) / (1 - phi ** 2)
    batch = np.minimum(k * batches // n, batches - 1)
    same = (batch[:, None] == batch[None, :]).astype(float)
    centre = np.eye(n) - 1.0 / n
    a = batches / (batches - 1) * centre @ same @ centre / n ** 2
    return float(np.trace(a @ sigma))


# a window of 1000 samples with n/tau_int = 20, tau_int = (1 + phi) / (1 - phi) = 50: the
# length and correlation of a typical critical-state window
N, PHI = 1000, 49 / 51


def test_the_95_percent_interval_covers_the_true_mean_of_an_ar1_window_at_its_level():
    rng = np.random.default_rng(11)
    x = ar1_windows(1500, N, PHI, rng)
    results = [shearbox.window_mean(r) for r in x]
    covered = np.mean([r.low <= 0.0 <= r.high for r in results])
    assert 0.93 <= covered <= 0.97, covered
    # the coverage comes from an error that is nearly right on average: the squared
    # error's mean over the windows against its analytic expectation (a quadratic form
    # in the AR(1) covariance), which lies 8 % below the exact variance of the mean
    # (the batches' sums are correlated across their borders; the t quantile of
    # BATCHES - 1 degrees of freedom makes up for it)
    exact = exact_variance_of_mean(N, PHI)
    expected = expected_batch_variance(N, PHI, window.BATCHES)
    assert 0.85 * exact < expected < exact
    assert np.mean([r.standard_error ** 2 for r in results]) == pytest.approx(expected, rel=0.08)
    # and the same test fails an interval that ignores the correlation (s / sqrt(n))
    naive = stats.norm.ppf(0.975) * x.std(axis=1, ddof=1) / math.sqrt(N)
    assert np.mean(np.abs(x.mean(axis=1)) <= naive) < 0.5


def test_the_batch_means_error_is_the_cluster_robust_error_of_statsmodels():
    import statsmodels.api as sm

    x = ar1_windows(1, 203, 0.8, np.random.default_rng(2))[0] + 5.0
    found = shearbox.window_mean(x, confidence=0.90)
    groups = np.repeat(np.arange(window.BATCHES), np.diff(np.append(
        (np.arange(window.BATCHES) * len(x)) // window.BATCHES, len(x))))
    fit = sm.OLS(x, np.ones_like(x)).fit(cov_type="cluster", cov_kwds={"groups": groups},
                                         use_t=True)
    low, high = fit.conf_int(alpha=0.10)[0]
    assert found.mean == pytest.approx(fit.params[0])
    assert found.standard_error == pytest.approx(fit.bse[0], rel=1e-9)
    assert (found.low, found.high) == pytest.approx((low, high), rel=1e-9)


def test_window_mean_at_the_top_level():
    rng = np.random.default_rng(4)
    x = 50.0 + ar1_windows(1, N, PHI, rng)[0]
    found = shearbox.window_mean(x)
    assert "window_mean" in shearbox.__all__
    assert found.low < found.mean < found.high
    assert found.mean == pytest.approx(x.mean())
    assert found.confidence == 0.95 and found.n == N
    assert found.n_effective == pytest.approx(np.var(x, ddof=1) / found.standard_error ** 2)
    assert found.valid == (found.n_effective >= window.VALID_N_EFFECTIVE)
    # a higher confidence gives a wider interval around the same mean
    wider = shearbox.window_mean(x, confidence=0.99)
    assert wider.high - wider.low > found.high - found.low and wider.mean == found.mean
    # NaN samples are dropped; a list is as good as an array
    with_gaps = shearbox.window_mean(list(x[:500]) + [math.nan] + list(x[500:]))
    assert with_gaps.mean == pytest.approx(found.mean) and with_gaps.n == N
    with pytest.raises(ValueError):
        shearbox.window_mean(x, confidence=95)


def test_a_window_too_short_or_without_scatter_has_no_interval_and_is_not_valid():
    for samples in ([1.0, 2.0, 3.0], np.full(100, 7.0), []):
        found = shearbox.window_mean(samples)
        assert math.isnan(found.low) and math.isnan(found.high) and not found.valid
    assert shearbox.window_mean(np.full(100, 7.0)).mean == 7.0


def test_a_white_noise_window_has_about_n_effective_samples():
    x = np.random.default_rng(8).normal(size=(400, 800))
    n_eff = np.array([shearbox.window_mean(r).n_effective for r in x])
    # 1 / n_eff = SE^2 / s^2 is unbiased; n_eff itself, SE^2 having BATCHES - 1 degrees
    # of freedom, is not
    assert np.mean(1 / n_eff) == pytest.approx(1 / 800, rel=0.1)


# --------------------------------------------------------------------------- the trend


def drifting_windows(replicates: int, drift: float, sd: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """(x, y): windows of mean 1 over x in [0, 1] with a linear change ``drift`` across
    them and AR(1) noise of SD ``sd`` (n/tau_int = 20)."""
    x = np.linspace(0.0, 1.0, N)
    noise = ar1_windows(replicates, N, PHI, rng) * math.sqrt(1 - PHI ** 2)
    return x, 1.0 + drift * (x - 0.5) + sd * noise


def passes(x, y, tolerance=0.05, confidence=0.90) -> np.ndarray:
    return np.array([window.window_change(x, r, confidence).within(tolerance) for r in y])


def test_the_trend_criterion_rejects_a_drift_beyond_its_tolerance():
    """A 6 % change across the window, beyond the 5 % tolerance: the 90 % interval lies
    inside +-5 % in at most about 5 % of windows (a one-sided 95 % test); the rule it
    replaces (|change| within max(5 %, 2 SE)) passed most of them."""
    rng = np.random.default_rng(21)
    x, y = drifting_windows(600, 0.06, 0.03, rng)
    assert passes(x, y).mean() <= 0.07
    before = []
    for r in y:
        change = window.window_change(x, r, 0.90)
        before.append(abs(change.change) <= max(0.05, 2 * change.standard_error))
    assert np.mean(before) > 0.3
    # a clear 15 % drift on quiet noise is beyond the tolerance for the stop rule too
    d = np.arange(0, 8.0001, 0.01)
    tau = 40.0 * np.minimum(d / 0.5, 1.0) * (1 + 0.15 * (d - 6.0) / 4.0 * (d >= 4.0))
    tau += np.random.default_rng(3).normal(0, 0.2, len(d))
    frame = _curve(d, tau)
    check = strength.check_stop(frame, _RULE)
    assert not check.met
    assert strength.trend_verdict(check.state, _RULE) == strength.BEYOND
    assert "beyond the tolerance" in check.reason()


def test_the_trend_criterion_passes_a_flat_quiet_window():
    rng = np.random.default_rng(22)
    x, y = drifting_windows(300, 0.0, 0.01, rng)
    assert passes(x, y).mean() > 0.95


def test_the_interval_of_the_change_covers_the_true_drift_at_its_level():
    rng = np.random.default_rng(23)
    x, y = drifting_windows(1000, 0.05, 0.12, rng)
    inside = [(c.low <= 0.05 <= c.high) for c in (window.window_change(x, r, 0.90) for r in y)]
    assert 0.86 <= np.mean(inside) <= 0.94


_RULE = strength.StopRule(min_distance_m=4e-3, post_peak_m=2e-3, window_fraction=0.5,
                          window_m=2e-3, tau_trend=0.05, tau_se_fraction=0.03,
                          height_trend_d50=0.1, d50_m=3e-3)


def _curve(d, tau):
    import pandas as pd

    zero = np.zeros_like(d)
    return pd.DataFrame({"disp_mm": d, "tau_kpa": tau, "tau_smooth_kpa": tau,
                         "dh_mm": zero, "dh_smooth_mm": zero})


def test_the_critical_state_carries_the_interval_of_its_mean():
    d = np.arange(0, 8.0001, 0.01)
    tau = 40.0 * np.minimum(d / 0.5, 1.0) + np.random.default_rng(6).normal(0, 1.0, len(d))
    state = strength.critical_state(_curve(d, tau), _RULE)
    assert state.tau_low_kpa < state.tau_kpa < state.tau_high_kpa
    assert state.valid
    expected = shearbox.window_mean(tau[d >= state.start_mm])
    assert (state.tau_low_kpa, state.tau_high_kpa) == pytest.approx((expected.low, expected.high))
