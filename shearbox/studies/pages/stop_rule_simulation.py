"""Does the stop rule stop at the answer? The shipped rule replayed on synthetic shears.

Synthetic tau(delta) series are built like the records of the full-size case (a sample
every ``record_every_steps`` dt V of shear, read from cases/maru2019_cs.toml): a rise to a
peak or a monotone approach over the first few mm, then a plateau carrying the noise of
the committed critical-state windows -- the coverage study's ARMA(1,1) (an AR(1) with
``calibration.ARMA_WHITE_SHARE`` of its variance in white noise, ``calibration.Model``)
with the scatter ``calibration.NOISE_CV`` and the correlation length that the committed
windows' published n_eff gives once the bias of the estimator that made it (emcee,
measured in coverage.csv) is undone. Variants: a plateau that drifts by 5 % or 10 % over
the first 15 mm, and a late second transient (+10 % at 9 mm). The plate height carries a
transient and noise scaled to the committed windows' height changes.

On every series the stop rule is replayed look by look (after every segment_m = 0.5 mm, up
to 30 mm): the real ``strength.check_stop`` decides every stop, on the truncated curve
(tau smoothed by the moving median of ``analysis.shear_curve``, recomputed at the cut so
that its one-sided end is that of the truncated series). A vectorised screen -- the same
criteria with ``window.batch_means`` / ``window.batch_change``, the functions under
``window_mean`` / ``window_change`` -- skips the looks at which the rule cannot be met;
its agreement with ``check_stop`` is measured on every look of some replicates and
printed. A stop is *false* when its tau_cv lies more than 5 % from the series' true
long-run mean (the mean of its noiseless curve over 15-30 mm).

Variants of the rule (this script only; the shipped rule in shearbox/ is unchanged): the
tolerances reachable within 15 mm at this noise, a later first look, the trend test's
error split over the looks (Bonferroni), the rule required at two consecutive looks.

    python bench/stop_rule_simulation.py [--replicates 200] [--seed N]

Prints markdown; docs/results/calibration/stop_rule_simulation.md is its output.
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, ClassVar

import numpy as np
import pandas as pd
from scipy import integrate, stats

from shearbox import paths
from shearbox.reduction import analysis, calibration, strength, window
from shearbox.model.case import ShearTable, load_case

#: the repository whose cases and committed results the series are built from
ROOT = paths.REPO_DIR
CASE = ROOT / "cases" / "maru2019_cs.toml"
QUICK = ROOT / "cases" / "quick.toml"
COVERAGE = ROOT / "docs" / "results" / "calibration" / "coverage.csv"
RESULTS = "docs/results/**/results.csv"
MODEL = "ARMA(1,1)"
TAU_INF_KPA = 100.0
LIMIT_MM = 30.0
HORIZONS_MM = (15.0, 30.0)
LONG_RUN_MM = (15.0, 30.0)
ACCURACY = 0.05                    # a stop is false beyond 5 % of the long-run mean
TARGET = 0.90                      # ... and should be so in at most 10 % of stops
SEED = 20240612


# --------------------------------------------------------------------------- the noise


def sample_spacing_mm(path: Path) -> float:
    """Shear displacement between two records: record_every_steps dt V."""
    model = load_case(path).model
    return model.output.record_every_steps * model.time.dt_s * model.shear.velocity_m_s * 1e3


def true_n_over_tau(published: np.ndarray, model: str = MODEL) -> np.ndarray:
    """The true n/tau_int of windows whose n_eff emcee gave as ``published``: coverage.csv
    holds emcee's median estimate over the truth at n/tau_int 5-50 (4000 samples, no
    drift); the curve est(N) = ratio(N) N is inverted in log-log (clipped to 5-50)."""
    table = pd.read_csv(COVERAGE)
    rows = table[(table["estimator"] == "emcee tau, z (before)") & (table["model"] == model)
                 & (table["n"] == 4000) & (table["drift"] == 0)].sort_values("n_over_tau")
    truth = rows["n_over_tau"].to_numpy(float)
    estimate = rows["n_eff_ratio"].to_numpy(float) * truth
    return np.exp(np.interp(np.log(published), np.log(estimate), np.log(truth)))


@dataclass(frozen=True)
class Noise:
    cv: float              # SD of tau's noise over the plateau mean
    tau_mm: float          # integrated autocorrelation length of the noise
    height_sd_mm: float    # SD of the plate height's noise
    lines: tuple[str, ...]


def least_squares_changes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """strength.least_squares_change for each row of y."""
    dx = x - x.mean()
    return (y - y.mean(axis=-1, keepdims=True)) @ dx / float(dx @ dx) * float(x.max() - x.min())


def fitted_noise(spacing_mm: float, rng: np.random.Generator) -> Noise:
    """Scatter, correlation length and plate noise of the committed windows."""
    frames = [pd.read_csv(p) for p in sorted(glob.glob(str(ROOT / RESULTS), recursive=True))]
    results = pd.concat(frames, ignore_index=True)
    found = calibration.published_windows(results)
    rows = results.loc[found.index]
    length = (pd.to_numeric(rows["cv_end_mm"]) - pd.to_numeric(rows["cv_start_mm"])).to_numpy(float)
    n_true = true_n_over_tau(found["n_effective"].to_numpy(float))
    tau_mm = float(np.median(length / n_true))
    height = pd.to_numeric(rows["cv_height_change_mm"], errors="coerce").abs().dropna()
    # the SD of the least-squares change of unit noise over a window of the median length
    n = int(round(np.median(length) / spacing_mm))
    unit = calibration.Model(MODEL, tau_mm / spacing_mm).noise(2000, n, rng)
    unit_sd = float(np.std(least_squares_changes(np.arange(n) * spacing_mm, unit)))
    height_sd = float(np.median(height)) / stats.norm.ppf(0.75) / unit_sd
    lines = (
        f"- committed critical-state windows ({RESULTS}): {len(found)}; length "
        f"{np.median(length):.2f} mm (median), n_eff as published (emcee) median "
        f"{found['n_effective'].median():.1f}; emcee's bias undone from coverage.csv "
        f"({MODEL}, 4000 samples): true n/tau_int median {np.median(n_true):.1f}, so the "
        f"noise's integrated correlation length is {tau_mm:.3f} mm "
        f"({tau_mm / spacing_mm:.0f} samples)",
        f"- scatter SD/mean: median {found['scatter'].median():.3f} of the windows; used: "
        f"calibration.NOISE_CV = {calibration.NOISE_CV:g}",
        f"- plate height: median |change across the window| {np.median(height):.3f} mm; "
        f"noise SD {height_sd:.3f} mm gives that median on a stationary window of "
        f"{np.median(length):.2f} mm",
    )
    return Noise(calibration.NOISE_CV, tau_mm, height_sd, lines)


# --------------------------------------------------------------------------- scenarios


def approach(d):
    """A monotone approach to the plateau (loose, contracting specimens)."""
    return 1.0 - np.exp(-d / 1.0)


def peak(d):
    """A rise to a peak 30 % above the plateau at 2 mm, softening over 1 mm."""
    rising = 1.3 * (1 - (1 - np.minimum(d, 2.0) / 2.0) ** 2)
    return np.where(d <= 2.0, rising, 1.0 + 0.3 * np.exp(-(d - 2.0) / 1.0))


def contraction(d):
    return -0.5 * (1 - np.exp(-d / 1.5))


def dilation(d):
    return 0.5 * (1 - np.exp(-d / 1.5))


def step(d, at_mm=9.0, width_mm=0.4):
    return 1.0 / (1.0 + np.exp(-(d - at_mm) / width_mm))


@dataclass(frozen=True)
class Scenario:
    name: str
    tau: Callable[[np.ndarray], np.ndarray]       # noiseless tau / tau_inf
    plate: Callable[[np.ndarray], np.ndarray]     # noiseless plate rise, mm


SCENARIOS = (
    Scenario("peak, then plateau", peak, dilation),
    Scenario("monotone, then plateau", approach, contraction),
    Scenario("plateau drifting +5 % over 15 mm",
             lambda d: approach(d) * (1 + 0.05 * np.minimum(d, 15.0) / 15.0), contraction),
    Scenario("plateau drifting +10 % over 15 mm",
             lambda d: approach(d) * (1 + 0.10 * np.minimum(d, 15.0) / 15.0), contraction),
    Scenario("late second transient (+10 % at 9 mm)",
             lambda d: approach(d) + 0.10 * step(d), lambda d: contraction(d) + 0.2 * step(d)),
)


def long_run_mean(scenario: Scenario, disp_mm: np.ndarray) -> float:
    keep = (disp_mm >= LONG_RUN_MM[0]) & (disp_mm <= LONG_RUN_MM[1])
    return float(np.mean(scenario.tau(disp_mm[keep]))) * TAU_INF_KPA


# --------------------------------------------------------------------------- the curves


@dataclass
class Series:
    """R synthetic shears on one displacement grid, with the smoothed tau of the whole
    series (correct wherever the moving median's window lies inside a truncated series)."""

    disp_m: np.ndarray        # (n,) displacement from the first sample, m
    disp_mm: np.ndarray       # (n,) as analysis.shear_curve gives it
    tau: np.ndarray           # (R, n) kPa
    dh: np.ndarray            # (R, n) mm, 0 at the first sample
    smooth: np.ndarray        # (R, n) kPa
    lo: np.ndarray            # the moving median's window of each sample: [lo, hi)
    hi: np.ndarray
    width_m: float            # the moving median's window
    truth: float


def moving_median_rows(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """analysis.moving_median for each row: the median of values[:, lo_i:hi_i]. The windows
    of one size and offset are done at once by pandas' rolling median (a skip list); the
    few others one by one over the rows."""
    rows, n = values.shape
    out = np.empty_like(values)
    index = np.arange(n)
    size = hi - lo
    common = int(np.bincount(size).argmax())
    # the windows [i - a, i - a + common) of the commonest offset a
    offset = index - lo
    regular = (size == common) & (offset == int(np.bincount(offset[size == common]).argmax()))
    a = int(offset[regular][0])
    rolled = pd.DataFrame(values.T).rolling(common).median().to_numpy().T   # ends at i
    ends = index[regular] - a + common - 1
    out[:, regular] = rolled[:, ends]
    for i in index[~regular]:
        out[:, i] = np.median(values[:, lo[i]:hi[i]], axis=1)
    return out


def make_series(scenario: Scenario, noise: Noise, cv: float, replicates: int,
                spacing_mm: float, rng: np.random.Generator) -> Series:
    n = int(round(LIMIT_MM / spacing_mm)) + 1
    disp_m = np.arange(n) * (spacing_mm * 1e-3)
    d = np.abs(disp_m - disp_m[0])
    disp_mm = d * 1e3
    model = calibration.Model(MODEL, noise.tau_mm / spacing_mm)
    tau = TAU_INF_KPA * (scenario.tau(disp_mm)[None, :] + cv * model.noise(replicates, n, rng))
    dh = scenario.plate(disp_mm)[None, :] + noise.height_sd_mm * model.noise(replicates, n, rng)
    dh -= dh[:, :1]
    width = analysis.effective_window(d, analysis.Settings().peak_window_m,
                                      analysis.Settings().min_window_samples)
    lo = np.searchsorted(d, d - width / 2, side="left")
    hi = np.searchsorted(d, d + width / 2, side="right")
    smooth = moving_median_rows(tau, lo, hi)
    return Series(d, disp_mm, tau, dh, smooth, lo, hi, width, long_run_mean(scenario, disp_mm))


def look_end(series: Series, reached_mm: float) -> int:
    """The samples of a shear stopped at ``reached_mm`` (the cut a replay makes, as bench/calibration_long.py does)."""
    return int(np.searchsorted(series.disp_mm, reached_mm + 1e-9, side="right"))


def tail_smooth(series: Series, end: int) -> tuple[int, np.ndarray]:
    """(first, medians): the smoothed tau of the series cut at ``end`` from the sample
    ``first`` on, where the moving median's window is cut short by the end."""
    first = int(np.argmax(series.hi > end)) if np.any(series.hi > end) else end
    medians = [np.median(series.tau[:, series.lo[i]:end], axis=1) for i in range(first, end)]
    return first, (np.column_stack(medians) if medians else np.empty((len(series.tau), 0)))


def curve(series: Series, row: int, end: int) -> pd.DataFrame:
    """The curve of replicate ``row`` cut at ``end``, in analysis.shear_curve's columns;
    the end of its smoothed tau by analysis.moving_median itself on the cut series."""
    smooth = series.smooth[row, :end].copy()
    first = int(np.argmax(series.hi > end)) if np.any(series.hi > end) else end
    if first < end:
        start = int(series.lo[first])
        smooth[first:] = analysis.moving_median(series.disp_m[start:end], series.tau[row, start:end],
                                                series.width_m)[first - start:]
    dh = series.dh[row, :end]
    return pd.DataFrame({"disp_mm": series.disp_mm[:end], "tau_kpa": series.tau[row, :end],
                         "tau_smooth_kpa": smooth, "dh_mm": dh, "dh_smooth_mm": dh})


def shipped_curve(series: Series, row: int, end: int) -> pd.DataFrame:
    """analysis.shear_curve of the record of replicate ``row`` cut at ``end`` (slow: its
    moving median loops over the samples): what curve() stands in for."""
    frame = pd.DataFrame({"disp_m": series.disp_m[:end], "tau_pa": series.tau[row, :end] * 1e3,
                          "plate_y_m": 0.1 + series.dh[row, :end] * 1e-3})
    return analysis.shear_curve(frame)


# --------------------------------------------------------------------------- the screen


@dataclass
class LookStats:
    """What the rule reads at one look, for every replicate (strength.check_stop's terms)."""

    reached_mm: float
    end: int
    rows: int
    old_max: np.ndarray | None     # largest smoothed tau before the last post_peak (None:
    new_max: np.ndarray | None     # the shear is shorter than post_peak)
    mean: np.ndarray | None        # the critical-state window (None: no complete window)
    se: np.ndarray | None
    n_eff: np.ndarray | None
    change: np.ndarray | None
    change_se: np.ndarray | None
    height_change: np.ndarray | None


def look_stats(series: Series, reached_mm: float, rule: strength.StopRule) -> LookStats:
    end = look_end(series, reached_mm)
    d = series.disp_mm[:end]
    reached = float(d[-1])
    first, tail = tail_smooth(series, end)
    recent = d > reached - rule.post_peak_m * 1e3
    old_max = new_max = None
    if (~recent).any() and not d[0] > reached - rule.post_peak_m * 1e3:
        r0 = int(np.argmax(recent))
        old_max = np.nanmax(series.smooth[:, :r0], axis=1)
        body = series.smooth[:, r0:first]
        new_max = np.nanmax(tail, axis=1) if tail.size else np.full(len(old_max), -np.inf)
        if body.shape[1]:
            new_max = np.maximum(new_max, np.nanmax(body, axis=1))
    start = reached - rule.window_mm(reached)
    stats_ = dict(mean=None, se=None, n_eff=None, change=None, change_se=None, height_change=None)
    if start >= float(d[0]) and end >= 4:
        w = d >= start
        x, y = d[w], series.tau[:, :end][:, w]
        mean, se, _ = window.batch_means(y, window.BATCHES)
        change, change_se, _ = window.batch_change(x, y, window.TREND_BATCHES)
        stats_ = dict(mean=mean, se=se, n_eff=np.var(y, axis=1, ddof=1) / se ** 2,
                      change=change, change_se=change_se,
                      height_change=least_squares_changes(x, series.dh[:, :end][:, w]))
    return LookStats(reached, end, len(series.tau), old_max, new_max, **stats_)


def screen(s: LookStats, rule: strength.StopRule) -> np.ndarray:
    """Whether check_stop would be met at this look, for every replicate."""
    if s.reached_mm < rule.min_distance_m * 1e3 or s.old_max is None or s.mean is None:
        return np.zeros(s.rows, bool)
    ok = ~(s.new_max > s.old_max + rule.tau_trend * np.abs(s.old_max))
    q = float(stats.t.ppf(0.5 + rule.trend_confidence / 2, window.TREND_BATCHES - 2))
    limit = rule.tau_trend * np.abs(s.mean)
    low, high = s.change - q * s.change_se, s.change + q * s.change_se
    ok &= (-limit <= low) & (high <= limit)
    ok &= s.se <= rule.tau_se_fraction * np.abs(s.mean)
    ok &= s.n_eff >= window.VALID_N_EFFECTIVE
    ok &= np.abs(s.height_change) <= rule.height_trend_d50 * rule.d50_m * 1e3
    return ok


# --------------------------------------------------------------------------- the rules


@dataclass(frozen=True)
class Variant:
    name: str
    rule: strength.StopRule
    consecutive: int = 1            # the rule met at this many looks in a row
    shear_table: str = ""           # the [shear] settings it corresponds to


def with_confidence(rule: strength.StopRule, confidence: float) -> strength.StopRule:
    """The rule with another trend_confidence (a class constant of StopRule: a subclass)."""
    cls = dataclasses.make_dataclass(f"StopRuleAt{int(round(confidence * 1e4))}", [],
                                     bases=(strength.StopRule,), frozen=True,
                                     namespace={"trend_confidence": confidence,
                                                "__annotations__": {"trend_confidence": ClassVar[float]}})
    return cls(**rule.to_dict())


@dataclass
class Outcome:
    stop_mm: np.ndarray       # NaN where the rule never stopped by LIMIT_MM
    tau_cv: np.ndarray
    real_calls: int


def replay(series: Series, looks: list[LookStats], variant: Variant) -> Outcome:
    """The first look at which check_stop is met (``consecutive`` looks in a row): the screen
    proposes, strength.check_stop decides."""
    rule = variant.rule
    proposed = np.array([screen(s, rule) for s in looks])      # (looks, R)
    rows = proposed.shape[1]
    stop_mm, tau_cv = np.full(rows, np.nan), np.full(rows, np.nan)
    calls = 0
    for r in range(rows):
        real: dict[int, strength.StopCheck] = {}

        def met(k: int) -> bool:
            nonlocal calls
            if not proposed[k, r]:
                return False
            if k not in real:
                calls += 1
                real[k] = strength.check_stop(curve(series, r, looks[k].end), rule)
            return real[k].met

        for k in np.flatnonzero(proposed[:, r]):
            last = k + variant.consecutive - 1
            if last < len(looks) and all(met(j) for j in range(k, last + 1)):
                stop_mm[r] = looks[last].reached_mm
                state = real[last].state
                tau_cv[r] = state.tau_kpa
                break
    return Outcome(stop_mm, tau_cv, calls)


def agreement(series: Series, looks: list[LookStats], variants: list[Variant], rows: int
              ) -> tuple[int, int, float, float]:
    """(looks compared, disagreements, largest |difference| of the window mean, largest
    |difference| of the smoothed tau from analysis.shear_curve's) between the screen and
    strength.check_stop at every look of the first ``rows`` replicates; the smoothed tau
    against shear_curve's own at three cuts of the first replicate."""
    compared = wrong = 0
    worst = 0.0
    for variant in variants:
        for s in looks:
            guess = screen(s, variant.rule)
            for r in range(rows):
                check = strength.check_stop(curve(series, r, s.end), variant.rule)
                compared += 1
                wrong += int(bool(guess[r]) != check.met)
                if check.state is not None and s.mean is not None:
                    worst = max(worst, abs(check.state.tau_kpa - float(s.mean[r])))
    smooth = 0.0
    for s in (looks[9], looks[len(looks) // 2], looks[-1]):
        ours = curve(series, 0, s.end)["tau_smooth_kpa"].to_numpy()
        theirs = shipped_curve(series, 0, s.end)["tau_smooth_kpa"].to_numpy()
        smooth = max(smooth, float(np.max(np.abs(ours - theirs))))
    return compared, wrong, worst, smooth


# --------------------------------------------------------------------------- reporting


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    if n == 0:
        return math.nan, math.nan
    ci = stats.binomtest(k, n).proportion_ci(level, method="exact")
    return float(ci.low), float(ci.high)


def verdict(k: int, n: int) -> str:
    """Against the target (false stops in at most 1 - TARGET of the stops)."""
    if n == 0:
        return "no stops"
    low, high = clopper_pearson(k, n)
    if high <= 1 - TARGET:
        return "meets"
    if low > 1 - TARGET:
        return "fails"
    return "undecided"


def summarise(outcome: Outcome, truth: float, horizon: float) -> dict:
    stopped = np.isfinite(outcome.stop_mm) & (outcome.stop_mm <= horizon + 1e-9)
    n, k_stop = len(stopped), int(stopped.sum())
    false = np.abs(outcome.tau_cv[stopped] - truth) > ACCURACY * truth
    k_false = int(false.sum())
    low, high = clopper_pearson(k_false, k_stop)
    return {"stop share": f"{k_stop / n:.3f} ({k_stop}/{n})",
            "mean stop mm": f"{np.mean(outcome.stop_mm[stopped]):.1f}" if k_stop else "",
            "false stops": f"{k_false}/{k_stop}" if k_stop else "0/0",
            "false-stop rate [95 % CP]": (f"{k_false / k_stop:.3f} [{low:.3f}, {high:.3f}]"
                                          if k_stop else ""),
            "target": verdict(k_false, k_stop)}


def markdown(frame: pd.DataFrame) -> str:
    lines = ["| " + " | ".join(frame.columns) + " |",
             "| " + " | ".join("---" for _ in frame.columns) + " |"]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines)


# --------------------------------------------------------------------------- reachable


def reachable(noise: Noise, cv: float, spacing_mm: float, rule: strength.StopRule,
              reached_mm: float, replicates: int, rng: np.random.Generator) -> dict:
    """On the stationary plateau, the critical-state window of a shear of ``reached_mm``:
    the tolerance of the trend test (|change| + q SE over the mean) and the precision
    (SE / mean) that a window passes with probability 0.5 and 0.9 (their quantiles), and
    the true SD of the window's mean."""
    n = int(round(rule.window_mm(reached_mm) / spacing_mm)) + 1
    x = np.arange(n) * spacing_mm
    model = calibration.Model(MODEL, noise.tau_mm / spacing_mm)
    parts = []
    for chunk in np.array_split(np.arange(replicates), max(1, replicates // 500)):
        y = 1.0 + cv * model.noise(len(chunk), n, rng)
        parts.append((*window.batch_means(y, window.BATCHES)[:2],
                      *window.batch_change(x, y, window.TREND_BATCHES, rule.trend_confidence)))
    mean, se, change, change_se = (np.concatenate([p[i] for p in parts]) for i in range(4))
    q = parts[0][4]
    needed = (np.abs(change) + q * change_se) / np.abs(mean)
    precision = se / np.abs(mean)
    return {"shear mm": reached_mm, "window mm": rule.window_mm(reached_mm),
            "true n/tau_int": (n * spacing_mm) / noise.tau_mm,
            "trend tolerance p50": float(np.quantile(needed, 0.5)),
            "trend tolerance p90": float(np.quantile(needed, 0.9)),
            "SE/mean p50": float(np.quantile(precision, 0.5)),
            "SE/mean p90": float(np.quantile(precision, 0.9)),
            "true SD of the mean": float(np.std(mean)),
            "P(|mean - truth| <= 5 %)": float(np.mean(np.abs(mean - 1.0) <= ACCURACY))}


def white_pass_rate(sigma_change: float, tolerance: float, q: float, drift: float = 0.0) -> float:
    """P(|c| + q s <= tolerance) for c ~ N(drift, sigma^2) and s^2 = sigma^2 chi2_2 / 2
    independent of it: the trend test on four independent batch means (white noise)."""
    def integrand(v):
        room = tolerance - q * sigma_change * math.sqrt(v / 2)
        if room <= 0:
            return 0.0
        inside = stats.norm.cdf((room - drift) / sigma_change) - stats.norm.cdf((-room - drift) / sigma_change)
        return inside * stats.chi2.pdf(v, 2)
    upper = 2 * (tolerance / (q * sigma_change)) ** 2
    return float(integrate.quad(integrand, 0, upper)[0])


# --------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=200, help="series a scenario and noise")
    parser.add_argument("--check-replicates", type=int, default=2,
                        help="replicates whose every look is checked by check_stop against the screen")
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    started = time.process_time()
    rng = np.random.default_rng(args.seed)
    argv_text = " ".join(sys.argv[1:]) if argv is None else " ".join(argv)
    print(f"$ python bench/stop_rule_simulation.py {argv_text}".rstrip())
    print()
    spacing = sample_spacing_mm(CASE)
    print(f"Sampling: {spacing * 1e3:.3g} um of shear a record ({CASE.relative_to(ROOT)}: "
          f"record_every_steps x dt x V); the quick case records every "
          f"{sample_spacing_mm(QUICK) * 1e3:.3g} um ({QUICK.relative_to(ROOT)}). Series to "
          f"{LIMIT_MM:g} mm: {int(round(LIMIT_MM / spacing)) + 1} samples.")
    noise = fitted_noise(spacing, rng)
    print("Noise of the plateau, from the committed windows and the coverage study:")
    for line in noise.lines:
        print(line)
    d50 = load_case(CASE).d50_m
    shipped = strength.StopRule.from_shear_table(ShearTable(), d50)
    print(f"- noise model {MODEL} (calibration.Model, white share "
          f"{calibration.ARMA_WHITE_SHARE:g}); d50 {d50 * 1e3:g} mm; tau_inf {TAU_INF_KPA:g} kPa")
    print(f"- shipped rule ([shear] defaults): {shipped.to_dict()}, trend_confidence "
          f"{shipped.trend_confidence:g}; looks every {ShearTable().segment_m * 1e3:g} mm "
          f"to {LIMIT_MM:g} mm")
    print(f"- {args.replicates} series per scenario and noise level, seed {args.seed}")
    print()

    # the tolerances reachable at the full-size noise
    rows = [reachable(noise, noise.cv, spacing, shipped, mm, 4000, rng) for mm in (10.0, 15.0, 30.0)]
    table = pd.DataFrame(rows)
    print(f"## Reachable tolerances on a stationary plateau at the full-size noise "
          f"(scatter {noise.cv:g}, 4000 windows)\n")
    print(markdown(table.map(lambda v: f"{v:.3g}" if isinstance(v, float) else v)))
    at15 = rows[1]
    # four batches of n/4 samples: each mean's SD is scatter sqrt(4 / (n/tau_int)); the
    # line through four equally spaced points changes across them by 4/sqrt(5) of that
    sigma_c = 4 / math.sqrt(5) * noise.cv * math.sqrt(4 / at15["true n/tau_int"])
    q90 = float(stats.t.ppf(0.95, window.TREND_BATCHES - 2))
    white = {tol: white_pass_rate(sigma_c, tol, q90) for tol in (0.05, 0.10, 0.20, 0.30, 0.50)}
    print(f"\nThe same from four independent batch means (white-noise batches, SE of the change "
          f"4/sqrt(5) x scatter x sqrt(4 / (n/tau_int)) = {sigma_c:.3f} at 15 mm): P(trend "
          f"passes) at "
          + ", ".join(f"+-{t:.0%}: {p:.3f}" for t, p in white.items()) + ".")
    n_needed = (stats.norm.ppf(0.5 + TARGET / 2) * noise.cv / ACCURACY) ** 2
    print(f"A stationary window's mean lies within {ACCURACY:.0%} of the truth with "
          f"{TARGET:.0%} probability only from n/tau_int = (z x scatter / 5 %)^2 = "
          f"{n_needed:.1f}, a window of {n_needed * noise.tau_mm:.1f} mm: a shear of "
          f"{n_needed * noise.tau_mm / shipped.window_fraction:.1f} mm under window_fraction "
          f"{shipped.window_fraction:g}.\n")

    tol50 = math.ceil(at15["trend tolerance p50"] * 20) / 20     # rounded up to 5 %
    se90 = math.ceil(at15["SE/mean p90"] * 200) / 200            # rounded up to 0.5 %
    loose = dataclasses.replace(shipped, tau_trend=tol50, tau_se_fraction=se90)
    looks_to_15 = int(round((15.0 - loose.min_distance_m * 1e3) / (ShearTable().segment_m * 1e3))) + 1
    split = 1 - (1 - shipped.trend_confidence) / looks_to_15
    late = dataclasses.replace(loose, min_distance_m=0.012)
    variants = [
        Variant("shipped", shipped, 1, "the defaults"),
        Variant(f"reachable: trend {tol50:.0%}, SE {se90:.1%}", loose, 1,
                f"tau_trend = {tol50:g}, tau_se_fraction = {se90:g}"),
        Variant("reachable, two consecutive looks", loose, 2, "none (a replay rule)"),
        Variant(f"reachable, trend error split over {looks_to_15} looks", with_confidence(loose, split), 1,
                f"none (trend_confidence {split:.4f} is a class constant)"),
        Variant("reachable, first look at 12 mm", late, 1,
                f"as reachable, min_distance_m = 0.012"),
        Variant("reachable, 12 mm, two consecutive looks", late, 2, "as above, and a replay rule"),
    ]
    print("## Rules replayed\n")
    print(markdown(pd.DataFrame([{"rule": v.name, "[shear] settings": v.shear_table,
                                  "tau_trend": v.rule.tau_trend,
                                  "tau_se_fraction": v.rule.tau_se_fraction,
                                  "min_distance mm": v.rule.min_distance_m * 1e3,
                                  "trend_confidence": f"{v.rule.trend_confidence:.4g}",
                                  "looks in a row": v.consecutive} for v in variants])))
    print()

    reports = []
    checks = []
    calls = 0
    look_mm = np.arange(1, int(round(LIMIT_MM / 0.5)) + 1) * ShearTable().segment_m * 1e3
    for cv in (noise.cv, 0.03):
        for scenario in SCENARIOS:
            series = make_series(scenario, noise, cv, args.replicates, spacing, rng)
            looks = [look_stats(series, float(mm), shipped) for mm in look_mm]
            for variant in variants:
                outcome = replay(series, looks, variant)
                calls += outcome.real_calls
                for horizon in HORIZONS_MM:
                    reports.append({"noise": f"{cv:g}", "scenario": scenario.name,
                                    "long-run mean kPa": f"{series.truth:.1f}",
                                    "rule": variant.name, "by mm": f"{horizon:g}",
                                    **summarise(outcome, series.truth, horizon)})
            checks.append(agreement(series, looks, [variants[0], variants[1]], args.check_replicates))
            print(f"simulated: scatter {cv:g}, {scenario.name}", file=sys.stderr, flush=True)
    frame = pd.DataFrame(reports)
    for cv in frame["noise"].unique():
        label = "the full-size windows" if float(cv) == noise.cv else "a quiet window (sensitivity)"
        print(f"## Scatter {cv} ({label})\n")
        part = frame[frame["noise"] == cv].drop(columns="noise")
        print(markdown(part))
        print()
    compared = sum(c[0] for c in checks)
    wrong = sum(c[1] for c in checks)
    worst = max(c[2] for c in checks)
    smooth = max(c[3] for c in checks)
    print(f"Screen against strength.check_stop at every look of {args.check_replicates} "
          f"replicates a scenario and noise, for the shipped and the reachable rule: "
          f"{compared} looks, {wrong} disagreements, window means equal to "
          f"{worst:.1e} kPa; the smoothed tau equal to analysis.shear_curve's on the same "
          f"cut record to {smooth:.1e} kPa. Every stop above was decided by check_stop "
          f"({calls} calls).")
    print(f"\nA false stop: tau_cv at the stop more than {ACCURACY:.0%} from the long-run mean "
          f"(the noiseless curve's mean over {LONG_RUN_MM[0]:g}-{LONG_RUN_MM[1]:g} mm). "
          f"'target': the 95 % Clopper-Pearson interval of the false-stop rate below "
          f"{1 - TARGET:.0%} (meets), above it (fails), or straddling it (undecided).")
    print(f"CPU time {time.process_time() - started:.0f} s.")
    return 0
