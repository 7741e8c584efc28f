"""The statistics of a study, one rule each: eq. (10) fits, which tests and which
specimens enter a friction angle, the interval of φ across specimens, paired differences
(the same specimen under two settings) and rate-law fits (φ against shear velocity).

Why one module: these rules grew in three places (phi.csv, and two bench scripts), each
with its own idea of which specimen is "complete"; a figure quoted in docs/ then depended
on which script printed it. Everything here takes DataFrames (results.csv's columns) and
returns numbers or DataFrames; it reads and writes no file. The rules and their reasons
are in docs/analysis.md ("Statistics across specimens").
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass
from typing import Callable, Iterable, Sequence

import numpy as np
import pandas as pd
from scipy import stats

from shearbox.reduction import strength

# --------------------------------------------------------------------------- eq. (10) fits


@dataclass(frozen=True)
class Fit:
    """tau = c + slope sigma, with standard errors (NaN where no degrees of freedom)."""

    slope: float
    slope_se: float
    intercept: float
    intercept_se: float
    n: int

    @property
    def phi_deg(self) -> float:
        return math.degrees(math.atan(self.slope)) if math.isfinite(self.slope) else math.nan

    @property
    def phi_se_deg(self) -> float:
        """SE of phi = atan(slope) by the delta method: d(phi)/d(slope) = 1 / (1 + slope²)."""
        return math.degrees(self.slope_se / (1 + self.slope ** 2))


NO_FIT = Fit(math.nan, math.nan, math.nan, math.nan, 0)


def fit_through_origin(sigma, tau) -> Fit:
    """Least squares tau = slope sigma (c = 0): slope = Σστ / Σσ², SE² = s² / Σσ² with
    s² = Σ residual² / (n - 1)."""
    sigma, tau = np.asarray(sigma, float), np.asarray(tau, float)
    n = len(sigma)
    sxx = float(sigma @ sigma)
    if n == 0 or sxx == 0:
        return NO_FIT
    slope = float(sigma @ tau) / sxx
    se = math.nan
    if n > 1:
        residual = tau - slope * sigma
        se = math.sqrt(float(residual @ residual) / (n - 1) / sxx)
    return Fit(slope, se, 0.0, 0.0, n)


def proportional_noise_factor(sigma) -> float:
    """How far a through-origin slope wanders when every tau wanders independently by the
    same share of itself: with tau_i = slope sigma_i (1 + e_i), var(e_i) = c², the slope's
    SD is slope c √(Σσ⁴) / Σσ², so this factor (free of σ's unit) compares two sets of
    loads: the ratio of two sets' factors is the ratio of their φ's SDs."""
    sigma = np.asarray(sigma, float)
    return math.sqrt(float(np.sum(sigma ** 4))) / float(np.sum(sigma ** 2))


def fit_free_intercept(sigma, tau) -> Fit:
    """Ordinary least squares tau = c + slope sigma, SEs with s² = Σ residual² / (n - 2)."""
    sigma, tau = np.asarray(sigma, float), np.asarray(tau, float)
    n = len(sigma)
    if n < 2:
        return NO_FIT
    dx = sigma - sigma.mean()
    sxx = float(dx @ dx)
    if sxx == 0:
        return NO_FIT
    slope = float(dx @ (tau - tau.mean())) / sxx
    intercept = float(tau.mean() - slope * sigma.mean())
    slope_se = intercept_se = math.nan
    if n > 2:
        residual = tau - intercept - slope * sigma
        s2 = float(residual @ residual) / (n - 2)
        slope_se = math.sqrt(s2 / sxx)
        intercept_se = math.sqrt(s2 * (1 / n + sigma.mean() ** 2 / sxx))
    return Fit(slope, slope_se, intercept, intercept_se, n)


# --------------------------------------------------------------------------- intervals


@dataclass(frozen=True)
class Interval:
    """Mean of n values with its two-sided t-interval: mean ± t(n−1) sd/√n. With one
    value the sd and the interval are NaN; with none, everything is."""

    n: int
    mean: float
    sd: float
    low: float
    high: float
    level: float

    def to_dict(self) -> dict:
        return asdict(self)


def mean_interval(values: Iterable[float], level: float = 0.95) -> Interval:
    """The t-interval of the mean of ``values`` (NaNs dropped): the figure quoted for φ
    across specimens, because the specimens are the independent repeats (one specimen's
    own fit error misses its realisation, docs/analysis.md)."""
    if not 0 < level < 1:
        raise ValueError(f"confidence level must be in (0, 1), got {level}")
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], float)
    if len(x) == 0:
        return Interval(0, math.nan, math.nan, math.nan, math.nan, level)
    mean = float(x.mean())
    if len(x) < 2:
        return Interval(1, mean, math.nan, math.nan, math.nan, level)
    sd = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2, len(x) - 1)) * sd / math.sqrt(len(x))
    return Interval(len(x), mean, sd, mean - half, mean + half, level)


def sd_interval(sum_of_squares: float, df: int, level: float = 0.95) -> tuple[float, float]:
    """The interval of an SD from its sum of squared deviations on ``df`` degrees of
    freedom, by the chi-squared law of a normal sample's variance (NaNs without df)."""
    if df < 1:
        return math.nan, math.nan
    tail = (1 - level) / 2
    return (math.sqrt(sum_of_squares / stats.chi2.ppf(1 - tail, df)),
            math.sqrt(sum_of_squares / stats.chi2.ppf(tail, df)))


@dataclass(frozen=True)
class PairedDifference:
    """a − b over pairs (one specimen under two settings): mean, sd, t-interval and the
    paired t-test's two-sided p (NaN when the differences do not vary or n < 2)."""

    n: int
    mean: float
    sd: float
    low: float
    high: float
    p: float
    level: float

    def to_dict(self) -> dict:
        return asdict(self)


def paired_difference(a: Sequence[float], b: Sequence[float],
                      level: float = 0.95) -> PairedDifference:
    """The paired difference a − b. Pairing takes the specimen-to-specimen spread out of
    the difference; a pair with a NaN on either side is dropped."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired values need equal lengths, got {len(a)} and {len(b)}")
    keep = np.isfinite(a) & np.isfinite(b)
    d = a[keep] - b[keep]
    interval = mean_interval(d, level)
    p = math.nan
    if len(d) >= 2 and interval.sd > 0:
        p = float(stats.ttest_rel(a[keep], b[keep]).pvalue)
    return PairedDifference(interval.n, interval.mean, interval.sd, interval.low,
                            interval.high, p, level)


#: equivalence margins, stated before any number they judge: two laws, two engines or two
#: wall settings are "the same" only within 1 degree of phi (a fifth of the spread of the
#: paper's two laws); a cheaper protocol stands for its reference only within 0.5 degree
#: (the precision the study asks of phi_cv)
MARGIN_SETTINGS_DEG = 1.0
MARGIN_PROTOCOL_DEG = 0.5


def equivalence_p(diff: PairedDifference, margin: float) -> float:
    """Two one-sided t-tests (TOST) of |a − b| < ``margin``: the larger of the two p; NaN
    where the differences do not vary or n < 2."""
    if diff.n < 2 or not diff.sd > 0:
        return math.nan
    return tost_p(diff.mean, diff.sd / math.sqrt(diff.n), diff.n - 1, margin)


def tost_p(mean: float, se: float, df: float, margin: float) -> float:
    """TOST's p for an estimate ``mean`` with standard error ``se`` on ``df`` degrees of
    freedom (Student's t): the larger of the two one-sided p; NaN where se is not > 0."""
    if not se > 0:
        return math.nan
    above_lower = stats.t.sf((mean + margin) / se, df)   # H0: mean <= -margin
    below_upper = stats.t.cdf((mean - margin) / se, df)  # H0: mean >= +margin
    return float(max(above_lower, below_upper))


def verdict(diff: PairedDifference, margin: float) -> str:
    """The one wording of a difference: "resolved" when its interval (at its level)
    excludes zero; "the same" when the equivalence test against ``margin`` passes at
    1 − level; otherwise "not resolved"."""
    return wording(diff.low, diff.high, equivalence_p(diff, margin), diff.level)


def wording(low: float, high: float, p_equivalence: float, level: float) -> str:
    """verdict's words from an interval at ``level`` and a TOST p: "resolved" when the
    interval excludes zero, "the same" when p < 1 − level, else "not resolved"."""
    if math.isfinite(low) and math.isfinite(high) and (low > 0 or high < 0):
        return "resolved"
    if math.isfinite(p_equivalence) and p_equivalence < 1 - level:
        return "the same"
    return "not resolved"


def welch(a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    """Welch's t statistic and two-sided p of mean(a) − mean(b) (unequal variances):
    for groups that are not the same specimens (two particle counts)."""
    test = stats.ttest_ind(np.asarray(a, float), np.asarray(b, float), equal_var=False)
    return float(test.statistic), float(test.pvalue)


# --------------------------------------------------------------------------- which tests


#: which tests may enter a friction angle (``admit`` below)
ADMIT = ("critical_state", "finished", "any")


def usable(results: pd.DataFrame, admit: str = "critical_state",
           value: str = "tau_f_kpa", by: Sequence[str] = ()) -> pd.Series:
    """Whether each test (row of results.csv) may enter a friction angle.

    ``admit``:
    - ``"critical_state"`` (default, phi.csv's): the shear is complete and its stop rule
      found the critical state;
    - ``"finished"``: the shear is complete (the stop rule met, or the hard limit reached
      with an intact series): what the superseded fixed-length 3 mm studies need, whose
      tests never reach the rule's minimum distance;
    - ``"any"``: incomplete tests too (``--include-incomplete``; a partial curve's peak
      is a lower bound).
    Whatever ``admit`` says, a test without steady strength never enters, nor one whose
    ``value`` is not a finite number, nor any test of a specimen that has no steady
    strength under the same law at some load: a specimen whose τ does not settle at one
    load has no envelope, and the loads where it happened to settle would fit it one
    (a single 400 kPa test of the distance law gave 31.6°). ``by``: the columns that tell
    the pooled series apart (the compared settings, a series label); a specimen without
    steady strength in one series says nothing of it in another."""
    if admit not in ADMIT:
        raise ValueError(f"admit must be one of {', '.join(ADMIT)}, got {admit!r}")
    state = results["strength_state"].astype(str) if "strength_state" in results \
        else pd.Series("", index=results.index)
    finite = np.isfinite(pd.to_numeric(results[value], errors="coerce").to_numpy(float))
    keep = pd.Series(finite, index=results.index) & ~of_strengthless_specimen(results, by)
    complete = results["complete"].astype(bool)
    if admit == "critical_state":
        keep &= complete & (state == strength.CRITICAL_STATE)
    elif admit == "finished":
        keep &= complete
    return keep


# --------------------------------------------------------------------------- per specimen


def of_strengthless_specimen(results: pd.DataFrame, by: Sequence[str] = ()) -> pd.Series:
    """Whether each test is without steady strength or belongs to a specimen that, under
    the same law and in the same series, has no steady strength at some load (see
    :func:`usable`). A series is a value of every column of ``by`` (for pooled folders:
    each case key in which they differ), so a test at 15 mm/s without steady strength
    removes its specimen from the 15 mm/s envelope only, not from the 5 mm/s one."""
    state = results["strength_state"].astype(str) if "strength_state" in results \
        else pd.Series("", index=results.index)
    strengthless = state == strength.NO_STEADY_STRENGTH
    if not strengthless.any() or not {"n_particles", "seed"} <= set(results.columns):
        return strengthless
    group = specimen_key(results)
    for column in ["law", *by]:
        if column in results.columns and column not in ("n_particles", "seed"):
            group = results[column].astype(str) + "/" + group
    return group.isin(set(group[strengthless]))


def specimen_key(results: pd.DataFrame) -> pd.Series:
    """The specimen of each test: its particle count and seed (the packed specimen is
    drawn from these; `shearbox compare` refuses folders that differ in packing unless
    asked)."""
    return ("n" + results["n_particles"].astype(int).astype(str)
            + "-s" + results["seed"].astype(int).astype(str))


def specimen_phis(results: pd.DataFrame, by: Sequence[str] = ("law", "n_particles"),
                  value: str = "tau_f_kpa", admit: str = "critical_state",
                  loads: Iterable[float] | None = None,
                  loads_by: Sequence[str] | None = None) -> tuple[pd.DataFrame, list[str]]:
    """φ through the origin of each specimen, and why the others were left out.

    **The rule**: within each group of ``by`` (a law and size; callers add the settings
    they compare, e.g. the velocity), the study's loads are every σ that any test of the
    group has (or ``loads``, when given; ``loads_by``: take the loads over this coarser
    grouping instead, e.g. the law and size across every velocity). A specimen counts only when it has a usable
    test (:func:`usable`) at *every* one of those loads; its φ is eq. (10) through the
    origin on ``value`` at those loads. A fit over fewer loads is another figure (the
    envelope through two low loads is not the one through four), so mixing them would
    widen the spread for no physical reason.

    Returns one row per counted specimen (``by`` columns, ``specimen``, ``seed``,
    ``n_loads``, ``phi_deg``, ``phi_se_deg``) and one line per specimen left out."""
    by = list(by)
    columns = by + ["specimen", "seed", "n_loads", "phi_deg", "phi_se_deg"]
    if len(results) == 0:
        return pd.DataFrame(columns=columns), []
    frame = results.assign(specimen=specimen_key(results),
                           _sigma=results["sigma_kpa"].astype(float).round(6),
                           _usable=usable(results, admit, value, by))
    wanted_loads = None if loads is None else {round(float(s), 6) for s in loads}
    coarse = list(loads_by) if loads_by is not None else by
    if not set(coarse) <= set(by):
        raise ValueError(f"loads_by {coarse} must be a part of by {by}")
    loads_of = {(k if isinstance(k, tuple) else (k,)): set(g["_sigma"])
                for k, g in frame.groupby(coarse, sort=True, dropna=False)}
    rows, left_out = [], []
    for key, group in frame.groupby(by, sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        named = dict(zip(by, key))
        study_loads = (wanted_loads if wanted_loads is not None
                       else loads_of[tuple(named[c] for c in coarse)])
        for specimen, tests in group.groupby("specimen", sort=True):
            ok = tests[tests["_usable"] & tests["_sigma"].isin(study_loads)]
            if ok["_sigma"].duplicated().any():
                raise ValueError(f"{dict(zip(by, key))}, specimen {specimen}: more than one "
                                 "test at one load (group by the setting that tells them apart)")
            have = set(ok["_sigma"])
            if have != study_loads:
                missing = ", ".join(f"{s:g}" for s in sorted(study_loads - have))
                label = ", ".join(f"{k}={v}" for k, v in zip(by, key))
                left_out.append(f"{label}, specimen {specimen}: no usable test at "
                                f"{missing} kPa")
                continue
            fit = fit_through_origin(ok["_sigma"], ok[value].astype(float))
            rows.append({**dict(zip(by, key)), "specimen": specimen,
                         "seed": int(tests["seed"].iloc[0]), "n_loads": len(ok),
                         "phi_deg": fit.phi_deg, "phi_se_deg": fit.phi_se_deg})
    return pd.DataFrame(rows, columns=columns), left_out


def specimen_intervals(phis: pd.DataFrame, by: Sequence[str] = ("law", "n_particles"),
                       level: float = 0.95) -> pd.DataFrame:
    """Per group of ``by``: the specimens' φ, their mean, sd and t-interval."""
    by = list(by)
    rows = []
    for key, group in phis.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        interval = mean_interval(group["phi_deg"], level)
        rows.append({**dict(zip(by, key)), "specimens": interval.n,
                     "phi_per_specimen": ";".join(
                         f"{s}:{p:.2f}" for s, p in zip(group["specimen"], group["phi_deg"])),
                     "mean_deg": interval.mean, "sd_deg": interval.sd,
                     "ci_low_deg": interval.low, "ci_high_deg": interval.high,
                     "level": level})
    return pd.DataFrame(rows, columns=by + ["specimens", "phi_per_specimen", "mean_deg",
                                            "sd_deg", "ci_low_deg", "ci_high_deg", "level"])


def paired_specimens(phis: pd.DataFrame, setting: str, a, b,
                     by: Sequence[str] = ("law", "n_particles"),
                     level: float = 0.95,
                     margin: float = MARGIN_SETTINGS_DEG) -> tuple[pd.DataFrame, pd.DataFrame]:
    """φ at ``setting == a`` minus φ at ``setting == b``, specimen by specimen.

    ``phis``: :func:`specimen_phis` with ``setting`` among its ``by`` columns. Returns the
    pairs (one row per specimen seen at both) and, per group of ``by``, the paired
    difference (:func:`paired_difference`) with its equivalence test against ``margin``
    and its :func:`verdict`."""
    by = list(by)
    left = phis[phis[setting] == a][by + ["specimen", "phi_deg"]]
    right = phis[phis[setting] == b][by + ["specimen", "phi_deg"]]
    pairs = left.merge(right, on=by + ["specimen"], suffixes=("_a", "_b"))
    pairs["dphi_deg"] = pairs["phi_deg_a"] - pairs["phi_deg_b"]
    rows = []
    for key, group in pairs.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        d = paired_difference(group["phi_deg_a"], group["phi_deg_b"], level)
        rows.append({**dict(zip(by, key)), setting + "_a": a, setting + "_b": b,
                     **{f"{k}_deg" if k in ("mean", "sd", "low", "high") else k: v
                        for k, v in d.to_dict().items()},
                     "margin_deg": margin, "equivalence_p": equivalence_p(d, margin),
                     "verdict": verdict(d, margin)})
    return pairs, pd.DataFrame(rows)


# --------------------------------------------------------------------------- rate laws


@dataclass(frozen=True)
class RateModel:
    """φ = specimen + b g(V): g, its inverse, and whether g(0) = 0 (a quasi-static limit)."""

    name: str
    g: Callable[[np.ndarray], np.ndarray]
    inverse: Callable[[float], float]
    has_limit: bool


#: linear in V is the leading order in the inertial number for a contact law without
#: rate-dependent friction; sqrt V and ln V are steeper at the slow end (sensitivity)
RATE_MODELS = (
    RateModel("linear in V", lambda v: np.asarray(v, float), lambda y: y, True),
    RateModel("sqrt V", lambda v: np.sqrt(np.asarray(v, float)), lambda y: y * y, True),
    RateModel("ln V", lambda v: np.log(np.asarray(v, float)), math.exp, False),
)


def _on_lever(phis: pd.DataFrame, rate: str) -> pd.DataFrame:
    """Only specimens seen at two rates or more say anything about a slope."""
    counts = phis.groupby("specimen")[rate].transform("nunique")
    return phis[counts >= 2]


def rate_fits(phis: pd.DataFrame, protocol: float, target: float,
              rate: str = "velocity_mm_s", tolerance_deg: float = 0.5,
              level: float = 0.95, models: Sequence[RateModel] = RATE_MODELS) -> pd.DataFrame:
    """φ(V) fitted over specimens and rates of one law and size, by ordinary least
    squares with one intercept per specimen (statsmodels), for each model g of
    ``models``: phi ~ specimen + b g(V).

    Why one intercept per specimen: a specimen's realisation moves its φ by more than the
    rate does over the lever; with its own intercept only the within-specimen change
    estimates b. Per model: b and its SE and p, the predicted φ(protocol) − φ(target) =
    b (g(protocol) − g(target)) with its interval, the residual sd, the lack-of-fit p
    against one free level per rate (when there are 3 rates or more), and, on the
    interval's steeper bound of b, the fastest rate whose φ stays within
    ``tolerance_deg`` of φ(target) and (where g(0) = 0) of the V → 0 limit."""
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm

    data = _on_lever(phis, rate)
    if data.empty:
        return pd.DataFrame()
    data = data.assign(_v=data[rate].astype(float), _s=data["specimen"].astype(str))
    alpha = 1 - level
    free = (smf.ols("phi_deg ~ C(_s) + C(_v)", data=data).fit()
            if data["_v"].nunique() > 2 else None)
    rows = []
    for model_def in models:
        frame = data.assign(_g=model_def.g(data["_v"].to_numpy()))
        model = smf.ols("phi_deg ~ C(_s) + _g", data=frame).fit()
        g_protocol = float(model_def.g(np.array([protocol]))[0])
        g_target = float(model_def.g(np.array([target]))[0])
        lever = g_protocol - g_target
        bounds = model.conf_int(alpha).loc["_g"]
        low, high = sorted(lever * bounds)
        lack_of_fit = math.nan
        if free is not None and free.df_resid > 0:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                lack_of_fit = float(anova_lm(model, free)["Pr(>F)"].iloc[1])
        steepest = float(np.abs(bounds).max())
        step = tolerance_deg / steepest if steepest > 0 else math.inf
        rows.append({
            "model": model_def.name, "specimens": frame["_s"].nunique(), "phis": len(frame),
            "slope": float(model.params["_g"]), "slope_se": float(model.bse["_g"]),
            "slope_p": float(model.pvalues["_g"]),
            "dphi": lever * float(model.params["_g"]), "low": float(low), "high": float(high),
            "residual_sd": math.sqrt(model.scale), "df": int(model.df_resid),
            "lack_of_fit_p": lack_of_fit,
            "v_within_target": model_def.inverse(g_target + step),
            "v_quasi_static": model_def.inverse(step) if model_def.has_limit else math.nan,
            "within": bool(-tolerance_deg <= low and high <= tolerance_deg),
        })
    return pd.DataFrame(rows)


def rate_slope_change(phis: pd.DataFrame, other: pd.DataFrame, rate: str = "velocity_mm_s",
                      level: float = 0.95, models: Sequence[RateModel] = RATE_MODELS
                      ) -> pd.DataFrame:
    """Whether the rate law's slope differs between two settings sheared at the same rates
    (``phis`` and ``other``: specimen, rate, phi_deg), by one least-squares fit over both:
    phi ~ C(specimen, setting) + b g(V) + d g(V) x [other], one intercept per specimen and
    setting, so that only changes with the rate within one specimen's runs enter b and d.
    Per model: d (other's slope minus the first's), its interval at ``level`` and p, with
    the first's slope b; empty where either setting has no specimen at two rates."""
    import statsmodels.formula.api as smf

    first, second = _on_lever(phis, rate), _on_lever(other, rate)
    if first.empty or second.empty:
        return pd.DataFrame()
    data = pd.concat([first.assign(_other=0.0), second.assign(_other=1.0)], ignore_index=True)
    data = data.assign(_v=data[rate].astype(float),
                       _unit=data["specimen"].astype(str) + "/" + data["_other"].astype(str))
    rows = []
    for model_def in models:
        frame = data.assign(_g=model_def.g(data["_v"].to_numpy()))
        frame = frame.assign(_gd=frame["_g"] * frame["_other"])
        fit = smf.ols("phi_deg ~ C(_unit) + _g + _gd", data=frame).fit()
        low, high = fit.conf_int(1 - level).loc["_gd"]
        rows.append({"model": model_def.name, "specimens": frame["specimen"].nunique(),
                     "phis": len(frame), "slope": float(fit.params["_g"]),
                     "slope_change": float(fit.params["_gd"]), "low": float(low),
                     "high": float(high), "p": float(fit.pvalues["_gd"]),
                     "df": int(fit.df_resid)})
    return pd.DataFrame(rows)


def rate_departure(phis: pd.DataFrame, checked: float, rate: str = "velocity_mm_s",
                   margin: float = MARGIN_PROTOCOL_DEG, level: float = 0.95,
                   models: Sequence[RateModel] = RATE_MODELS) -> pd.DataFrame:
    """How far φ at the ``checked`` rate lies from the rate law the other rates give, by
    one least-squares fit over every rate: phi ~ specimen + b g(V) + c [V = checked], one
    intercept per specimen. The checked rate has a level of its own, so c is φ measured
    there minus the law's φ there (where every specimen ran every rate, exactly the mean
    at ``checked`` minus the law fitted through the other rates' means), the law taken as
    a line through all the other rates, not anchored at any one of them. Its interval
    holds the spread of the checked runs and the uncertainty of the law alike (both from
    the pooled residual variance, so equal scatter at every rate is assumed). Per model:
    c, its intervals at ``level`` and at 1 − 2(1 − level) (the equivalence test's), its
    p, the TOST p against ``margin`` and the one wording (resolved, the same, not
    resolved); empty where no specimen was seen at ``checked`` and at two other rates."""
    import statsmodels.formula.api as smf

    data = _on_lever(phis, rate)
    data = data.assign(_v=data[rate].astype(float), _s=data["specimen"].astype(str))
    is_checked = np.isclose(data["_v"], checked)
    others = data[~is_checked].groupby("_s")["_v"].nunique()
    informative = set(others[others >= 2].index) & set(data.loc[is_checked, "_s"])
    if not informative:
        return pd.DataFrame()
    data = data.assign(_c=is_checked.astype(float))
    rows = []
    for model_def in models:
        frame = data.assign(_g=model_def.g(data["_v"].to_numpy()))
        fit = smf.ols("phi_deg ~ C(_s) + _g + _c", data=frame).fit()
        if not fit.df_resid > 0:
            continue
        value, se, df = float(fit.params["_c"]), float(fit.bse["_c"]), float(fit.df_resid)
        low, high = fit.conf_int(1 - level).loc["_c"]
        low90, high90 = fit.conf_int(2 * (1 - level)).loc["_c"]
        tost = tost_p(value, se, df, margin)
        rows.append({"model": model_def.name, "specimens": frame["_s"].nunique(),
                     "phis": len(frame), "departure": value, "low": float(low),
                     "high": float(high), "low90": float(low90), "high90": float(high90),
                     "p": float(fit.pvalues["_c"]), "tost_p": tost, "df": int(df),
                     "verdict": wording(low, high, tost, level)})
    return pd.DataFrame(rows)


def measured_rate_difference(phis: pd.DataFrame, protocol: float, target: float,
                             rate: str = "velocity_mm_s", level: float = 0.95) -> dict | None:
    """φ(protocol) − φ(target) from one free level per rate (and one intercept per
    specimen), when both rates were run; None otherwise."""
    import statsmodels.formula.api as smf

    data = _on_lever(phis, rate)
    if not {protocol, target} <= set(data[rate].astype(float)):
        return None
    data = data.assign(_s=data["specimen"].astype(str),
                       _level=data[rate].map(lambda v: f"v{float(v):g}"))
    base = f"v{target:g}"
    model = smf.ols(f"phi_deg ~ C(_s) + C(_level, Treatment('{base}'))", data=data).fit()
    term = f"C(_level, Treatment('{base}'))[T.v{protocol:g}]"
    low, high = model.conf_int(1 - level).loc[term]
    both = data.groupby("specimen")[rate].agg(lambda v: {protocol, target} <= set(v))
    return {"dphi": float(model.params[term]), "low": float(low), "high": float(high),
            "specimens_at_both": int(both.sum()), "df": int(model.df_resid)}


def tost_power(n: int, true_difference: float, sd: float, margin: float,
               alpha: float = 0.05) -> float:
    """The chance that two one-sided t-tests at ``alpha`` show a paired difference inside
    ±``margin`` on n specimens, when the true difference and the SD across specimens are
    as given: 1 − P(the lower test fails) − P(the upper test fails), each from the
    noncentral t law (exact where the two failures cannot both happen, which holds once
    the margin is wider than a few standard errors; a lower bound otherwise)."""
    if n < 2 or not sd > 0:
        return math.nan
    df, se = n - 1, sd / math.sqrt(n)
    critical = stats.t.ppf(1 - alpha, df)
    lower_fails = stats.nct.cdf(critical, df, (true_difference + margin) / se)
    upper_fails = stats.nct.sf(-critical, df, (true_difference - margin) / se)
    return float(max(0.0, 1.0 - lower_fails - upper_fails))


def tost_specimens(true_difference: float, sd: float, margin: float, power: float = 0.8,
                   alpha: float = 0.05, most: int = 10_000) -> int | None:
    """The least number of specimens whose paired TOST (tost_power) shows the difference
    inside ±``margin`` with at least ``power``; None where none up to ``most`` does (the
    true difference at or beyond the margin)."""
    if not (sd > 0 and abs(true_difference) < margin):
        return None
    n = 2
    while tost_power(n, true_difference, sd, margin, alpha) < power:
        n += 1
        if n > most:
            return None
    return n


def specimens_for(sd: float, half_width: float, level: float = 0.95) -> int:
    """The least number of specimens n >= 2 whose mean, at an SD of ``sd`` across
    specimens, has a t interval at ``level`` of at most +-``half_width`` (10 000 at most)."""
    n = 2
    while (stats.t.ppf(0.5 + level / 2, n - 1) * sd / math.sqrt(n) > half_width
           and n < 10_000):
        n += 1
    return n
