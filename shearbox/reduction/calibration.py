"""Coverage of interval estimators of a short, autocorrelated window's mean and change.

Synthetic windows with known answers (a fixed seed): AR(1); ARMA(1,1) fitted to the one
committed tau series (an AR(1) plus a little white noise); "AR(1)+white", an AR(1) under
white noise of equal variance (a slow fluctuation under fast scatter); and an oscillating
AR(2) (stick-slip), each scaled to a given n/tau_int at a given length, with or without a linear
drift; the true mean of a window is that of its deterministic part. Each estimator's
nominal interval is computed on every replicate, and the share that covers the truth is
its coverage. The estimators are those of maintained packages (emcee, pymbar, pyblock,
arviz-stats, arch) beside batch means (shearbox.reduction.window) and an AR(1) fit.
``bench/estimator_coverage.py`` prints and writes the tables; docs/analysis.md reads them.

The heavy packages are imported only here, and only when an estimator runs.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd
from scipy import optimize, signal, stats

from shearbox.reduction import window

#: the scatter of the synthetic windows, SD / mean: the median of the published
#: critical-state windows (``bench/estimator_coverage.py`` prints it)
NOISE_CV = 0.12
#: the white share of an ARMA(1,1) window's variance, fitted to the one committed tau
#: series (docs/results/calibration/tau_series_quick300.csv, its last half: ``fitted_white_share``,
#: printed by ``bench/estimator_coverage.py``); "AR(1)+white" is the harder case of
#: half the variance in fast scatter, which hides a slow fluctuation from estimators
#: that read the autocorrelation function at short lags
ARMA_WHITE_SHARE = 0.07
STRESS_WHITE_SHARE = 0.5
MODELS = ("AR(1)", "ARMA(1,1)", "AR(1)+white", "AR(2)")
SEED = 20240611


# --------------------------------------------------------------------------- models


def _ar2_inefficiency(radius: float) -> float:
    """tau_int = 1 + 2 sum rho_k of the AR(2) with roots radius e^(+-i w), w = 1 - radius
    (a damped oscillation of period about 2 pi / (1 - radius))."""
    a1, a2 = 2 * radius * math.cos(1 - radius), -radius ** 2
    variance = (1 - a2) / ((1 + a2) * ((1 - a2) ** 2 - a1 ** 2))
    return 1 / (1 - a1 - a2) ** 2 / variance


def white_share_of_arma(phi: float, theta: float) -> float:
    """The share of white noise in the variance of an ARMA(1,1), x_t = phi x_(t-1) + e_t
    + theta e_(t-1), written as an AR(1) of coefficient phi plus white noise: the AR(1)'s
    share is gamma_1 / (phi gamma_0)."""
    gamma0 = (1 + 2 * phi * theta + theta ** 2) / (1 - phi ** 2)
    gamma1 = (1 + phi * theta) * (phi + theta) / (1 - phi ** 2)
    return float(min(max(1 - gamma1 / (phi * gamma0), 0.0), 1.0))


def fitted_white_share(samples: np.ndarray) -> tuple[float, float, float]:
    """(phi, theta, white share) of an ARMA(1,1) fitted by maximum likelihood
    (statsmodels) to a window of samples."""
    import warnings

    from statsmodels.tsa.arima.model import ARIMA

    x = np.asarray(samples, float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = ARIMA(x - x.mean(), order=(1, 0, 1), trend="n").fit()
    phi, theta = float(fit.params[0]), float(fit.params[1])
    return phi, theta, white_share_of_arma(phi, theta)


def _ar1(e: np.ndarray, tau: float) -> np.ndarray:
    """Unit-variance AR(1) of integrated time tau from innovations e (rows)."""
    phi = (tau - 1) / (tau + 1)
    return signal.lfilter([1.0], [1.0, -phi], e, axis=1) * math.sqrt(1 - phi ** 2)


@dataclass(frozen=True)
class Model:
    """A stationary Gaussian noise model with integrated autocorrelation time ``tau``
    (in samples; tau = 1 + 2 sum_k rho_k, the statistical inefficiency)."""

    name: str
    tau: float

    def noise(self, replicates: int, n: int, rng: np.random.Generator) -> np.ndarray:
        """(replicates, n) samples of unit variance, started in the stationary law (a
        burn-in of many correlation times)."""
        burn = int(20 * self.tau) + 100
        e = rng.normal(size=(replicates, n + burn))
        if self.name == "AR(1)":
            return _ar1(e, self.tau)[:, burn:]
        if self.name in ("ARMA(1,1)", "AR(1)+white"):
            # an AR(1) carrying the share 1 - w of the variance plus white noise w: the
            # whole has tau_int = w + (1 - w) tau_slow
            w = ARMA_WHITE_SHARE if self.name == "ARMA(1,1)" else STRESS_WHITE_SHARE
            slow = _ar1(e, (self.tau - w) / (1 - w))[:, burn:]
            return math.sqrt(1 - w) * slow + math.sqrt(w) * rng.normal(size=(replicates, n))
        if self.name == "AR(2)":
            radius = optimize.brentq(lambda r: _ar2_inefficiency(r) - self.tau, 0.05, 1 - 1e-6)
            a1, a2 = 2 * radius * math.cos(1 - radius), -radius ** 2
            variance = (1 - a2) / ((1 + a2) * ((1 - a2) ** 2 - a1 ** 2))
            return signal.lfilter([1.0], [1.0, -a1, -a2], e, axis=1)[:, burn:] / math.sqrt(variance)
        raise ValueError(f"unknown model {self.name!r}; one of {', '.join(MODELS)}")


def windows(model: str, n: int, n_over_tau: float, drift: float, replicates: int,
            rng: np.random.Generator, noise_cv: float = NOISE_CV) -> np.ndarray:
    """(replicates, n) synthetic windows of mean 1: noise of SD ``noise_cv`` with
    n/tau_int = ``n_over_tau``, plus a linear drift of ``drift`` (a fraction of the
    mean) across the window, centred so that the window's true mean stays 1."""
    noise = Model(model, n / n_over_tau).noise(replicates, n, rng)
    ramp = drift * (np.arange(n) / (n - 1) - 0.5)
    return 1.0 + ramp + noise_cv * noise


# --------------------------------------------------------------------------- estimators
# Each takes a (replicates, n) array and a confidence and returns (low, high, n_eff).

def _quiet_import(name: str):
    """Import a module whose import prints notices (pymbar) without them."""
    import importlib

    logging.disable(logging.WARNING)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            return importlib.import_module(name)
    finally:
        logging.disable(logging.NOTSET)


def _from_tau(x: np.ndarray, tau: np.ndarray, confidence: float, student: bool):
    """mean +- q s sqrt(tau/n): q normal, or Student's with n/tau - 1 dof."""
    n = x.shape[1]
    tau = np.clip(tau, 1.0, n)
    se = x.std(axis=1, ddof=1) * np.sqrt(tau / n)
    dof = np.maximum(n / tau - 1, 1.0)
    q = stats.t.ppf(0.5 + confidence / 2, dof) if student else stats.norm.ppf(0.5 + confidence / 2)
    mean = x.mean(axis=1)
    return mean - q * se, mean + q * se, n / tau


def emcee_z(x, confidence):
    """emcee's integrated autocorrelation time (Sokal's window, c = 5), normal quantile:
    the estimator the strength rules used before this study."""
    from emcee.autocorr import integrated_time

    tau = np.array([float(np.atleast_1d(integrated_time(r, c=5, tol=0, quiet=True))[0])
                    for r in x])
    return _from_tau(x, np.where(np.isfinite(tau), tau, x.shape[1]), confidence, False)


_last: dict[str, tuple[np.ndarray, object]] = {}


def _once(key: str, x: np.ndarray, compute: Callable):
    """compute(x), reused while the same array comes back (the z and t variants of one
    estimator share their expensive part)."""
    if key in _last and _last[key][0] is x:
        return _last[key][1]
    value = compute(x)
    _last[key] = (x, value)
    return value


def _pymbar_g(x):
    def compute(x):
        timeseries = _quiet_import("pymbar.timeseries")
        return np.array([timeseries.statistical_inefficiency_fft(r) for r in x])

    return _once("pymbar", x, compute)


def pymbar_z(x, confidence):
    """pymbar.timeseries' statistical inefficiency g (Chodera 2016), normal quantile."""
    return _from_tau(x, _pymbar_g(x), confidence, False)


def pymbar_t(x, confidence):
    """pymbar's g, Student's t with n/g - 1 degrees of freedom."""
    return _from_tau(x, _pymbar_g(x), confidence, True)


def arviz_t(x, confidence):
    """arviz-stats' effective sample size of the mean (Geyer's initial monotone sequence,
    as in Stan), Student's t with ESS - 1 degrees of freedom."""
    from arviz_stats.base import array_stats

    ess = np.asarray(array_stats.ess(x[:, None, :], method="mean"), float)
    return _from_tau(x, x.shape[1] / np.clip(ess, 1.0, None), confidence, True)


def _pyblock_levels(x):
    """(standard error, number of blocks) at pyblock's optimal level of each row."""
    def compute(x):
        from pyblock import blocking

        out = np.empty((len(x), 2))
        for i, r in enumerate(x):
            levels = blocking.reblock(r)
            optimal = blocking.find_optimal_block(len(r), levels)[0]
            level = levels[-1] if optimal != optimal else levels[int(optimal)]   # NaN: the last
            out[i] = float(level.std_err), int(level.ndata)
        return out

    return _once("pyblock", x, compute)


def _pyblock(x, confidence, student):
    se, blocks = _pyblock_levels(x).T
    q = (stats.t.ppf(0.5 + confidence / 2, np.maximum(blocks - 1, 1)) if student
         else stats.norm.ppf(0.5 + confidence / 2))
    mean = x.mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        n_eff = x.var(axis=1, ddof=1) / se ** 2
    return mean - q * se, mean + q * se, n_eff


def pyblock_z(x, confidence):
    """Flyvbjerg-Petersen reblocking (pyblock), the optimal block by Lee et al.'s
    criterion, normal quantile (as pyblock reports it)."""
    return _pyblock(x, confidence, False)


def pyblock_t(x, confidence):
    """pyblock's optimal reblocking level, Student's t with (blocks - 1) dof."""
    return _pyblock(x, confidence, True)


def ar1_z(x, confidence):
    """An AR(1) fitted by the lag-1 autocorrelation r: tau = (1 + r) / (1 - r) (Bartlett's
    formula for the variance of an AR(1) mean), normal quantile."""
    c = x - x.mean(axis=1, keepdims=True)
    r = np.clip(np.sum(c[:, 1:] * c[:, :-1], axis=1) / np.sum(c * c, axis=1), -0.99, 0.999)
    return _from_tau(x, (1 + r) / (1 - r), confidence, False)


def hac_bartlett_z(x, confidence):
    """The long-run variance by a Bartlett kernel with Newey and West's (1994) automatic
    bandwidth (arch.covariance.kernel.Bartlett), normal quantile."""
    from arch.covariance.kernel import Bartlett

    n = x.shape[1]
    long_run = np.array([float(np.asarray(Bartlett(r).cov.long_run).squeeze()) for r in x])
    tau = long_run / x.var(axis=1, ddof=0)
    return _from_tau(x, tau, confidence, False)


def bootstrap(x, confidence, reps: int = 99):
    """arch's stationary bootstrap (Politis and Romano) with Politis and White's optimal
    mean block length, percentile interval of the mean from ``reps`` resamples."""
    from arch.bootstrap import StationaryBootstrap, optimal_block_length

    low, high, n_eff = (np.empty(len(x)) for _ in range(3))
    for i, r in enumerate(x):
        block = float(optimal_block_length(r)["stationary"].iloc[0])
        bs = StationaryBootstrap(max(block, 1.0), r, seed=i)
        means = np.array([data[0].mean() for data, _ in bs.bootstrap(reps)])
        alpha = (1 - confidence) / 2
        low[i], high[i] = np.quantile(means, [alpha, 1 - alpha])
        sd = float(np.std(means, ddof=1))
        n_eff[i] = float(np.var(r, ddof=1)) / sd ** 2 if sd > 0 else math.nan
    return low, high, n_eff


def pymser_z(x, confidence):
    """pymser's uncorrelated standard error ('uSE'): the window cut into batches of its
    autocorrelation time (the half-life of an exponential fitted to the ACF above 0.1,
    ``calc_autocorrelation_time``), the SD of the batch means over sqrt(batches), normal
    quantile. The window is taken whole: its start is the stop rule's, not MSER's."""
    pymser = _quiet_import("pymser")

    low, high, n_eff = (np.empty(len(x)) for _ in range(3))
    q = stats.norm.ppf(0.5 + confidence / 2)
    for i, r in enumerate(x):
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ac_time, _ = pymser.calc_autocorrelation_time(r)
                mean, se = pymser.calc_equilibrated_average(r, 0, "uSE", max(ac_time, 1))
        mean, se = float(mean), float(se)
        low[i], high[i] = mean - q * se, mean + q * se
        n_eff[i] = float(np.var(r, ddof=1)) / se ** 2 if se > 0 else math.nan
    return low, high, n_eff


def batch_means_with(batches: int) -> Callable:
    def estimate(x, confidence):
        mean, se, q = window.batch_means(x, batches, confidence)
        return mean - q * se, mean + q * se, x.var(axis=1, ddof=1) / se ** 2

    estimate.__doc__ = (f"batch means, {batches} contiguous batches (shearbox.reduction.window), "
                        f"Student's t with {batches - 1} dof")
    return estimate


#: every estimator of the study, by the name the tables use
ESTIMATORS: dict[str, Callable] = {
    "emcee tau, z (before)": emcee_z,
    "pymbar g, z": pymbar_z,
    "pymbar g, t(n_eff-1)": pymbar_t,
    "arviz ESS, t(ESS-1)": arviz_t,
    "pyblock, z": pyblock_z,
    "pyblock, t(blocks-1)": pyblock_t,
    "AR(1) fit, z": ar1_z,
    "HAC Bartlett NW94, z": hac_bartlett_z,
    "pymser uSE, z": pymser_z,
    "stationary bootstrap": bootstrap,
    **{f"batch means {b}, t({b - 1})": batch_means_with(b) for b in (3, 4, 5, 10)},
}
CHOSEN = f"batch means {window.BATCHES}, t({window.BATCHES - 1})"


# --------------------------------------------------------------------------- the study


@dataclass(frozen=True)
class Cell:
    model: str
    n: int
    n_over_tau: float
    drift: float


#: the estimators that run row by row and slowly: fewer replicates a cell
SLOW = ("arviz ESS, t(ESS-1)", "pyblock, z", "pyblock, t(blocks-1)", "stationary bootstrap",
        "pymser uSE, z")


def cells(models=MODELS, lengths=(1000, 4000), ratios=(5, 8, 12, 20, 50),
          drifts=(0.0, 0.05)) -> list[Cell]:
    return [Cell(m, n, r, d) for m in models for n in lengths for r in ratios for d in drifts]


def coverage_table(study: list[Cell], estimators: dict[str, Callable] | None = None,
                   replicates: int = 1000, confidence: float = 0.95, seed: int = SEED,
                   replicates_of: dict[str, int] | None = None,
                   progress: Callable[[str], None] | None = None) -> pd.DataFrame:
    """One row per cell x estimator: the share of nominal ``confidence`` intervals that
    cover the window's true mean (1), its binomial standard error, the mean interval's
    half-width over the ideal one (the normal quantile times the true SD of the mean,
    measured over the replicates), the median estimated n_eff over the true n/tau_int,
    and for the chosen estimator the share of windows it calls valid and the coverage
    among those. ``replicates_of`` gives some estimators fewer replicates (the first of
    the cell's series, so every estimator sees the same windows)."""
    estimators = ESTIMATORS if estimators is None else estimators
    replicates_of = replicates_of or {}
    rng = np.random.default_rng(seed)
    z = stats.norm.ppf(0.5 + confidence / 2)
    rows = []
    for cell in study:
        x = windows(cell.model, cell.n, cell.n_over_tau, cell.drift, replicates, rng)
        true_sd = float(np.std(x.mean(axis=1), ddof=1))
        parts: dict[int, np.ndarray] = {}   # one array per count: estimators that share
        for name, estimate in estimators.items():   # an expensive part reuse it (_once)
            count = min(replicates, replicates_of.get(name, replicates))
            part = parts.setdefault(count, x[:count])
            low, high, n_eff = estimate(part, confidence)
            covered = (low <= 1.0) & (1.0 <= high)
            coverage = float(np.mean(covered))
            row = {"model": cell.model, "n": cell.n, "n_over_tau": cell.n_over_tau,
                   "drift": cell.drift, "estimator": name, "replicates": len(part),
                   "coverage": coverage,
                   "coverage_se": math.sqrt(coverage * (1 - coverage) / len(part)),
                   "width_ratio": float(np.mean(high - low)) / (2 * z * true_sd),
                   "n_eff_ratio": float(np.nanmedian(n_eff)) / cell.n_over_tau}
            if name == CHOSEN:
                valid = n_eff >= window.VALID_N_EFFECTIVE
                row["valid_share"] = float(np.mean(valid))
                row["coverage_if_valid"] = float(np.mean(covered[valid])) if valid.any() else math.nan
            rows.append(row)
        if progress:
            progress(f"{cell.model} n={cell.n} n/tau={cell.n_over_tau:g} drift={cell.drift:g}")
    return pd.DataFrame(rows)


def valid_range(table: pd.DataFrame, estimator: str, floor: float = 0.90) -> float:
    """The least n/tau_int from which the estimator's coverage is at least ``floor`` in
    every cell (every model, length and drift) at that n/tau_int and above; NaN if none."""
    part = table[table["estimator"] == estimator]
    worst = part.groupby("n_over_tau")["coverage"].min().sort_index()
    ok = worst >= floor
    for ratio in worst.index:
        if ok.loc[ratio:].all():
            return float(ratio)
    return math.nan


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per estimator and n/tau_int: the worst and best coverage over models, lengths and
    drifts, and the median width ratio."""
    grouped = table.groupby(["estimator", "n_over_tau"], sort=False)
    out = grouped.agg(coverage_min=("coverage", "min"), coverage_max=("coverage", "max"),
                      width_ratio=("width_ratio", "median")).reset_index()
    return out


# --------------------------------------------------------------------------- the trend


def trend_ols_emcee_z(x, y, confidence):
    """The rule before this study: the OLS slope's error times sqrt(tau) of the residuals
    (emcee), normal quantile."""
    from emcee.autocorr import integrated_time

    n = len(x)
    dx = x - x.mean()
    sxx = float(dx @ dx)
    span = float(x.max() - x.min())
    slope = (y - y.mean(axis=1, keepdims=True)) @ dx / sxx
    residual = y - y.mean(axis=1, keepdims=True) - slope[:, None] * dx
    s2 = np.sum(residual ** 2, axis=1) / (n - 2)
    tau = np.array([min(max(1.0, float(np.atleast_1d(integrated_time(r, c=5, tol=0, quiet=True))[0])), n)
                    for r in residual])
    se = np.sqrt(s2 / sxx * tau) * span
    q = stats.norm.ppf(0.5 + confidence / 2)
    return slope * span, se, q


def trend_hac_t(x, y, confidence):
    """statsmodels OLS with a Newey-West (Bartlett) HAC covariance, maxlags by the usual
    rule floor(4 (n/100)^(2/9)), Student's t with n - 2 dof."""
    import statsmodels.api as sm

    n = len(x)
    design = sm.add_constant(x)
    lags = int(4 * (n / 100) ** (2 / 9))
    change, se = np.empty(len(y)), np.empty(len(y))
    span = float(x.max() - x.min())
    for i, r in enumerate(y):
        fit = sm.OLS(r, design).fit(cov_type="HAC", cov_kwds={"maxlags": lags}, use_t=True)
        change[i], se[i] = fit.params[1] * span, fit.bse[1] * span
    return change, se, float(stats.t.ppf(0.5 + confidence / 2, n - 2))


def trend_batches_with(batches: int) -> Callable:
    def estimate(x, y, confidence):
        return window.batch_change(x, y, batches, confidence)

    estimate.__doc__ = f"a line fitted to {batches} batch means, t({batches - 2})"
    return estimate


TREND_ESTIMATORS: dict[str, Callable] = {
    "OLS x sqrt(tau emcee), z (before)": trend_ols_emcee_z,
    "HAC Newey-West, t": trend_hac_t,
    **{f"line on {b} batch means, t({b - 2})": trend_batches_with(b) for b in (4, 5, 6, 8)},
}
#: the trend estimators that run row by row: ``slow_replicates`` a cell
TREND_SLOW = ("OLS x sqrt(tau emcee), z (before)", "HAC Newey-West, t")
TREND_CHOSEN = f"line on {window.TREND_BATCHES} batch means, t({window.TREND_BATCHES - 2})"


#: the scatter of the trend study's windows: the typical one, and a quiet one at which the
#: criterion can pass at all (a false pass needs a pass)
TREND_NOISE = (NOISE_CV, 0.03)


def trend_cells(models=MODELS, lengths=(1000, 4000), ratios=(10, 25),
                drifts=(0.0, 0.05, 0.10)) -> list[Cell]:
    return cells(models, lengths, ratios, drifts)


def trend_table(study: list[Cell], noise_cvs=TREND_NOISE, tolerance: float = 0.05,
                confidence: float = 0.90, replicates: int = 1000, slow_replicates: int = 200,
                seed: int = SEED + 1,
                estimators: dict[str, Callable] | None = None,
                progress: Callable[[str], None] | None = None) -> pd.DataFrame:
    """One row per cell x noise x estimator, on windows over x in [0, 1]: the coverage of
    the true change (``drift``) by the two-sided ``confidence`` interval, and how often
    the trend criterion passes -- the interval inside +-``tolerance`` (of the mean, 1) --
    and how often the rule it replaces passed (|change| <= max(tolerance, 2 SE), with that
    estimator's SE). A pass on a window whose true drift is at or beyond the tolerance is
    a false pass."""
    estimators = TREND_ESTIMATORS if estimators is None else estimators
    rng = np.random.default_rng(seed)
    rows = []
    for cell in study:
        x = np.linspace(0.0, 1.0, cell.n)
        for cv in noise_cvs:
            y = windows(cell.model, cell.n, cell.n_over_tau, cell.drift, replicates, rng, cv)
            for name, estimate in estimators.items():
                part = y[:slow_replicates] if name in TREND_SLOW else y
                change, se, q = estimate(x, part, confidence)
                low, high = change - q * se, change + q * se
                passes = (-tolerance <= low) & (high <= tolerance)
                before = np.abs(change) <= np.maximum(tolerance, 2 * se)
                rows.append({"model": cell.model, "n": cell.n, "n_over_tau": cell.n_over_tau,
                             "noise_cv": cv, "drift": cell.drift, "estimator": name,
                             "replicates": len(part),
                             "coverage": float(np.mean((low <= cell.drift) & (cell.drift <= high))),
                             "pass_rate": float(np.mean(passes)),
                             "pass_rate_before": float(np.mean(before))})
            if progress:
                progress(f"trend {cell.model} n={cell.n} n/tau={cell.n_over_tau:g} "
                         f"cv={cv:g} drift={cell.drift:g}")
    return pd.DataFrame(rows)


def trend_summary(trend: pd.DataFrame) -> pd.DataFrame:
    """Per estimator, scatter and true drift: the worst and best coverage of the change
    over models, lengths and n/tau_int, and the criterion's pass rate (mean and largest
    over the cells; at a drift at or beyond the tolerance a pass is a false pass), with
    the largest pass rate of the rule it replaces."""
    grouped = trend.groupby(["estimator", "noise_cv", "drift"], sort=False)
    return grouped.agg(coverage_min=("coverage", "min"), coverage_max=("coverage", "max"),
                       pass_mean=("pass_rate", "mean"), pass_max=("pass_rate", "max"),
                       pass_before_max=("pass_rate_before", "max")).reset_index()


# --------------------------------------------------------------------------- published


def published_windows(results: pd.DataFrame) -> pd.DataFrame:
    """The critical-state windows of results.csv tables: their length in samples (the
    test's samples times the window's share of the shear), n_eff as published, scatter
    (SD over mean, from the standard error and n_eff: SD = SE sqrt(n_eff)) and change
    across the window over the mean."""
    numeric = {c: pd.to_numeric(results[c], errors="coerce") for c in
               ("tau_cv_kpa", "tau_cv_se_kpa", "cv_n_effective", "cv_start_mm", "cv_end_mm",
                "disp_reached_mm", "n_samples", "cv_tau_change_kpa")}
    have = (np.isfinite(numeric["tau_cv_se_kpa"]) & (numeric["tau_cv_kpa"] > 0)
            & (results["strength_state"] == "critical_state"))
    v = {c: s[have] for c, s in numeric.items()}
    sd = v["tau_cv_se_kpa"] * np.sqrt(v["cv_n_effective"])
    return pd.DataFrame({
        "test_id": results.loc[have, "test_id"],
        "n": v["n_samples"] * (v["cv_end_mm"] - v["cv_start_mm"]) / v["disp_reached_mm"],
        "n_effective": v["cv_n_effective"], "scatter": sd / v["tau_cv_kpa"],
        "change": v["cv_tau_change_kpa"] / v["tau_cv_kpa"]})
