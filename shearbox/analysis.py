"""From tidy series to results: curves, peak and residual strength, dilatancy, inertial
number, and the friction angle of eq. (10), tau_f = c + sigma tan(phi). Pure numpy/pandas;
the rules and their reasons are in docs/analysis.md."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shearbox import readers, stability


@dataclass(frozen=True)
class Settings:
    """The analysis rules' parameters (all lengths in m)."""

    peak_window_m: float = 0.25e-3       # moving-median window, in shear displacement
    min_window_samples: int = 5          # the window is widened to hold at least this many
    residual_fraction: float = 0.2       # residual = mean over the last 20% of the shear
    band_thickness_d50: float = 10.0     # shear band = 10 d50, for the shear rate of I
    completion_tolerance: float = 0.01   # reached shear_distance within 1% (or 2 samples)
    include_incomplete: bool = False     # let incomplete tests into the phi fits
    ci_level: float = 0.95               # between-seed confidence interval

    def __post_init__(self):
        if not self.peak_window_m > 0:
            raise ValueError(f"peak window must be > 0 m, got {self.peak_window_m}")
        if not 0 < self.residual_fraction <= 1:
            raise ValueError(f"residual fraction must be in (0, 1], got {self.residual_fraction}")
        if not self.band_thickness_d50 > 0:
            raise ValueError(f"band thickness must be > 0 d50, got {self.band_thickness_d50}")
        if not 0 < self.ci_level < 1:
            raise ValueError(f"confidence level must be in (0, 1), got {self.ci_level}")

    def to_dict(self) -> dict:
        return asdict(self)


# --------------------------------------------------------------------------- smoothing
def effective_window(x: np.ndarray, window: float, min_samples: int) -> float:
    """``window``, widened where the samples are so sparse that it holds fewer than
    ``min_samples`` of them (then one spike could still decide a median)."""
    if len(x) < 2:
        return window
    spacing = float(np.median(np.diff(x)))
    return max(window, min_samples * spacing)


def moving_median(x: np.ndarray, y: np.ndarray, window: float) -> np.ndarray:
    """Median of y over the samples with |x - x_i| <= window/2, for each i (x ascending)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    lo = np.searchsorted(x, x - window / 2, side="left")
    hi = np.searchsorted(x, x + window / 2, side="right")
    return np.array([np.median(y[a:b]) for a, b in zip(lo, hi)])


def moving_slope(x: np.ndarray, y: np.ndarray, window: float) -> np.ndarray:
    """Least-squares slope dy/dx over the samples within window/2 of each x_i."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    lo = np.searchsorted(x, x - window / 2, side="left")
    hi = np.searchsorted(x, x + window / 2, side="right")
    slopes = np.full(len(x), np.nan)
    for i, (a, b) in enumerate(zip(lo, hi)):
        xs, ys = x[a:b], y[a:b]
        dx = xs - xs.mean()
        sxx = float(dx @ dx)
        if b - a >= 2 and sxx > 0:
            slopes[i] = float(dx @ (ys - ys.mean())) / sxx
    return slopes


# --------------------------------------------------------------------------- one test
def shear_curve(frame: pd.DataFrame, settings: Settings = Settings()) -> pd.DataFrame:
    """The curves of one shear stage: displacement from its start (always increasing),
    tau raw and smoothed, plate rise (dilation > 0) raw and smoothed, dilation angle."""
    columns = ["disp_mm", "tau_kpa", "tau_smooth_kpa", "dh_mm", "dh_smooth_mm", "psi_deg"]
    if frame is None or len(frame) == 0:
        return pd.DataFrame({name: pd.Series(dtype=float) for name in columns})
    disp = frame["disp_m"].to_numpy(float)
    d = np.abs(disp - disp[0])
    order = np.argsort(d, kind="stable")
    d = d[order]
    tau = frame["tau_pa"].to_numpy(float)[order]
    plate = frame["plate_y_m"].to_numpy(float)[order]
    dh = plate - plate[0]
    window = effective_window(d, settings.peak_window_m, settings.min_window_samples)
    tau_smooth = moving_median(d, tau, window)
    dh_smooth = moving_median(d, dh, window)
    slope = moving_slope(d, dh_smooth, window)
    # within one window of the ends the median is one-sided and flattens the curve, and the
    # slope's own window reaches into that part: no angle there
    slope[(d - window < d[0]) | (d + window > d[-1])] = np.nan
    psi = np.degrees(np.arctan(slope))
    return pd.DataFrame({
        "disp_mm": d * 1e3, "tau_kpa": tau / 1e3, "tau_smooth_kpa": tau_smooth / 1e3,
        "dh_mm": dh * 1e3, "dh_smooth_mm": dh_smooth * 1e3, "psi_deg": psi,
    })


def inertial_number(velocity_m_s: float, d50_m: float, density_kg_m3: float, sigma_pa: float,
                    band_thickness_d50: float = 10.0) -> float:
    """I = gamma_dot d50 sqrt(rho / sigma), with gamma_dot = V / (band_thickness_d50 d50):
    the shear is taken to be carried by a band of that many median diameters."""
    gamma_dot = abs(velocity_m_s) / (band_thickness_d50 * d50_m)
    return gamma_dot * d50_m * math.sqrt(density_kg_m3 / sigma_pa)


def completion(meta: dict, status: dict | None, series: readers.Series | None,
               settings: Settings = Settings()) -> tuple[bool, str]:
    """Whether the shear stage ran to its end, and why not when it did not."""
    reasons = []
    state = readers.stage_state(status, "shear")
    if state != "done":
        reasons.append(f"status shear={state}")
    if series is None:
        reasons.append("no shear.csv")
    else:
        if series.truncated:
            reasons.append("shear.csv damaged: " + "; ".join(series.problems))
        frame = series.frame
        planned = float(meta["shear_distance_m"])
        if len(frame) == 0:
            reasons.append("no shear samples")
        else:
            disp = frame["disp_m"].to_numpy(float)
            reached = float(np.max(np.abs(disp - disp[0])))
            spacing = float(np.median(np.abs(np.diff(disp)))) if len(disp) > 1 else 0.0
            tolerance = max(settings.completion_tolerance * planned, 2 * spacing)
            if reached < planned - tolerance:
                reasons.append(f"reached {reached * 1e3:.3g} of {planned * 1e3:.3g} mm")
    return (not reasons), "; ".join(reasons)


def summarize_test(output: readers.TestOutput, settings: Settings = Settings()) -> dict:
    """One row of results.csv."""
    meta = output.meta
    complete, reason = completion(meta, output.status, output.shear, settings)
    frame = output.shear.frame if output.shear is not None else None
    curve = shear_curve(frame, settings)
    sigma = float(meta["sigma_pa"])
    row = {
        "test_id": meta["test_id"], "specimen_id": meta.get("specimen_id", ""),
        "law": meta["law"], "n_particles": int(meta["n_particles"]), "seed": int(meta["seed"]),
        "sigma_kpa": sigma / 1e3, "tau_peak_kpa": np.nan, "tau_peak_raw_kpa": np.nan,
        "disp_at_peak_mm": np.nan, "tau_residual_kpa": np.nan, "tau_peak_over_sigma": np.nan,
        "dilation_angle_deg": np.nan, "dh_final_mm": np.nan, "sigma_plate_mean_kpa": np.nan,
        "inertial_number": inertial_number(meta["velocity_m_s"], meta["d50_m"],
                                           meta["grain_density_kg_m3"], sigma,
                                           settings.band_thickness_d50),
        "velocity_mm_s": float(meta["velocity_m_s"]) * 1e3,
        "shear_distance_mm": float(meta["shear_distance_m"]) * 1e3,
        "disp_reached_mm": np.nan, "complete": complete, "incomplete_reason": reason,
        "n_samples": len(curve),
    }
    if len(curve):
        peak_index = int(np.argmax(curve["tau_smooth_kpa"].to_numpy()))
        row["tau_peak_kpa"] = float(curve["tau_smooth_kpa"].iloc[peak_index])
        row["tau_peak_raw_kpa"] = float(curve["tau_kpa"].max())
        row["disp_at_peak_mm"] = float(curve["disp_mm"].iloc[peak_index])
        row["tau_peak_over_sigma"] = row["tau_peak_kpa"] / row["sigma_kpa"]
        row["disp_reached_mm"] = float(curve["disp_mm"].iloc[-1])
        row["dh_final_mm"] = float(curve["dh_smooth_mm"].iloc[-1])
        if np.isfinite(curve["psi_deg"]).any():
            row["dilation_angle_deg"] = float(np.nanmax(curve["psi_deg"]))
        if complete:
            start = (1 - settings.residual_fraction) * row["disp_reached_mm"]
            row["tau_residual_kpa"] = float(curve.loc[curve["disp_mm"] >= start, "tau_kpa"].mean())
        if "sigma_plate_pa" in frame.columns:
            row["sigma_plate_mean_kpa"] = float(frame["sigma_plate_pa"].mean()) / 1e3
    return row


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


def seed_interval(phis, level: float = 0.95) -> tuple[float, float, float, float]:
    """Mean, standard deviation and t-interval of per-seed friction angles."""
    phis = np.asarray([p for p in phis if math.isfinite(p)], float)
    if len(phis) == 0:
        return (math.nan,) * 4
    mean = float(phis.mean())
    if len(phis) < 2:
        return mean, math.nan, math.nan, math.nan
    sd = float(phis.std(ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2, len(phis) - 1)) * sd / math.sqrt(len(phis))
    return mean, sd, mean - half, mean + half


PHI_COLUMNS = [
    "law", "n_particles", "n_tests", "n_incomplete_excluded", "sigma_kpa_values",
    "phi_origin_deg", "phi_origin_se_deg", "phi_free_deg", "phi_free_se_deg",
    "c_free_kpa", "c_free_se_kpa", "n_seeds", "phi_seed_mean_deg", "phi_seed_sd_deg",
    "phi_seed_ci_low_deg", "phi_seed_ci_high_deg", "ci_level", "note",
]


def friction_angles(results: pd.DataFrame, settings: Settings = Settings()) -> pd.DataFrame:
    """One row per law × particle count: eq. (10) through the origin and with free c, on
    the smoothed peak strengths against the nominal sigma of test.json."""
    rows = []
    for (law, n_particles), group in results.groupby(["law", "n_particles"], sort=True):
        usable = group[np.isfinite(group["tau_peak_kpa"])]
        incomplete = usable[~usable["complete"].astype(bool)]
        excluded = 0 if settings.include_incomplete else len(incomplete)
        used = usable if settings.include_incomplete else usable[usable["complete"].astype(bool)]
        notes = []
        if excluded:
            notes.append(f"{excluded} incomplete test(s) excluded")
        elif len(incomplete):
            notes.append(f"{len(incomplete)} incomplete test(s) included on request")
        if len(group) > len(usable):
            notes.append(f"{len(group) - len(usable)} test(s) without shear samples")
        origin = fit_through_origin(used["sigma_kpa"], used["tau_peak_kpa"])
        free = fit_free_intercept(used["sigma_kpa"], used["tau_peak_kpa"])
        if used["sigma_kpa"].nunique() < 3:
            notes.append("fewer than 3 loads: free-c standard errors undefined")
        seed_phis = [fit_through_origin(s["sigma_kpa"], s["tau_peak_kpa"]).phi_deg
                     for _, s in used.groupby("seed")]
        mean, sd, low, high = seed_interval(seed_phis, settings.ci_level)
        rows.append({
            "law": law, "n_particles": int(n_particles), "n_tests": len(used),
            "n_incomplete_excluded": excluded,
            "sigma_kpa_values": ";".join(f"{v:g}" for v in sorted(used["sigma_kpa"].unique())),
            "phi_origin_deg": origin.phi_deg, "phi_origin_se_deg": origin.phi_se_deg,
            "phi_free_deg": free.phi_deg, "phi_free_se_deg": free.phi_se_deg,
            "c_free_kpa": free.intercept, "c_free_se_kpa": free.intercept_se,
            "n_seeds": len(seed_phis), "phi_seed_mean_deg": mean, "phi_seed_sd_deg": sd,
            "phi_seed_ci_low_deg": low, "phi_seed_ci_high_deg": high,
            "ci_level": settings.ci_level, "note": "; ".join(notes),
        })
    return pd.DataFrame(rows, columns=PHI_COLUMNS)


# --------------------------------------------------------------------------- a whole run
RESULT_COLUMNS = [
    "test_id", "specimen_id", "law", "n_particles", "seed", "sigma_kpa", "tau_peak_kpa",
    "tau_peak_raw_kpa", "disp_at_peak_mm", "tau_residual_kpa", "tau_peak_over_sigma",
    "dilation_angle_deg", "dh_final_mm", "sigma_plate_mean_kpa", "inertial_number",
    "velocity_mm_s", "shear_distance_mm", "disp_reached_mm", "complete",
    "incomplete_reason", "n_samples",
    # stability diagnostics of the shear (shearbox.stability, docs/stability.md)
    *stability.RESULT_FIELDS,
]


@dataclass
class RunAnalysis:
    results: pd.DataFrame
    phi: pd.DataFrame
    curves: dict[str, pd.DataFrame]          # test_id -> shear_curve
    skipped: list[str] = field(default_factory=list)
    settings: Settings = Settings()


def analyze_run(run_dir: str | Path, settings: Settings = Settings(),
                strict: bool = False) -> RunAnalysis:
    """Read every test of a run folder and reduce it."""
    outputs, skipped = readers.read_run_folder(run_dir, strict=strict)
    rows, curves = [], {}
    seen = set()
    for output in outputs:
        test_id = output.meta["test_id"]
        if test_id in seen:
            raise readers.RunFolderError(f"{output.folder / 'test.json'}: test_id {test_id!r} "
                                         "appears in another test folder too")
        seen.add(test_id)
        row = summarize_test(output, settings)
        row.update(stability.result_columns(output.folder))
        rows.append(row)
        curves[test_id] = shear_curve(output.shear.frame if output.shear else None, settings)
    results = pd.DataFrame(rows, columns=RESULT_COLUMNS)
    results = results.sort_values(["n_particles", "law", "sigma_kpa", "seed"]).reset_index(drop=True)
    return RunAnalysis(results=results, phi=friction_angles(results, settings), curves=curves,
                       skipped=skipped, settings=settings)
