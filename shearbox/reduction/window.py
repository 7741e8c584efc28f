"""The mean of a critical-state window, and its change, with intervals that mean their level.

A window holds a few hundred strongly autocorrelated samples (n/tau_int of about 10-30),
too few for an autocorrelation time to be estimated without bias: such estimates see
the short correlations and miss the long ones, so their intervals are too narrow. The
estimator here is the one that kept its nominal coverage on such series
(docs/analysis.md, "The standard error of tau_cv: estimators by measured coverage";
shearbox/reduction/calibration.py measures it): **batch means** -- the window cut into
``BATCHES`` (3) contiguous batches, the variance of the mean from the scatter of the
batch sums, and Student's t with ``BATCHES - 1`` degrees of freedom. It is the cluster-robust
(CRV1) covariance with the batches as clusters (Bester, Conley & Hansen 2011), the same
number statsmodels' ``OLS(...).fit(cov_type="cluster", use_t=True)`` gives (tested):
computed here with numpy so that one call handles a whole stack of series, which the
coverage study needs. The change of the least-squares line across the window is the
slope of a line through ``TREND_BATCHES`` (4) batch means, with Student's t of
``TREND_BATCHES - 2`` degrees of freedom.

Only numpy and scipy are imported: ``import shearbox`` stays light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: contiguous batches of a window for its mean: few, so that each batch is long against
#: the correlation time of a short window; 3 is the only count tried whose 95 % interval
#: covered in at least 90 % of windows at every n/tau_int from 8 (docs/analysis.md)
BATCHES = 3
#: batches for the change across a window: a line through them needs two degrees of
#: freedom more than the mean, and 4 kept the interval of the change nearest its level
TREND_BATCHES = 4
#: the least n/tau_int from which the interval of the mean kept at least 90 % coverage
#: on every synthetic model of the study (docs/analysis.md): a window whose estimated
#: n_eff is below it is flagged imprecise, its interval is not to be trusted
VALID_N_EFFECTIVE = 8.0
#: a window needs at least this many samples in each batch
MIN_BATCH_SAMPLES = 2


@dataclass(frozen=True)
class WindowMean:
    """The mean of a window with its interval at ``confidence``.

    ``n_effective`` is s^2 / standard_error^2: the number of independent samples that
    would give the same standard error. ``valid`` says that it is at or above
    ``VALID_N_EFFECTIVE``, where the interval's coverage was measured to hold; a window
    below it (or one too short or without scatter, whose numbers are NaN) is imprecise."""

    mean: float
    low: float
    high: float
    standard_error: float
    n_effective: float
    n: int
    confidence: float
    batches: int
    valid: bool


@dataclass(frozen=True)
class WindowChange:
    """The change of the least-squares line across a window, with its interval at
    ``confidence``; ``within(tolerance)`` says whether the whole interval lies in
    [-tolerance, +tolerance]."""

    change: float
    low: float
    high: float
    standard_error: float
    n: int
    confidence: float
    batches: int

    def within(self, tolerance: float) -> bool:
        return bool(-tolerance <= self.low and self.high <= tolerance)


def _batch_index(n: int, batches: int) -> np.ndarray:
    """The first sample of each of ``batches`` contiguous, nearly equal batches of n."""
    return (np.arange(batches) * n) // batches


def _quantile(confidence: float, batches: int) -> float:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(stats.t.ppf(0.5 + confidence / 2, batches - 1))


def batch_means(samples: np.ndarray, batches: int = BATCHES, confidence: float = 0.95
                ) -> tuple[np.ndarray, np.ndarray, float]:
    """(mean, standard error, t quantile) of each row of ``samples`` (shape (..., n)):
    the cluster-robust (CRV1) error with ``batches`` contiguous batches as clusters,
    sqrt(G/(G-1) sum_g (sum_(t in g) (x_t - mean))^2) / n, and Student's t quantile for
    a two-sided ``confidence`` with G - 1 degrees of freedom."""
    x = np.asarray(samples, float)
    n = x.shape[-1]
    mean = x.mean(axis=-1)
    residual = x - mean[..., None]
    sums = np.add.reduceat(residual, _batch_index(n, batches), axis=-1)
    variance = batches / (batches - 1) * np.sum(sums ** 2, axis=-1) / n ** 2
    return mean, np.sqrt(variance), _quantile(confidence, batches)


def batch_change(x: np.ndarray, y: np.ndarray, batches: int = TREND_BATCHES, confidence: float = 0.90
                 ) -> tuple[np.ndarray, np.ndarray, float]:
    """(change, standard error, t quantile) of the least-squares line fitted to the
    ``batches`` batch means of (x, y), b (x_max - x_min), for each row of ``y`` (shape
    (..., n)): with batches long against the correlation time the batch means are nearly
    independent, so the line's ordinary error on them, with Student's t of G - 2 degrees
    of freedom, is the batch-means error of the change."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n = x.shape[-1]
    starts = _batch_index(n, batches)
    counts = np.diff(np.append(starts, n))
    xb = np.add.reduceat(x, starts) / counts
    yb = np.add.reduceat(y, starts, axis=-1) / counts
    dx = xb - xb.mean()
    sxx = float(dx @ dx)
    span = float(x.max() - x.min())
    slope = (yb - yb.mean(axis=-1, keepdims=True)) @ dx / sxx
    residual = yb - yb.mean(axis=-1, keepdims=True) - slope[..., None] * dx
    variance = np.sum(residual ** 2, axis=-1) / (batches - 2) / sxx
    q = float(stats.t.ppf(0.5 + confidence / 2, batches - 2))
    return slope * span, np.sqrt(variance) * span, q


def _finite(samples) -> np.ndarray:
    x = np.asarray(samples, float).ravel()
    return x[np.isfinite(x)]


def window_mean(samples, confidence: float = 0.95) -> WindowMean:
    """The mean of a window's samples (in order) with its batch-means interval.

    NaN samples are dropped. A series too short for ``BATCHES`` batches of
    ``MIN_BATCH_SAMPLES``, or one without scatter, gives its mean (NaN if empty) with
    NaN error and interval and ``valid`` False: no estimate is better than a wrong one."""
    x = _finite(samples)
    n = len(x)
    mean = float(x.mean()) if n else math.nan
    undefined = WindowMean(mean, math.nan, math.nan, math.nan, math.nan, n, confidence,
                           BATCHES, False)
    _quantile(confidence, BATCHES)
    if n < BATCHES * MIN_BATCH_SAMPLES or float(np.ptp(x)) == 0.0:
        return undefined
    _, se, q = batch_means(x, BATCHES, confidence)
    se = float(se)
    if not se > 0:
        return undefined
    n_effective = float(np.var(x, ddof=1)) / se ** 2
    return WindowMean(mean, mean - q * se, mean + q * se, se, n_effective, n, confidence,
                      BATCHES, bool(n_effective >= VALID_N_EFFECTIVE))


def window_change(x, y, confidence: float = 0.90) -> WindowChange:
    """The change of the least-squares line y = a + b x across the span of x, with its
    batch-means interval (pairs with a NaN dropped; NaN when too short or x constant)."""
    xs, ys = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    keep = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = xs[keep], ys[keep]
    n = len(xs)
    _quantile(confidence, TREND_BATCHES)
    if n < TREND_BATCHES * MIN_BATCH_SAMPLES or float(np.ptp(xs)) == 0.0:
        return WindowChange(math.nan, math.nan, math.nan, math.nan, n, confidence,
                            TREND_BATCHES)
    change, se, q = batch_change(xs, ys, TREND_BATCHES, confidence)
    change, se = float(change), float(se)
    return WindowChange(change, change - q * se, change + q * se, se, n, confidence,
                        TREND_BATCHES)
