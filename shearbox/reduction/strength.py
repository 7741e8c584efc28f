"""Strength of one shear test from its curve: the stop rule, the critical state with its
standard error, a distinct peak or none, and the test's strength state.

Pure functions on the curve of :func:`shearbox.reduction.analysis.shear_curve` (columns disp_mm,
tau_kpa, tau_smooth_kpa, dh_mm, dh_smooth_mm); they read and write no files. The rules
and their reasons are in docs/analysis.md ("Stop rule", "Critical state", "Distinct
peak", "No steady strength").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd

from shearbox.reduction.window import VALID_N_EFFECTIVE, WindowChange, WindowMean, window_change, window_mean

#: a distinct peak stands above the critical-state mean by more than this many standard
#: deviations of the smoothed tau inside the critical-state window (the plateau's noise)
PEAK_NOISE_FACTOR = 2.0
#: a plate that falls (a tau that falls) by more than this many times the stop rule's
#: tolerance over the critical-state window "keeps sinking" ("keeps falling"): a
#: contracting specimen that is merely unfinished changes less; a law without static
#: friction creeps under the plate at a speed, not a strain
SINKING_FACTOR = 3.0


@dataclass(frozen=True)
class StopRule:
    """The stop rule's parameters (SI lengths; docs/analysis.md, "Stop rule").

    Met when (1) the shear has reached ``min_distance_m``; (2) over the last
    ``post_peak_m`` the smoothed tau set no new maximum more than ``tau_trend`` above the
    largest one before (the peak, if any, has been passed);
    (3) over the critical-state window -- the last ``window_fraction`` of the shear, at
    least ``window_m`` -- the two-sided ``trend_confidence`` (90 %) interval of tau's
    least-squares change lies within +-``tau_trend`` x its mean (so a change of that
    size is excluded at one-sided 95 %), the standard error of the mean tau is within
    ``tau_se_fraction`` of it, the window holds at least ``window.VALID_N_EFFECTIVE``
    effective samples (where the interval of its mean was measured to hold), and the
    change of the plate height is within ``height_trend_d50`` d50.

    ``trend_confidence`` is a class constant, not a field: the records of earlier tests
    (test.json's ``stop_rule``) hold the fields only."""

    #: two-sided confidence of the interval of tau's change that must lie within the
    #: tolerance (90 %: a change of ``tau_trend`` is excluded at one-sided 95 %)
    trend_confidence: ClassVar[float] = 0.90

    min_distance_m: float
    post_peak_m: float
    window_fraction: float
    window_m: float
    tau_trend: float
    tau_se_fraction: float
    height_trend_d50: float
    d50_m: float

    @staticmethod
    def from_shear_table(shear, d50_m: float) -> "StopRule":
        return StopRule(min_distance_m=shear.min_distance_m, post_peak_m=shear.post_peak_m,
                        window_fraction=shear.window_fraction, window_m=shear.window_m,
                        tau_trend=shear.tau_trend, tau_se_fraction=shear.tau_se_fraction,
                        height_trend_d50=shear.height_trend_d50, d50_m=d50_m)

    @staticmethod
    def from_record(record: dict) -> "StopRule":
        """From test.json's ``stop_rule`` (written by shearbox.run.study.test_record)."""
        return StopRule(**record["stop_rule"])

    def to_dict(self) -> dict:
        return asdict(self)

    def window_mm(self, reached_mm: float) -> float:
        """The critical-state window's length at a shear of ``reached_mm``."""
        return max(self.window_fraction * reached_mm, self.window_m * 1e3)


def least_squares_change(x: np.ndarray, y: np.ndarray) -> float:
    """The change of the least-squares line y = a + b x across the span of x: b (x_max - x_min)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 4:
        return math.nan
    dx = x - x.mean()
    sxx = float(dx @ dx)
    if sxx == 0:
        return math.nan
    return float(dx @ (y - y.mean())) / sxx * float(x.max() - x.min())


def trend(x: np.ndarray, y: np.ndarray, confidence: float = 0.90) -> WindowChange:
    """The change of the least-squares line y = a + b x across the span of x, with its
    batch-means interval at ``confidence`` (:func:`shearbox.reduction.window.window_change`), so
    that correlated noise is not read as a trend, nor a trend hidden by it."""
    return window_change(x, y, confidence)


def mean_with_error(samples: np.ndarray, confidence: float = 0.95) -> WindowMean:
    """The mean of an autocorrelated series with its batch-means interval, standard
    error and effective sample size (:func:`shearbox.reduction.window.window_mean`)."""
    return window_mean(samples, confidence)


@dataclass
class CriticalState:
    """The critical-state window of a shear: tau's mean with its interval, its trends."""

    start_mm: float
    end_mm: float
    tau_kpa: float
    tau_se_kpa: float
    n_effective: float
    tau_change_kpa: float         # least-squares change of tau over the window
    tau_change_se_kpa: float      # and its standard error
    height_change_mm: float       # least-squares change of the plate height over the window
    tau_smooth_sd_kpa: float      # the plateau's noise: SD of the smoothed tau in the window
    tau_smooth_max_kpa: float     # the largest smoothed tau in the window
    tau_low_kpa: float = math.nan           # the 95 % interval of the mean tau
    tau_high_kpa: float = math.nan
    valid: bool = False                     # n_effective within the interval's valid range
    tau_change_low_kpa: float = math.nan    # the trend_confidence interval of the change
    tau_change_high_kpa: float = math.nan


def critical_state(curve: pd.DataFrame, rule: StopRule) -> CriticalState | None:
    """The critical-state window of a curve (:meth:`StopRule.window_mm`); None when the
    curve is shorter than the window."""
    if len(curve) < 4:
        return None
    d = curve["disp_mm"].to_numpy(float)
    end = float(d[-1])
    start = end - rule.window_mm(end)
    if start < float(d[0]):
        return None
    w = curve[d >= start]
    mean = mean_with_error(w["tau_kpa"].to_numpy(float))
    change = trend(w["disp_mm"], w["tau_kpa"], rule.trend_confidence)
    return CriticalState(
        start_mm=start, end_mm=end, tau_kpa=mean.mean, tau_se_kpa=mean.standard_error,
        n_effective=mean.n_effective, tau_change_kpa=change.change,
        tau_change_se_kpa=change.standard_error,
        height_change_mm=least_squares_change(w["disp_mm"], w["dh_mm"]),
        tau_smooth_sd_kpa=float(np.std(w["tau_smooth_kpa"].to_numpy(float), ddof=1)),
        tau_smooth_max_kpa=float(np.max(w["tau_smooth_kpa"].to_numpy(float))),
        tau_low_kpa=mean.low, tau_high_kpa=mean.high, valid=mean.valid,
        tau_change_low_kpa=change.low, tau_change_high_kpa=change.high,
    )


#: what the interval of tau's change says against the tolerance (:func:`trend_verdict`)
WITHIN, BEYOND, UNDECIDED = "within", "beyond", "undecided"


def trend_verdict(state: CriticalState, rule: StopRule) -> str:
    """WITHIN: the interval of tau's change lies inside +-tau_trend x the mean (a change
    of the tolerance is excluded); BEYOND: it lies wholly outside (a change larger than
    the tolerance is shown: the window is not yet the critical state); UNDECIDED: it
    straddles a bound, or cannot be computed -- the window is too noisy to tell."""
    limit = rule.tau_trend * abs(state.tau_kpa)
    low, high = state.tau_change_low_kpa, state.tau_change_high_kpa
    if not (math.isfinite(low) and math.isfinite(high) and math.isfinite(limit)):
        return UNDECIDED
    if -limit <= low and high <= limit:
        return WITHIN
    if low > limit or high < -limit:
        return BEYOND
    return UNDECIDED


@dataclass
class StopCheck:
    """Whether the stop rule is met on a curve, and what is still missing."""

    met: bool
    missing: list[str] = field(default_factory=list)
    peak_mm: float = math.nan         # where the smoothed tau reached its maximum
    state: CriticalState | None = None
    # the criteria of precision that are missing, as one entry of ``missing``: the window
    # mean's standard error, its effective sample size, a trend too noisy to exclude
    imprecise: str | None = None

    def reason(self) -> str:
        return "stop rule met" if self.met else "; ".join(self.missing)

    @property
    def only_precision_missing(self) -> bool:
        """Every criterion met but precision: no peak ahead, no trend in tau shown beyond
        the tolerance, none in the height; only the window is too noisy to say more."""
        return (not self.met) and self.imprecise is not None and self.missing == [self.imprecise]


def check_stop(curve: pd.DataFrame, rule: StopRule) -> StopCheck:
    """The stop rule (see :class:`StopRule`) on the curve of the shear so far."""
    if len(curve) < 3:
        return StopCheck(False, ["too few samples"])
    d = curve["disp_mm"].to_numpy(float)
    reached = float(d[-1])
    smooth = curve["tau_smooth_kpa"].to_numpy(float)
    peak_index = int(np.nanargmax(smooth))
    peak_mm = float(d[peak_index])
    missing = []
    imprecise = None
    if reached < rule.min_distance_m * 1e3:
        missing.append(f"shear {reached:.3g} mm below min_distance {rule.min_distance_m * 1e3:.3g} mm")
    # the peak is passed when the last post_peak_m set no new maximum of the smoothed tau
    # more than tau_trend above the one before (noise on a plateau renews the maximum by
    # a little, for ever; a rising curve by more)
    recent = d > reached - rule.post_peak_m * 1e3
    before = smooth[~recent]
    if len(before) == 0 or d[0] > reached - rule.post_peak_m * 1e3:
        missing.append(f"shear {reached:.3g} mm shorter than post_peak {rule.post_peak_m * 1e3:.3g} mm")
    else:
        old_max, new_max = float(np.nanmax(before)), float(np.nanmax(smooth[recent]))
        if new_max > old_max + rule.tau_trend * abs(old_max):
            missing.append(f"the smoothed tau rose to a new maximum {new_max:.3g} kPa at "
                           f"{peak_mm:.3g} mm within the last {rule.post_peak_m * 1e3:.3g} mm "
                           f"(more than {rule.tau_trend:.0%} above the {old_max:.3g} kPa before)")
    state = critical_state(curve, rule)
    if state is None:
        missing.append("no complete critical-state window yet")
    else:
        precision = []
        tau_limit = rule.tau_trend * abs(state.tau_kpa)
        verdict = trend_verdict(state, rule)
        interval = (f"{state.tau_change_kpa:+.3g} kPa over the window ({rule.trend_confidence:.0%} "
                    f"interval {state.tau_change_low_kpa:+.3g} to {state.tau_change_high_kpa:+.3g})")
        if verdict == BEYOND:
            missing.append(f"tau changes by {interval}, beyond the tolerance "
                           f"+-{tau_limit:.3g} kPa")
        elif verdict == UNDECIDED:
            precision.append(f"tau's change, {interval}, is not yet shown within "
                             f"+-{tau_limit:.3g} kPa")
        se_limit = rule.tau_se_fraction * abs(state.tau_kpa)
        if not state.tau_se_kpa <= se_limit:
            precision.append(f"the window's mean tau {state.tau_kpa:.3g} ± {state.tau_se_kpa:.2g} kPa "
                             f"is not yet precise to {rule.tau_se_fraction:.0%}")
        if not state.valid:
            precision.append(f"the window holds {state.n_effective:.3g} effective samples, fewer "
                             f"than the {VALID_N_EFFECTIVE:g} at which its interval holds")
        if precision:
            imprecise = "; ".join(precision)
            missing.append(imprecise)
        h_limit = rule.height_trend_d50 * rule.d50_m * 1e3
        if not abs(state.height_change_mm) <= h_limit:
            missing.append(f"plate height changes by {state.height_change_mm:+.3g} mm over "
                           f"the window (limit {h_limit:.3g} mm)")
    return StopCheck(not missing, missing, peak_mm, state, imprecise)


# --------------------------------------------------------------------------- strength
#: a test at the hard limit that missed only the precision target is the critical state if
#: its window mean's standard error is within this many times tau_se_fraction
PRECISION_ADMIT_FACTOR = 2.0

#: strength states of a test (results.csv column ``strength_state``)
CRITICAL_STATE = "critical_state"       # the stop rule was met
UNFINISHED = "unfinished"               # the hard limit came first: flagged
NO_STEADY_STRENGTH = "no_steady_strength"
#: how the reason of a critical state admitted at the hard limit though too noisy for the
#: stop rule begins (the report lists these tests among its warnings)
IMPRECISE_REASON = "critical state at the hard limit, less precise than the stop rule asks: "


@dataclass
class Strength:
    """A test's strength: tau_f, whether it is a distinct peak, and the critical state."""

    state: str
    reason: str
    tau_f_kpa: float = math.nan
    distinct_peak: bool = False
    tau_peak_kpa: float = math.nan
    disp_at_peak_mm: float = math.nan
    critical: CriticalState | None = None


def no_steady_strength(check: StopCheck, rule: StopRule) -> str | None:
    """Why a finished shear has no steady strength, or None.

    - tau does not settle to a positive plateau: the critical-state mean is not above
      twice its standard error;
    - the plate keeps sinking: over the last window it fell by more than SINKING_FACTOR
      times the stop rule's height tolerance;
    - tau keeps falling: over the last window it fell by more than SINKING_FACTOR times
      the stop rule's tolerance (the whole interval of the change below it), to a fitted
      value at the window's end that is no longer above twice the mean's standard error
      (a fall that leaves a clear strength is a softening specimen that is unfinished).
    """
    state = check.state
    if state is None:
        return "the shear is shorter than one critical-state window"
    reasons = []
    if not state.tau_kpa > 2 * (state.tau_se_kpa if math.isfinite(state.tau_se_kpa) else 0.0):
        reasons.append(f"tau does not settle to a positive plateau (mean {state.tau_kpa:.3g} "
                       f"± {state.tau_se_kpa:.2g} kPa over {state.start_mm:.3g}-{state.end_mm:.3g} mm)")
    if state.height_change_mm < -SINKING_FACTOR * rule.height_trend_d50 * rule.d50_m * 1e3:
        reasons.append(f"the plate keeps sinking ({state.height_change_mm:+.3g} mm over "
                       f"{state.start_mm:.3g}-{state.end_mm:.3g} mm of shear)")
    tau_limit = rule.tau_trend * abs(state.tau_kpa)
    # falling to nothing, not merely softening: a fall shown beyond SINKING_FACTOR times
    # the tolerance (the whole interval of the change below it), to a fitted tau at the
    # window's end (mean + half the change) that is no longer above twice the mean's error
    # (a spring-law specimen whose tau fell from 127 to 88 kPa across one window is
    # unfinished, not strengthless)
    tau_at_end = state.tau_kpa + 0.5 * state.tau_change_kpa
    error = state.tau_se_kpa if math.isfinite(state.tau_se_kpa) else 0.0
    if (state.tau_change_high_kpa < -SINKING_FACTOR * tau_limit and state.tau_kpa > 0
            and not tau_at_end > 2 * error):
        reasons.append(f"tau keeps falling ({state.tau_change_kpa:+.3g} kPa over "
                       f"{state.start_mm:.3g}-{state.end_mm:.3g} mm, to about "
                       f"{tau_at_end:.3g} kPa at its end)")
    return "; ".join(reasons) or None


def strength(curve: pd.DataFrame, rule: StopRule) -> Strength:
    """The strength of a finished shear (see docs/analysis.md).

    tau_f is the distinct peak where there is one: the largest smoothed tau, reached
    before the critical-state window, above every smoothed tau inside it and above the
    critical-state mean by more than PEAK_NOISE_FACTOR times the plateau's noise (the
    SD of the smoothed tau in the window); otherwise tau_f is the critical-state mean. A test without steady strength has no tau_f.

    The curve is that of a finished shear: a shear that did not meet the stop rule ended at
    the hard limit. It is in the critical state all the same when the only criteria it
    missed are of precision -- the standard error of the window's mean
    (``tau_se_fraction``), its effective sample size, a trend in tau neither excluded nor
    shown beyond the tolerance -- which say that the window is too noisy to tell more,
    not that it is biased, and its standard error is within PRECISION_ADMIT_FACTOR times
    the target; its reason says which were missed. Otherwise it is unfinished."""
    check = check_stop(curve, rule)
    if len(curve) < 3:
        return Strength(UNFINISHED, "too few samples")
    smooth = curve["tau_smooth_kpa"].to_numpy(float)
    peak_index = int(np.nanargmax(smooth))
    peak = float(smooth[peak_index])
    peak_mm = float(curve["disp_mm"].iloc[peak_index])
    result = Strength(UNFINISHED, check.reason(), tau_peak_kpa=peak, disp_at_peak_mm=peak_mm,
                      critical=check.state)
    why_not = no_steady_strength(check, rule)
    if why_not is not None:
        result.state, result.reason = NO_STEADY_STRENGTH, why_not
        return result
    state = check.state
    assert state is not None
    noise = state.tau_smooth_sd_kpa if math.isfinite(state.tau_smooth_sd_kpa) else 0.0
    result.distinct_peak = bool(peak_mm < state.start_mm
                                and peak > state.tau_smooth_max_kpa
                                and peak - state.tau_kpa > PEAK_NOISE_FACTOR * noise)
    result.tau_f_kpa = peak if result.distinct_peak else state.tau_kpa
    if check.met:
        result.state, result.reason = CRITICAL_STATE, "stop rule met"
    elif (check.only_precision_missing and state.tau_se_kpa
          <= PRECISION_ADMIT_FACTOR * rule.tau_se_fraction * abs(state.tau_kpa)):
        # a precision target, not a sign of bias: the window is the critical state and its
        # mean enters the (unweighted) fits, if known to within twice the target
        # (docs/analysis.md)
        result.state = CRITICAL_STATE
        result.reason = IMPRECISE_REASON + check.imprecise
    else:
        result.state = UNFINISHED
        result.reason = "hard limit reached before the stop rule was met: " + check.reason()
    return result


def replay_stop_rule(curve: pd.DataFrame, rule: StopRule, segment_mm: float,
                     limit_mm: float, consecutive: int = 1) -> tuple[float, float]:
    """Where the rule, checked after every segment as a run checks it, is first met at
    ``consecutive`` looks in a row (NaN where that never happens by ``limit_mm``), and the
    tau_cv of the last of those looks."""
    end = min(float(curve["disp_mm"].iloc[-1]), limit_mm)
    in_a_row = 0
    for stop in np.arange(segment_mm, end + 1e-9, segment_mm):
        part = curve[curve["disp_mm"] <= stop + 1e-9]
        in_a_row = in_a_row + 1 if check_stop(part, rule).met else 0
        if in_a_row == consecutive:
            found = strength(part, rule)
            tau_cv = found.critical.tau_kpa if found.critical else math.nan
            return float(stop), tau_cv
    return math.nan, math.nan
