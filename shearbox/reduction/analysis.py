"""From tidy series to results: curves, peak and residual strength, dilatancy, inertial
number, and the friction angle of eq. (10), tau_f = c + sigma tan(phi). Pure numpy/pandas;
the rules and their reasons are in docs/analysis.md."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox.io import rawfiles
from shearbox.physics import regimes
from shearbox.storage import readers, runfolder
from shearbox.reduction import diagnostics, microstructure, statistics, strength
from shearbox.model.case import ShearTable


@dataclass(frozen=True)
class Settings:
    """The analysis rules' parameters (all lengths in m)."""

    peak_window_m: float = 0.25e-3       # moving-median window, in shear displacement
    min_window_samples: int = 5          # the window is widened to hold at least this many
    band_thickness_d50: float = regimes.BAND_THICKNESS_D50   # for the shear rate of I
    completion_tolerance: float = 0.01   # reached shear_distance within 1% (or 2 samples)
    include_incomplete: bool = False     # let incomplete and unfinished tests into the phi fits
    ci_level: float = 0.95               # between-seed confidence interval

    def __post_init__(self):
        if not self.peak_window_m > 0:
            raise ValueError(f"peak window must be > 0 m, got {self.peak_window_m}")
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


def completion(meta: dict, status: runfolder.Status | None, series: readers.Series | None,
               settings: Settings = Settings()) -> tuple[bool, str]:
    """Whether the shear stage ran to its end (its stop rule or its hard limit) with an
    intact series, and why not when it did not (``status`` None: no readable status.json)."""
    reasons = []
    state = status.state("shear").value if status is not None else "unknown"
    if state != "done":
        reasons.append(f"status shear={state}")
    if series is None:
        reasons.append(f"no {rawfiles.SERIES_FILES['shear']}")
    else:
        if series.truncated:
            reasons.append(f"{rawfiles.SERIES_FILES['shear']} damaged: "
                           + "; ".join(series.problems))
        frame = series.frame
        planned = float(meta["shear_distance_m"])
        stopped_by_rule = bool(status is not None and status.shear_stop is not None
                               and status.shear_stop.met)
        if len(frame) == 0:
            reasons.append("no shear samples")
        elif not stopped_by_rule:
            disp = frame["disp_m"].to_numpy(float)
            reached = float(np.max(np.abs(disp - disp[0])))
            spacing = float(np.median(np.abs(np.diff(disp)))) if len(disp) > 1 else 0.0
            tolerance = max(settings.completion_tolerance * planned, 2 * spacing)
            if reached < planned - tolerance:
                reasons.append(f"reached {reached * 1e3:.3g} of {planned * 1e3:.3g} mm")
    return (not reasons), "; ".join(reasons)


def stop_rule_of(meta: dict) -> strength.StopRule:
    """The test's stop rule (test.json); a folder written before the rule existed gets
    today's defaults."""
    if "stop_rule" in meta:
        return strength.StopRule.from_record(meta)
    return strength.StopRule.from_shear_table(ShearTable(), float(meta["d50_m"]))


def _window_mean(frame: pd.DataFrame | None, column: str, start_mm: float | None = None) -> float:
    """Mean of a series column, over the displacement window from start_mm (the whole
    series without it); NaN when absent."""
    if frame is None or column not in frame.columns or len(frame) == 0:
        return math.nan
    values = frame[column].to_numpy(float)
    if start_mm is not None:
        disp = np.abs(frame["disp_m"].to_numpy(float) - float(frame["disp_m"].iloc[0])) * 1e3
        values = values[disp >= start_mm]
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else math.nan


def _last_window_of_compaction(frame: pd.DataFrame | None, column: str, share: float = 0.1) -> float:
    """Mean of a compaction series column over its last ``share`` of samples."""
    if frame is None or column not in frame.columns or len(frame) == 0:
        return math.nan
    values = frame[column].to_numpy(float)
    values = values[-max(1, int(round(share * len(values)))):]
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else math.nan


def support_columns(output: readers.TestOutput, start_mm: float | None) -> dict:
    """Normal stress under the plate and at the bottom (less the specimen's weight) after
    compaction and over the critical-state window, and the share the side walls carry."""
    meta = output.meta
    names = ("sigma_plate", "sigma_bottom")
    if output.folder is None or "width_m" not in meta or "thickness_m" not in meta:
        return {f"{name}_{label}_kpa": math.nan for name in names for label in ("compacted", "cv")} \
            | {f"side_wall_share_{label}": math.nan for label in ("compacted", "cv")}
    area = float(meta["width_m"]) * float(meta["thickness_m"])
    atoms = output.atoms(rawfiles.COMPACTED_DATA)
    weight = math.nan
    if atoms is not None:
        weight = microstructure.grain_weight_n(
            atoms, float(meta["grain_density_kg_m3"]) * float(meta["thickness_m"]),
            float(meta.get("gravity_m_s2", 9.81)))
    out = {}
    sources = (("compacted", output.compact.frame if output.compact else None, None),
               ("cv", output.shear.frame if output.shear else None, start_mm))
    for label, frame, start in sources:
        if label == "compacted":
            plate = _last_window_of_compaction(frame, "fy_plate_n")
            bottom = _last_window_of_compaction(frame, "fy_bottom_n")
        else:
            plate = _window_mean(frame, "fy_plate_n", start) if start is not None else math.nan
            bottom = _window_mean(frame, "fy_bottom_n", start) if start is not None else math.nan
        sigma_plate = plate / area / 1e3
        sigma_bottom = (bottom - weight) / area / 1e3
        out[f"sigma_plate_{label}_kpa"] = sigma_plate
        out[f"sigma_bottom_{label}_kpa"] = sigma_bottom
        out[f"side_wall_share_{label}"] = (1 - sigma_bottom / sigma_plate
                                           if sigma_plate and math.isfinite(sigma_plate) else math.nan)
    return out


def microstructure_columns(output: readers.TestOutput, start_mm: float | None) -> dict:
    """Area fraction and coordination after compaction and at the end of the shear; the
    share of sliding contacts after compaction and over the critical-state window (laws
    with pair output only)."""
    width = float(output.meta.get("width_m", math.nan))
    out = {}
    for label, name in (("compacted", rawfiles.COMPACTED_DATA), ("end", rawfiles.SHEARED_DATA)):
        try:
            atoms = output.atoms(name) if output.folder is not None else None
            described = microstructure.describe(atoms, width)
        except runfolder.RunFolderError:
            described = microstructure.describe(None, width)
        out[f"area_fraction_{label}"] = described["area_fraction"]
        out[f"coordination_{label}"] = described["coordination"]
    out["sliding_fraction_compacted"] = _last_window_of_compaction(
        output.compact.frame if output.compact else None, "sliding_fraction")
    out["sliding_fraction_end"] = (_window_mean(output.shear.frame if output.shear else None,
                                                "sliding_fraction", start_mm)
                                   if start_mm is not None else math.nan)
    return out


def summarize_test(output: readers.TestOutput, settings: Settings = Settings()) -> dict:
    """One row of results.csv."""
    meta = output.meta
    complete, reason = completion(meta, output.status, output.shear, settings)
    frame = output.shear.frame if output.shear is not None else None
    curve = shear_curve(frame, settings)
    sigma = float(meta["sigma_pa"])
    row = {name: math.nan for name in RESULT_COLUMNS}
    row.update({
        "test_id": meta["test_id"], "specimen_id": meta.get("specimen_id", ""),
        "law": meta["law"], "n_particles": int(meta["n_particles"]), "seed": int(meta["seed"]),
        "sigma_kpa": sigma / 1e3, "strength_state": "", "strength_reason": "",
        "distinct_peak": False, "cv_valid": False,
        "inertial_number": regimes.inertial_number(meta["velocity_m_s"], meta["d50_m"],
                                                   meta["grain_density_kg_m3"], sigma,
                                                   settings.band_thickness_d50),
        "velocity_mm_s": float(meta["velocity_m_s"]) * 1e3,
        "shear_distance_mm": float(meta["shear_distance_m"]) * 1e3,
        "complete": complete, "incomplete_reason": reason, "n_samples": len(curve),
        "shear_resumes": sum(w.startswith("shear resumed from") for w in
                             (output.status.warnings if output.status is not None else [])),
    })
    start_mm = None
    if len(curve):
        found = strength.strength(curve, stop_rule_of(meta))
        row["strength_state"] = found.state if complete else "incomplete"
        row["strength_reason"] = found.reason if complete else reason
        row["tau_f_kpa"] = found.tau_f_kpa
        row["distinct_peak"] = found.distinct_peak
        row["tau_peak_kpa"] = found.tau_peak_kpa
        row["disp_at_peak_mm"] = found.disp_at_peak_mm
        row["tau_peak_raw_kpa"] = float(curve["tau_kpa"].max())
        row["tau_f_over_sigma"] = row["tau_f_kpa"] / row["sigma_kpa"]
        row["disp_reached_mm"] = float(curve["disp_mm"].iloc[-1])
        row["dh_final_mm"] = float(curve["dh_smooth_mm"].iloc[-1])
        if np.isfinite(curve["psi_deg"]).any():
            row["dilation_angle_deg"] = float(np.nanmax(curve["psi_deg"]))
        cv = found.critical
        if cv is not None and complete:   # an unfinished series has no critical state
            start_mm = cv.start_mm
            row.update({"tau_cv_kpa": cv.tau_kpa, "tau_cv_se_kpa": cv.tau_se_kpa,
                        "tau_cv_low_kpa": cv.tau_low_kpa, "tau_cv_high_kpa": cv.tau_high_kpa,
                        "cv_valid": cv.valid,
                        "cv_start_mm": cv.start_mm, "cv_end_mm": cv.end_mm,
                        "cv_n_effective": cv.n_effective,
                        "cv_tau_change_kpa": cv.tau_change_kpa,
                        "cv_height_change_mm": cv.height_change_mm})
    else:
        row["strength_state"] = "incomplete"
        row["strength_reason"] = reason or "no shear samples"
    row.update(support_columns(output, start_mm))
    row.update(microstructure_columns(output, start_mm))
    return row


# --------------------------------------------------------------------------- eq. (10) fits
def seed_interval(phis, level: float = 0.95) -> tuple[float, float, float, float]:
    """Mean, standard deviation and t-interval of per-seed friction angles
    (:func:`shearbox.reduction.statistics.mean_interval`)."""
    found = statistics.mean_interval(phis, level)
    return found.mean, found.sd, found.low, found.high


PHI_COLUMNS = [
    "law", "n_particles", "n_tests", "n_incomplete_excluded", "n_unfinished_excluded",
    "n_no_steady_strength", "sigma_kpa_values",
    "phi_origin_deg", "phi_origin_se_deg", "phi_free_deg", "phi_free_se_deg",
    "c_free_kpa", "c_free_se_kpa", "n_seeds", "phi_seed_mean_deg", "phi_seed_sd_deg",
    "phi_seed_ci_low_deg", "phi_seed_ci_high_deg",
    "phi_cv_deg", "phi_cv_se_deg", "phi_cv_seed_mean_deg", "phi_cv_seed_sd_deg",
    "phi_cv_seed_ci_low_deg", "phi_cv_seed_ci_high_deg", "ci_level", "note",
]


def admitted(settings: Settings) -> str:
    """The tests phi.csv admits (statistics.usable): those whose stop rule found the
    critical state, or with ``include_incomplete`` any with a steady strength."""
    return "any" if settings.include_incomplete else "critical_state"


def usable_tests(group: pd.DataFrame, settings: Settings = Settings()) -> tuple[pd.DataFrame, dict]:
    """The tests of a group that enter the phi fits (statistics.usable), and how many
    were kept out and why.

    A test enters when its shear is complete and its stop rule was met (strength state
    critical_state); tests that reached the hard limit first (unfinished) and incomplete
    ones enter only with ``include_incomplete``; a test without steady strength never."""
    state = group["strength_state"].astype(str)
    no_strength = state == strength.NO_STEADY_STRENGTH
    unfinished = state == strength.UNFINISHED
    incomplete = ~group["complete"].astype(bool)
    keep = statistics.usable(group, admitted(settings), "tau_f_kpa")
    # the other tests of a specimen without steady strength at some load, where nothing
    # else keeps them out
    companions = statistics.of_strengthless_specimen(group) & ~no_strength
    if not settings.include_incomplete:
        companions &= ~(unfinished | incomplete)
    counts = {"no_steady_strength": int(no_strength.sum()),
              "of_strengthless_specimens": int(companions.sum()),
              "unfinished": 0 if settings.include_incomplete else int((unfinished & ~incomplete).sum()),
              "incomplete": 0 if settings.include_incomplete else int(incomplete.sum())}
    return group[keep.to_numpy()], counts


def friction_angles(results: pd.DataFrame, settings: Settings = Settings()) -> pd.DataFrame:
    """One row per law × particle count: eq. (10) through the origin and with free c on
    tau_f (a distinct peak, or the critical state where there is none), and phi_cv through
    the origin on the critical-state mean tau_cv, against the nominal sigma of test.json."""
    rows = []
    for (law, n_particles), group in results.groupby(["law", "n_particles"], sort=True):
        used, counts = usable_tests(group, settings)
        notes = []
        if counts["no_steady_strength"]:
            notes.append(f"{counts['no_steady_strength']} test(s) without steady strength "
                         "kept out")
        if counts["of_strengthless_specimens"]:
            notes.append(f"{counts['of_strengthless_specimens']} more test(s) of the same "
                         "specimen(s) kept out (a specimen without steady strength at one "
                         "load has no envelope)")
        if counts["unfinished"]:
            notes.append(f"{counts['unfinished']} test(s) that reached the hard limit before "
                         "the stop rule excluded")
        if counts["incomplete"]:
            notes.append(f"{counts['incomplete']} incomplete test(s) excluded")
        if settings.include_incomplete and (group["strength_state"] != strength.CRITICAL_STATE).any():
            notes.append("unfinished or incomplete tests included on request")
        if len(used) == 0:
            notes.append("no test with a steady strength: no phi")
        origin = statistics.fit_through_origin(used["sigma_kpa"], used["tau_f_kpa"])
        free = statistics.fit_free_intercept(used["sigma_kpa"], used["tau_f_kpa"])
        cv = statistics.fit_through_origin(used["sigma_kpa"], used["tau_cv_kpa"])
        if 0 < used["sigma_kpa"].nunique() < 3:
            notes.append("fewer than 3 loads: free-c standard errors undefined")
        # between seeds: the one per-specimen rule (statistics.specimen_phis): a specimen
        # counts only with a usable test at every load of its law and size
        seed_f, short_f = statistics.specimen_phis(group, value="tau_f_kpa",
                                                   admit=admitted(settings))
        seed_cv, short_cv = statistics.specimen_phis(group, value="tau_cv_kpa",
                                                     admit=admitted(settings))
        mean, sd, low, high = seed_interval(seed_f["phi_deg"], settings.ci_level)
        cv_mean, cv_sd, cv_low, cv_high = seed_interval(seed_cv["phi_deg"], settings.ci_level)
        if short_f:
            notes.append(f"{len(short_f)} specimen(s) without a usable test at every load "
                         "kept out of the seed interval")
        rows.append({
            "law": law, "n_particles": int(n_particles), "n_tests": len(used),
            "n_incomplete_excluded": counts["incomplete"],
            "n_unfinished_excluded": counts["unfinished"],
            "n_no_steady_strength": counts["no_steady_strength"],
            "sigma_kpa_values": ";".join(f"{v:g}" for v in sorted(used["sigma_kpa"].unique())),
            "phi_origin_deg": origin.phi_deg, "phi_origin_se_deg": origin.phi_se_deg,
            "phi_free_deg": free.phi_deg, "phi_free_se_deg": free.phi_se_deg,
            "c_free_kpa": free.intercept, "c_free_se_kpa": free.intercept_se,
            "n_seeds": len(seed_f), "phi_seed_mean_deg": mean, "phi_seed_sd_deg": sd,
            "phi_seed_ci_low_deg": low, "phi_seed_ci_high_deg": high,
            "phi_cv_deg": cv.phi_deg, "phi_cv_se_deg": cv.phi_se_deg,
            "phi_cv_seed_mean_deg": cv_mean, "phi_cv_seed_sd_deg": cv_sd,
            "phi_cv_seed_ci_low_deg": cv_low, "phi_cv_seed_ci_high_deg": cv_high,
            "ci_level": settings.ci_level, "note": "; ".join(notes),
        })
    return pd.DataFrame(rows, columns=PHI_COLUMNS)


# --------------------------------------------------------------------------- a whole run
RESULT_COLUMNS = [
    "test_id", "specimen_id", "law", "n_particles", "seed", "sigma_kpa",
    # strength (shearbox.reduction.strength, docs/analysis.md)
    "strength_state", "strength_reason", "tau_f_kpa", "distinct_peak", "tau_f_over_sigma",
    "tau_peak_kpa", "tau_peak_raw_kpa", "disp_at_peak_mm",
    "tau_cv_kpa", "tau_cv_se_kpa", "tau_cv_low_kpa", "tau_cv_high_kpa", "cv_valid",
    "cv_start_mm", "cv_end_mm", "cv_n_effective",
    "cv_tau_change_kpa", "cv_height_change_mm",
    "dilation_angle_deg", "dh_final_mm",
    # normal stress under the plate and at the bottom, and the side walls' share
    "sigma_plate_compacted_kpa", "sigma_bottom_compacted_kpa", "side_wall_share_compacted",
    "sigma_plate_cv_kpa", "sigma_bottom_cv_kpa", "side_wall_share_cv",
    # microstructure (shearbox.reduction.microstructure)
    "area_fraction_compacted", "area_fraction_end", "coordination_compacted",
    "coordination_end", "sliding_fraction_compacted", "sliding_fraction_end",
    "inertial_number", "velocity_mm_s", "shear_distance_mm", "disp_reached_mm", "complete",
    "incomplete_reason", "n_samples",
    # how many times the shear was resumed after an interruption (a resume continues the
    # uninterrupted computation exactly; the count says that it happened)
    "shear_resumes",
    # stability diagnostics of the shear (shearbox.reduction.diagnostics, docs/stability.md)
    *diagnostics.RESULT_FIELDS,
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
            raise runfolder.RunFolderError(f"{output.folder / runfolder.TEST_FILE}: test_id "
                                           f"{test_id!r} appears in another test folder too")
        seen.add(test_id)
        row = summarize_test(output, settings)
        row.update(diagnostics.result_columns(output.folder))
        rows.append(row)
        curves[test_id] = shear_curve(output.shear.frame if output.shear else None, settings)
    results = pd.DataFrame(rows, columns=RESULT_COLUMNS)
    results = results.sort_values(["n_particles", "law", "sigma_kpa", "seed"]).reset_index(drop=True)
    return RunAnalysis(results=results, phi=friction_angles(results, settings), curves=curves,
                       skipped=skipped, settings=settings)
