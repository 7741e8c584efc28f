"""The Markdown report of an analysed run folder, with its PNG figures beside it."""

from __future__ import annotations

import math
import re
import shlex
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox import engines
from shearbox.io import rawfiles
from shearbox.physics import laws, paper
from shearbox.storage import readers, runfolder
from shearbox.reduction import analysis, diagnostics, statistics, strength
from shearbox.output import plots, visual


# --------------------------------------------------------------------------- tables on disk
def write_tables(run_dir: Path, result: analysis.RunAnalysis, command: str) -> list[Path]:
    """results.csv, phi.csv and analysis.json (the settings and the command) into run_dir."""
    run_dir = Path(run_dir)
    paths = [runfolder.results_path(run_dir), runfolder.phi_path(run_dir),
             run_dir / runfolder.ANALYSIS_FILE]
    result.results.to_csv(paths[0], index=False, float_format="%.8g")
    result.phi.to_csv(paths[1], index=False, float_format="%.8g")
    runfolder.write_analysis(run_dir, {"settings": result.settings.to_dict(), "command": command,
                                       "skipped": result.skipped})
    return paths


def load_settings(run_dir: Path) -> tuple[analysis.Settings, str | None]:
    """The settings that `shearbox analyze` used on run_dir (defaults when it was not run)."""
    path = Path(run_dir) / runfolder.ANALYSIS_FILE
    try:
        saved = runfolder.read_analysis(run_dir)
        if saved is None:
            return analysis.Settings(), None
        return analysis.Settings(**saved.settings), saved.command
    except (TypeError, ValueError) as error:   # RunFolderError is a ValueError
        detail = str(error).removeprefix(f"{path}: ")
        raise runfolder.RunFolderError(f"{path}: unusable analysis settings ({detail}); "
                                     "run `shearbox analyze` again") from None


def run_command(run_dir: Path) -> str | None:
    """How the run folder was made, where study.json says so."""
    try:
        study = runfolder.read_study(run_dir)
    except (FileNotFoundError, runfolder.RunFolderError):
        return None
    if (command := study.command()) is not None:
        return command
    study = study.model_dump(exclude_unset=True)
    for key in ("case_file", "case_path", "case"):
        value = study.get(key)
        if isinstance(value, str):
            # quoted: the line is pasted into a shell, and a folder may have a space in it
            return f"shearbox run {shlex.quote(value)} -o {shlex.quote(str(run_dir))}"
    return None


# --------------------------------------------------------------------------- formatting
def format_value(value, digits: int = 1) -> str:
    """One cell of a report table: "–" for a missing number, yes/no, fixed decimals."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(frame: pd.DataFrame) -> str:
    """A pipe table of already formatted cells."""
    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "| " + " | ".join("---" for _ in frame.columns) + " |"
    body = ["| " + " | ".join(str(v).replace("|", "\\|") for v in row) + " |"
            for row in frame.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(text)).strip("_") or "x"


def _pm(mean: float, spread: float, digits: int = 1) -> str:
    if not math.isfinite(mean):
        return "–"
    if math.isfinite(spread):
        return f"{mean:.{digits}f} ± {spread:.{digits}f}"
    return f"{mean:.{digits}f}"


# --------------------------------------------------------------------------- tables
def _law_key(law: str) -> tuple:
    """The laws in the registry's order (shearbox.physics.laws) first, any other after them by name."""
    order = laws.LAW_ORDER
    return (order.index(law) if law in order else len(order), law)


def strength_table(results: pd.DataFrame) -> pd.DataFrame:
    """tau_f per particle count and load, a column per law (mean ± sd over complete seeds),
    then the paper's values where its particle count and load are the same."""
    laws = sorted(results["law"].unique(), key=_law_key)
    rows = []
    for (n, sigma), group in results.groupby(["n_particles", "sigma_kpa"], sort=True):
        row = {"particles": int(n), "σ (kPa)": f"{sigma:g}"}
        for law in laws:
            sub = group[group["law"] == law]
            used, _ = analysis.usable_tests(sub)
            done = used["tau_f_kpa"].dropna()
            if len(done):
                sd = float(done.std(ddof=1)) if len(done) > 1 else math.nan
                cell = _pm(float(done.mean()), sd) + (f" (n={len(done)})" if len(done) > 1 else "")
            elif len(sub) and (sub["strength_state"] == "no_steady_strength").all():
                cell = "no steady strength"
            elif len(sub) and sub["tau_peak_kpa"].notna().any():
                cell = f"({sub['tau_peak_kpa'].max():.1f}, {', '.join(sorted(set(sub['strength_state'])))})"
            else:
                cell = "–"
            row[f"τ_f {law}"] = cell
        for method in paper.METHODS:
            row[f"paper {method}"] = format_value(paper.method_tau_peak(method, n, sigma))
        rows.append(row)
    return pd.DataFrame(rows)


def phi_report_table(phi: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for _, r in phi.iterrows():
        def interval(low, high):
            return f"{r[low]:.1f} – {r[high]:.1f}" if math.isfinite(r[low]) else "–"
        level = int(round(100 * r["ci_level"]))
        rows.append({
            "law": r["law"], "particles": int(r["n_particles"]), "tests": int(r["n_tests"]),
            "kept out": (f"{int(r['n_no_steady_strength'])} no steady strength, "
                         f"{int(r['n_unfinished_excluded'])} unfinished, "
                         f"{int(r['n_incomplete_excluded'])} incomplete"),
            "φ_f, c=0 (°)": _pm(r["phi_origin_deg"], r["phi_origin_se_deg"], 2),
            "φ_f, free c (°)": _pm(r["phi_free_deg"], r["phi_free_se_deg"], 2),
            "c (kPa)": _pm(r["c_free_kpa"], r["c_free_se_kpa"]),
            "seeds": int(r["n_seeds"]),
            f"φ_f seed CI {level}% (°)": interval("phi_seed_ci_low_deg", "phi_seed_ci_high_deg"),
            "φ_cv, c=0 (°)": _pm(r["phi_cv_deg"], r["phi_cv_se_deg"], 2),
            f"φ_cv seed CI {level}% (°)": interval("phi_cv_seed_ci_low_deg", "phi_cv_seed_ci_high_deg"),
            "paper φ (°)": format_value(paper.paper_phi(r["law"], r["n_particles"])),
        })
    return pd.DataFrame(rows)


def test_table(results: pd.DataFrame) -> pd.DataFrame:
    rows = []
    verdicts = diagnostics.stability_verdicts(results)
    for index, r in results.iterrows():
        verdict = verdicts[index]     # "–" while a test without a finding has not run
        rows.append({
            "test": r["test_id"], "law": r["law"], "particles": int(r["n_particles"]),
            "seed": int(r["seed"]), "σ (kPa)": f"{r['sigma_kpa']:g}",
            "state": str(r["strength_state"]).replace("_", " "),
            "τ_f (kPa)": format_value(r["tau_f_kpa"]) + (" (peak)" if bool(r["distinct_peak"]) else ""),
            "max smoothed τ (kPa)": format_value(r["tau_peak_kpa"]),
            "at (mm)": format_value(r["disp_at_peak_mm"], 2),
            "τ_cv (kPa)": _pm(r["tau_cv_kpa"], r["tau_cv_se_kpa"]),
            "window (mm)": (f"{r['cv_start_mm']:.1f}–{r['cv_end_mm']:.1f}"
                            if math.isfinite(r["cv_start_mm"]) else "–"),
            "side walls (%)": format_value(100 * float(r["side_wall_share_cv"]), 0),
            "φ_A comp./end": f"{format_value(r['area_fraction_compacted'], 3)} / {format_value(r['area_fraction_end'], 3)}",
            "Z comp./end": f"{format_value(r['coordination_compacted'], 2)} / {format_value(r['coordination_end'], 2)}",
            "sliding (%) comp./end": (f"{format_value(100 * float(r['sliding_fraction_compacted']), 1)} / "
                                      f"{format_value(100 * float(r['sliding_fraction_end']), 1)}"),
            "ψ_max (°)": format_value(r["dilation_angle_deg"]), "I": f"{r['inertial_number']:.2e}",
            "reached (mm)": format_value(r["disp_reached_mm"], 2),
            "Δt/√(m/k)": format_value(r.get("dt_ratio", math.nan), 2),
            "chatter (%)": format_value(100 * float(r.get("chatter_share", math.nan)), 1),
            "overlap (% d)": format_value(100 * float(r.get("max_overlap_share", math.nan)), 3),
            "KE ratio": format_value(r.get("energy_ratio", math.nan), 1),
            "stable": format_value(verdict),
        })
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- headline
#: the law the others are set against in the headline: the paper's reference conversion
REFERENCE_LAW = "spring"


def _degrees(low: float, high: float) -> str:
    return f"{low:.1f} to {high:.1f}°"


def _kept_out(tests: pd.DataFrame, counted: pd.DataFrame) -> str:
    """Why the specimens of one law that have no φ_cv were kept out: their tests by state."""
    out = tests[~tests["seed"].isin(counted["seed"])]
    states = out["strength_state"].astype(str).where(out["complete"].astype(bool), "incomplete")
    words = {strength.NO_STEADY_STRENGTH: "without steady strength",
             strength.UNFINISHED: "unfinished", "incomplete": "incomplete"}
    parts = [f"{count} {words.get(state, state.replace('_', ' '))}"
             for state, count in states.value_counts().sort_index().items()]
    return f" ({', '.join(parts)})" if parts else ""


def headline(results: pd.DataFrame, settings: analysis.Settings = analysis.Settings()) -> list[str]:
    """The answer of a run in a few lines, one per law and particle count: φ_cv with its
    interval over specimens (the specimens are the independent repeats; one specimen's
    fit error misses its realisation), and for every other law its difference against
    REFERENCE_LAW on the same specimens in the one wording of statistics.verdict, or
    "no steady strength" where none of its tests settled. Tests enter as in phi.csv
    (statistics.specimen_phis on tau_cv under the analysis' admission rule), so that a
    headline never admits what the tables keep out."""
    if len(results) == 0:
        return []
    admit = analysis.admitted(settings)
    level = settings.ci_level
    percent = f"{100 * level:g} %"
    phis, _ = statistics.specimen_phis(results, value="tau_cv_kpa", admit=admit)
    rule = "" if admit == "critical_state" else " (unfinished and incomplete tests included)"
    lines = []
    for n, tests in results.groupby("n_particles", sort=True):
        sized = phis[phis["n_particles"] == n]
        reference = sized[sized["law"] == REFERENCE_LAW]
        for law in sorted(tests["law"].unique(), key=_law_key):
            of_law = tests[tests["law"] == law]
            mine = sized[sized["law"] == law]
            head = f"{law}, {int(n)} discs{rule}: "
            specimens = of_law["seed"].nunique()
            if len(mine) == 0:
                strengthless = (of_law["strength_state"] == strength.NO_STEADY_STRENGTH).sum()
                if strengthless:
                    lines.append(head + f"no steady strength ({strengthless} of {len(of_law)} "
                                 "test(s) without one, no specimen with a φ_cv)")
                else:
                    lines.append(head + f"no φ_cv (none of {specimens} specimen(s) reached "
                                 "the critical state at every load)")
                continue
            found = statistics.mean_interval(mine["phi_deg"], level)
            if found.n >= 2:
                text = (f"φ_cv = {found.mean:.1f}° ({percent} interval "
                        f"{_degrees(found.low, found.high)}, {found.n} specimens)")
            else:
                text = f"φ_cv = {found.mean:.1f}° from 1 specimen (no interval)"
            if found.n < specimens:
                text += (f"; {specimens - found.n} of {specimens} specimens kept out"
                         + _kept_out(of_law, mine))
            if law != REFERENCE_LAW and len(reference):
                _, paired = statistics.paired_specimens(
                    sized, "law", law, REFERENCE_LAW, by=["n_particles"], level=level)
                if len(paired) and int(paired["n"].iloc[0]) >= 2:
                    d = paired.iloc[0]
                    text += (f"; minus {REFERENCE_LAW} on the same {int(d['n'])} specimens: "
                             f"{d['mean_deg']:+.1f}° ({percent} interval "
                             f"{_degrees(d['low_deg'], d['high_deg'])}): {d['verdict']} "
                             f"(equivalence margin ±{d['margin_deg']:g}°)")
                else:
                    text += (f"; against {REFERENCE_LAW}: not resolved (fewer than 2 specimens "
                             "with both)")
            lines.append(head + text)
    return lines


# --------------------------------------------------------------------------- figures
def _long_curves(result: analysis.RunAnalysis, tests: pd.DataFrame) -> pd.DataFrame:
    parts = []
    for _, row in tests.iterrows():
        curve = result.curves.get(row["test_id"])
        if curve is not None and len(curve):
            parts.append(curve.assign(test_id=row["test_id"], law=row["law"], seed=row["seed"],
                                      sigma_kpa=row["sigma_kpa"], complete=row["complete"]))
    if not parts:
        return pd.DataFrame(columns=["test_id", "law", "seed", "sigma_kpa", "complete",
                                     "disp_mm", "tau_kpa", "tau_smooth_kpa", "dh_smooth_mm"])
    return pd.concat(parts, ignore_index=True)


#: the largest PNG a figure may be, in bytes: the committed reports hold dozens of them
#: (tests/packaging/test_docs_size.py checks docs/ against the same figure)
FIGURE_BUDGET_BYTES = 300_000


def save_png(figure, path: Path, dpi: float | None = None) -> Path:
    """Save ``figure`` as a PNG of 256 colours at its own dpi (or ``dpi``), no tight bbox
    (so the pixel size stays known). Line art, text and the colour maps of these figures
    need no more than 256 colours, and the palette makes a PNG about a third as large as
    matplotlib's RGBA one (a 2000-disc force network: 508 kB against 165 kB), which keeps
    a figure under FIGURE_BUDGET_BYTES at the sizes shearbox.output.plots draws."""
    import io

    from PIL import Image

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi or figure.dpi)
    buffer.seek(0)
    with Image.open(buffer) as image:
        image.convert("RGB").quantize(256).save(path, format="PNG", optimize=True)
    return Path(path)


def _save(figure, path: Path) -> Path:
    return save_png(figure, path)


def _matched(current: readers.DataFile, reference: readers.DataFile) -> pd.DataFrame:
    """current's atoms with ux_mm, uy_mm: displacement since reference, matched by id."""
    x, y = current.unwrapped_xy()
    x0, y0 = reference.unwrapped_xy()
    now = pd.DataFrame({"id": current.atoms["id"], "x": x, "y": y})
    before = pd.DataFrame({"id": reference.atoms["id"], "x0": x0, "y0": y0})
    merged = now.merge(before, on="id", how="left")
    atoms = current.atoms.copy()
    atoms["ux_mm"] = (merged["x"] - merged["x0"]).to_numpy() * 1e3
    atoms["uy_mm"] = (merged["y"] - merged["y0"]).to_numpy() * 1e3
    return atoms


def snapshot_panels(run_dir: Path, meta_row: pd.Series) -> list:
    """Packed (by diameter), compacted (settlement since packing), sheared (horizontal
    displacement since compaction) -- whichever of the three files exist."""
    specimen = runfolder.specimen_folder(run_dir, meta_row["specimen_id"]) / rawfiles.PACKED_DATA
    test_dir = runfolder.test_folder(run_dir, meta_row["test_id"])
    files = {}
    for name, path in (("packed", specimen), ("compacted", test_dir / rawfiles.COMPACTED_DATA),
                       ("sheared", test_dir / rawfiles.SHEARED_DATA)):
        if path.exists():
            try:
                files[name] = readers.read_data_file(path)
            except runfolder.RunFolderError as error:
                warnings.warn(f"snapshot skipped: {error}", stacklevel=2)
    panels = []
    if "packed" in files:
        atoms = files["packed"].atoms.assign(d_mm=lambda a: a["diameter_m"] * 1e3)
        panels.append(("after packing", atoms, "d_mm", "diameter (mm)"))
    if "compacted" in files:
        if "packed" in files:
            atoms = _matched(files["compacted"], files["packed"])
            panels.append(("after compaction", atoms, "uy_mm", "vertical displacement since packing (mm)"))
        else:
            panels.append(("after compaction", files["compacted"].atoms, None, ""))
    if "sheared" in files:
        if "compacted" in files:
            atoms = _matched(files["sheared"], files["compacted"])
            panels.append(("after shear", atoms, "ux_mm", "horizontal displacement in shear (mm)"))
        else:
            panels.append(("after shear", files["sheared"].atoms, None, ""))
    return panels


def make_figures(run_dir: Path, result: analysis.RunAnalysis, snapshots: str = "seed0",
                 out_dir: Path | None = None) -> dict[str, list[tuple[str, Path]]]:
    """Every figure, saved as PNG in out_dir (default run_dir); returns (caption, path)
    grouped by section."""
    out_dir = Path(out_dir or run_dir)
    results = result.results
    figures: dict[str, list[tuple[str, Path]]] = {"tau": [], "mohr": [], "dilatancy": [],
                                                  "snapshots": []}
    for (n, sigma), tests in results.groupby(["n_particles", "sigma_kpa"], sort=True):
        curves = _long_curves(result, tests)
        title = f"{int(n)} particles, σ = {sigma:g} kPa"
        figure = plots.tau_displacement_figure(curves, tests, f"τ–displacement: {title}")
        path = _save(figure, out_dir / runfolder.TAU_FIGURE.format(n=int(n), sigma_kpa=sigma))
        figures["tau"].append((title, path))
    for n, tests in results.groupby("n_particles", sort=True):
        paper_points = paper.tau_peak_table()
        paper_points = paper_points[paper_points["n_particles"] == int(n)]
        figure = plots.mohr_coulomb_figure(tests, result.phi[result.phi["n_particles"] == n],
                                           f"σ–τ_f, {int(n)} particles", paper=paper_points)
        figures["mohr"].append((f"{int(n)} particles",
                                _save(figure, out_dir / runfolder.MOHR_FIGURE.format(n=int(n)))))
        figure = plots.dilatancy_figure(_long_curves(result, tests),
                                        f"dilatancy, {int(n)} particles")
        figures["dilatancy"].append((f"{int(n)} particles", _save(
            figure, out_dir / runfolder.DILATANCY_FIGURE.format(n=int(n)))))
    if snapshots != "none":
        chosen = results
        if snapshots == "seed0":
            first = results.groupby(["law", "n_particles"])["seed"].transform("min")
            chosen = results[results["seed"] == first]
        for _, row in chosen.iterrows():
            panels = snapshot_panels(run_dir, row)
            if not panels:
                continue
            title = (f"{row['test_id']}: {row['law']}, {int(row['n_particles'])} particles, "
                     f"σ = {row['sigma_kpa']:g} kPa")
            figure = plots.specimen_figure(panels, title)
            path = _save(figure,
                         out_dir / runfolder.SNAPSHOT_FIGURE.format(test=_slug(row["test_id"])))
            figures["snapshots"].append((title, path))
    visual_found = visual_figures(run_dir, result, out_dir)
    if visual_found:    # (a key only when there are such figures: their sizes vary)
        figures["visual"] = visual_found
    return figures


def visual_figures(run_dir: Path, result: analysis.RunAnalysis,
                   out_dir: Path) -> list[tuple[str, Path]]:
    """For every test with visual frames (docs/visualise.md): the force network at the
    frame nearest the peak (or the start of the plateau) and at the end of the shear, and
    the map of accumulated rotation at the end."""
    found = []
    for _, row in result.results.iterrows():
        test_dir = runfolder.test_folder(run_dir, row["test_id"])
        curve = result.curves.get(row["test_id"])
        if curve is None or not len(curve) or not visual.usable_steps(test_dir):
            continue
        frames = visual.report_frames(test_dir, curve, bool(row["distinct_peak"]),
                                      float(row["disp_at_peak_mm"]), float(row["tau_cv_kpa"]))
        first = visual.load_frame(test_dir, visual.usable_steps(test_dir)[0], contacts=False)
        if not frames or first is None:
            continue
        try:
            split = runfolder.read_test(test_dir).split_height_m
        except (OSError, runfolder.RunFolderError):
            split = None
        title = (f"{row['test_id']}: {row['law']}, {int(row['n_particles'])} particles, "
                 f"σ = {row['sigma_kpa']:g} kPa")
        panels = [(label, frame.atoms, visual.with_positions(frame)) for label, frame in frames]
        figure = plots.force_network_figure(panels, f"force network, {title}", split)
        slug = _slug(row["test_id"])
        found.append((f"force network, {title}",
                      _save(figure, out_dir / runfolder.FORCES_FIGURE.format(test=slug))))
        label, end = frames[-1]
        atoms = visual.displacement_since(end, first)
        figure = plots.rotation_map_figure(atoms, visual.rotation_profile(atoms),
                                           f"{title}\nrotation since the start, at the {label}", split)
        found.append((f"rotation, {title}",
                      _save(figure, out_dir / runfolder.ROTATION_FIGURE.format(test=slug))))
    return found


# --------------------------------------------------------------------------- the report
def warning_lines(results: pd.DataFrame, skipped: list[str], notes: list[str]) -> list[str]:
    """The report's "Warnings" section (none when there is nothing to warn of): incomplete,
    flagged, imprecise and unstable tests, then what the analysis skipped and noted."""
    incomplete = results[~results["complete"].astype(bool)]
    flagged = results[results["complete"].astype(bool)
                      & results["strength_state"].isin(["no_steady_strength", "unfinished"])]
    # critical states admitted at the hard limit though too noisy for the stop rule
    imprecise = results[results["complete"].astype(bool)
                        & (results["strength_state"] == "critical_state")
                        & results["strength_reason"].astype(str).str.startswith(strength.IMPRECISE_REASON)]
    # a finding of the diagnostics; a test that has not run to its end without one is
    # an incomplete test above, not an unstable one
    unstable = results[diagnostics.stability_verdicts(results).eq(False)]
    if not (len(incomplete) or len(flagged) or len(imprecise) or len(unstable) or skipped
            or notes):
        return []
    lines = ["## Warnings", ""]
    for _, r in incomplete.iterrows():
        lines.append(f"- incomplete test `{r['test_id']}`: {r['incomplete_reason']}")
    for _, r in flagged.iterrows():
        what = ("**no steady strength**" if r["strength_state"] == "no_steady_strength"
                else "unfinished (hard limit before the stop rule)")
        lines.append(f"- `{r['test_id']}`: {what}: {r['strength_reason']}")
    for _, r in imprecise.iterrows():
        lines.append(f"- `{r['test_id']}`: imprecise critical state: {r['strength_reason']}")
    for _, r in unstable.iterrows():
        lines.append(f"- **unstable region** `{r['test_id']}`: {r['warnings']} "
                     "(checks and limits: docs/stability.md)")
    lines += [f"- {message}" for message in skipped]
    lines += [f"- {message}" for message in notes if message not in skipped]
    lines.append("")
    return lines


def build_report(run_dir: str | Path, command: str, snapshots: str = "seed0",
                 run_cmd: str | None = None, headline_to: list[str] | None = None) -> Path:
    """Write run_dir/report.md and its figures; returns the report's path. The report's
    headline lines (:func:`headline`) are appended to ``headline_to`` when given."""
    run_dir = Path(run_dir)
    settings, analyze_command = load_settings(run_dir)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = analysis.analyze_run(run_dir, settings)
        figures = make_figures(run_dir, result, snapshots)
    notes = [str(w.message) for w in caught]
    run_cmd = run_cmd or run_command(run_dir)
    results = result.results
    lines = [f"# shearbox report: `{run_dir.name}`", ""]
    lines += ["## How this was made", "", "```"]
    lines.append(run_cmd or "# the run command is not recorded in "
                 f"{run_dir.name}/{runfolder.STUDY_FILE}")
    lines.append(analyze_command or f"# (no {runfolder.ANALYSIS_FILE}: default analysis settings)")
    lines += [command, "```", ""]
    s = settings
    lines += [
        "Rules (docs/analysis.md). Each shear runs until its stop rule is met (the peak "
        "passed, then a critical-state window — the last half of the shear — without trend "
        "in τ or plate height and with a precise mean) or its hard limit (where a window that "
        "misses only the precision, by less than twice, still counts). τ_cv = mean τ over "
        "that window, ± its standard error from three batch means (its 95 % interval, "
        "Student's t with 2 degrees of freedom, is tau_cv_low_kpa–tau_cv_high_kpa in "
        "results.csv; a window with fewer effective samples than the interval's valid range "
        "is flagged imprecise). τ_f = "
        "the distinct peak where one stands above τ_cv by more than twice the plateau's noise "
        f"(the largest τ after a moving median over {s.peak_window_m * 1e3:g} mm, before the "
        "window), otherwise τ_cv. A test whose τ does not settle to a positive plateau, or "
        "whose plate keeps sinking, has **no steady strength** and enters no φ. Dilatancy: "
        "plate rise Δh since the start of shear; ψ_max = max atan(dΔh/dx). Inertial number "
        f"I = γ̇ d50 √(ρ/σ) with γ̇ = V / ({s.band_thickness_d50:g} d50). φ from eq. (10) on "
        "the nominal σ; tests that reached the hard limit before the stop rule (unfinished) "
        "and incomplete tests are "
        + ("included on request." if s.include_incomplete else "excluded from the fits."),
        "",
    ]
    if (note := engine_note(run_dir)) is not None:
        lines += [note, ""]
    answer = headline(results, settings)
    if headline_to is not None:
        headline_to.extend(answer)
    if answer:
        lines += ["## Headline", "", "φ_cv over specimens (the specimens are the repeats), "
                  "the other laws against the spring law on the same specimens: *resolved* "
                  "when the interval excludes zero, *the same* only after an equivalence test "
                  "against the margin, otherwise *not resolved*.", ""]
        lines += [f"- {line}" for line in answer] + [""]
    lines += warning_lines(results, result.skipped, notes)
    lines += ["## Shear strength τ_f (kPa)", "",
              "Mean ± standard deviation over the seeds whose test reached its critical state. The paper's values "
              f"({paper.SOURCE}) stand beside ours where its particle count and load are the "
              "same; its spring conversion is set against both `spring` and "
              "`spring_literal`.", "", markdown_table(strength_table(results)), ""]
    lines += [_conditions_note(run_dir, results), ""]
    lines += ["## Angle of shear resistance φ", "",
              "Eq. (10), τ_f = c + σ tan φ, fitted through the origin (c = 0, as the paper's "
              "printed values imply) and with free c; ± is the standard error (delta method on "
              "the slope). φ_cv is the same fit (c = 0) on the critical-state τ_cv. The seed "
              "CIs are t-intervals of the per-seed φ (c = 0).", "",
              markdown_table(phi_report_table(result.phi)), ""]
    lines += ["## τ–displacement curves (cf. the paper's Figs. 5–12)", ""]
    lines += [f"![{caption}]({path.name})" for caption, path in figures["tau"]] + [""]
    lines += ["## σ–τ_f with fitted lines (cf. Figs. 13–14)", ""]
    lines += [f"![{caption}]({path.name})" for caption, path in figures["mohr"]] + [""]
    lines += ["## Dilatancy", ""]
    lines += [f"![{caption}]({path.name})" for caption, path in figures["dilatancy"]] + [""]
    lines += ["## Every test (with its inertial number I, the quasi-static check)", "",
              markdown_table(test_table(results)), ""]
    lines += [f"Largest I: {results['inertial_number'].max():.2e} "
              "(I < 1e-3 is the usual quasi-static bound; docs/speed_accuracy.md measures how "
              "much φ moves with the velocity)." if len(results) else "", ""]
    lines += ["Stability columns (docs/stability.md): chatter = share of persistent contacts "
              "whose tangential force flips sign every step in 4-step windows during the "
              "shear; overlap = largest overlap in those windows over the smaller diameter; "
              "KE ratio = median grain kinetic energy over the last quarter of the shear over "
              "that of the specimen moving at V; stable = every check passed.", ""]
    if figures["snapshots"]:
        lines += ["## Specimens after packing, compaction and shear (cf. Figs. 2–4)", "",
                  "Discs to scale; walls and plate grey. Colour: diameter after packing; "
                  "vertical displacement since packing after compaction; horizontal "
                  "displacement since compaction after shear (the shear band is where the "
                  "colour changes), matched by atom id.", ""]
        lines += [f"![{caption}]({path.name})\n" for caption, path in figures["snapshots"]]
    if figures.get("visual"):
        lines += ["## Force chains and rotations", "",
                  "For the tests whose case asked for visual frames (output.visual_tests; "
                  "docs/visualise.md). Force network: every contact as a segment between the "
                  "two centres, its width proportional to the normal force (one scale for "
                  "both panels), at the frame nearest the distinct peak (or, without one, "
                  f"where the smoothed τ first comes within {100 * visual.PLATEAU_TOLERANCE:g}% "
                  "of τ_cv) and at the end of "
                  "the shear. Rotation: each disc's rotation accumulated since the start of "
                  "the shear, and its median over slices one mean diameter high: the shear "
                  "band is where the discs turn. Film: `shearbox movie "
                  f"{run_dir} --test ID`.", ""]
        lines += [f"![{caption}]({path.name})\n" for caption, path in figures["visual"]]
    path = runfolder.report_path(run_dir)
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path


def engine_note(run_dir: Path) -> str | None:
    """What the run's engine does not measure (Engine.not_measured), or None: an engine
    that measures everything, a folder without its case, or an engine this version of
    shearbox does not know."""
    try:
        return engines.get(runfolder.engine_name(run_dir)).not_measured
    except (FileNotFoundError, engines.UnknownEngineError):
        return None


def _conditions_note(run_dir: Path, results: pd.DataFrame) -> str:
    """Whether the box width and grain sizes are the paper's too (20 cm; 0.2–0.4 cm)."""
    widths, sizes = set(), set()
    for _, row in results.iterrows():
        try:
            meta = runfolder.read_test(runfolder.test_folder(run_dir, row["test_id"])).as_dict()
        except (FileNotFoundError, runfolder.RunFolderError):
            continue
        widths.add(round(float(meta.get("width_m", math.nan)) * 100, 3))
        sizes.add((round(float(meta.get("d_min_m", math.nan)) * 100, 3),
                   round(float(meta.get("d_max_m", math.nan)) * 100, 3)))
    same = widths == {20.0} and sizes == {(0.2, 0.4)}
    return ("Box width and grain sizes: " + ", ".join(f"{w:g} cm" for w in sorted(widths))
            + "; diameters " + ", ".join(f"{a:g}–{b:g} cm" for a, b in sorted(sizes))
            + (" (the paper's)." if same else " (the paper: 20 cm, 0.2–0.4 cm; compare with care)."))
