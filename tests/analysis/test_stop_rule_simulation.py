"""The stop rule simulation's screen of the trend criterion
(shearbox.studies.pages.stop_rule_simulation), on white-noise plateaux, against the pass rate
computed without the code: for white noise the four batch means are independent normals, so
the change c of the line through them is normal and its squared standard error is that
normal's variance times chi2(2)/2, independent of c; the window passes when
|c| + t(2, 0.95) SE lies within the tolerance."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, stats

from shearbox.reduction import strength
from shearbox.model.case import ShearTable
from shearbox.studies.pages import stop_rule_simulation

REPLICATES = 4000
SAMPLES = 4001                # 0-4 mm at 1 um; the window is its last half, 2001 samples
NOISE = 0.15                  # SD over the mean: the pass rate lands near one half
TOLERANCE = 0.05


def analytic_pass_rate(x: np.ndarray, noise: float, change: float) -> float:
    """P(|c| + q s <= tolerance): c ~ N(change, sd^2) with sd the exact standard deviation
    of the line's change through the four batch means of white noise, s^2 = sd^2 V / 2,
    V ~ chi2(2) (exact for equal batches; here 500, 500, 500 and 501 samples)."""
    n = len(x)
    starts = (np.arange(4) * n) // 4
    counts = np.diff(np.append(starts, n))
    xb = np.add.reduceat(x, starts) / counts
    weights = (xb - xb.mean()) / np.sum((xb - xb.mean()) ** 2) * (x.max() - x.min())
    sd = math.sqrt(float(np.sum(weights ** 2 * noise ** 2 / counts)))
    q = stats.t.ppf(0.95, 2)

    def inside(v):
        room = TOLERANCE - q * sd * math.sqrt(v / 2)
        return ((stats.norm.cdf((room - change) / sd) - stats.norm.cdf((-room - change) / sd))
                * stats.chi2.pdf(v, 2))

    return integrate.quad(inside, 0, 2 * (TOLERANCE / (q * sd)) ** 2)[0]


@pytest.mark.parametrize("change", [0.0, TOLERANCE])
def test_the_simulated_trend_pass_rate_on_white_noise_is_the_analytic_one(change):
    script = stop_rule_simulation
    rng = np.random.default_rng(7)
    disp_m = np.arange(SAMPLES) * 1e-6
    disp_mm = disp_m * 1e3
    # a change of ``change`` across the window (its last 2 mm), the window's mean 1
    tau = 1.0 + change * (disp_mm - 3.0) / 2.0 + NOISE * rng.normal(size=(REPLICATES, SAMPLES))
    flat = np.ones_like(tau)        # a smoothed tau that sets no new maximum
    lo = np.searchsorted(disp_m, disp_m - 1.25e-4, side="left")
    hi = np.searchsorted(disp_m, disp_m + 1.25e-4, side="right")
    series = script.Series(disp_m, disp_mm, tau, np.zeros_like(tau), flat, lo, hi, 2.5e-4, 1.0)
    # every criterion but the trend's out of the way
    rule = dataclasses.replace(strength.StopRule.from_shear_table(ShearTable(), 0.003),
                               min_distance_m=0.0, post_peak_m=0.001, window_m=0.001,
                               tau_trend=TOLERANCE, tau_se_fraction=1.0, height_trend_d50=1e3)
    look = script.look_stats(series, 4.0, rule)
    passed = int(script.screen(look, rule).sum())
    reached = float(disp_mm[look.end - 1])
    window = disp_mm[disp_mm >= reached - rule.window_mm(reached)]
    assert len(window) in (2000, 2001)
    expected = analytic_pass_rate(window, NOISE, change)
    ci = stats.binomtest(passed, REPLICATES).proportion_ci(0.99, method="exact")
    assert ci.low <= expected <= ci.high, (passed / REPLICATES, expected)
    # and the screen is check_stop's verdict on these windows
    for r in range(5):
        check = strength.check_stop(script.curve(series, r, look.end), rule)
        assert check.met == bool(script.screen(look, rule)[r])
