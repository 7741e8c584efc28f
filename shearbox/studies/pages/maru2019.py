"""The figures and tables of docs/results/maru2019.md, from the run folders of the study
redone to the critical state.

    python bench/maru2019_page.py runs/maru2019_cs runs/maru2019_cs_hertz \
        -o docs/results/maru2019_figures [--sizes runs/maru2019_cs_n2000 runs/maru2019_cs_n3000]

Each folder is analysed afresh (shearbox.reduction.analysis, the rules of docs/analysis.md); the
tests of all folders are pooled by law. Writes

* ``tau_displacement.png``: τ (moving median) against shear displacement, one panel per
  load, every sheared test (law = colour, specimen = line style), its critical-state window
  as a bar at τ_cv, and the paper's τ_f (Table 3) for the same method as a dotted line;
* ``envelopes.png``: τ_cv against σ per law, flagged tests (hard limit before the stop rule)
  as open markers, the fit through the origin of the finished tests, and Table 3's τ_f;
* ``phi_per_specimen.png``: φ_cv per specimen (fit through the origin of that specimen's
  finished tests, ± its SE where it has 3 loads or more) and the mean with its t interval;
* ``tests.csv`` (one row per test) and ``specimens.csv`` (one row per law and specimen),
* with ``--sizes``: ``size.png`` and ``sizes.csv``, φ_cv of the spring law per specimen
  against the particle count (the first folder's 1500 discs beside the others),

and prints the markdown tables the page quotes. Nothing here is a new rule: which tests
enter φ is analysis.usable_tests; φ per specimen is statistics.fit_through_origin.
"""

from __future__ import annotations

import argparse
import json
import math
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from shearbox.physics import paper  # noqa: E402
from shearbox.model import case
from shearbox.reduction import analysis, statistics, strength
from shearbox.output import plots, report
from shearbox.studies import compare
from shearbox.run import study

LINE_STYLES = ["-", "--", ":", "-."]


def protocol(folder: Path) -> str:
    """A folder's resolved case less what may differ between pooled folders
    (shearbox.studies.compare.POOLED_FREELY: the names, seeds, laws and films): two folders with the
    same protocol are more specimens of one series (cases/maru2019_cs_hertz.toml's
    specimen 1 and _hertz_s23.toml's 2-3)."""
    flat = case.flatten(compare.resolved_case(folder))
    kept = {key: value for key, value in flat.items()
            if not compare.is_named(key, compare.POOLED_FREELY)}
    return json.dumps(kept, sort_keys=True, default=str)


def load(folders: list[Path]) -> tuple[pd.DataFrame, dict[tuple[str, str], pd.DataFrame]]:
    """Pooled results and curves of every sheared test (tests not yet sheared dropped)."""
    frames, curves = [], {}
    first_of_protocol: dict[str, str] = {}
    for folder in folders:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = analysis.analyze_run(folder)
        results = result.results.copy()
        results["run"] = folder.name
        results["protocol"] = first_of_protocol.setdefault(protocol(folder), folder.name)
        frames.append(results)
        curves.update({(folder.name, test_id): curve for test_id, curve in result.curves.items()})
    results = pd.concat(frames, ignore_index=True)
    # a law run under two protocols is two series, labelled by the protocol's first folder;
    # folders of one protocol (other specimens) pool into one series
    protocols_of_law = results.groupby("law")["protocol"].nunique()
    results["series"] = [law if protocols_of_law[law] == 1 else f"{law} [{run}]"
                         for law, run in zip(results["law"], results["protocol"])]
    return results, curves


def sheared_only(results: pd.DataFrame) -> pd.DataFrame:
    """The tests with a shear series (for the curves and the test table; the statistics
    take every test, so that a load not yet sheared still counts as missing)."""
    return results[results["n_samples"].fillna(0).astype(int) > 0].reset_index(drop=True)


def specimen_phis(results: pd.DataFrame, admit: str,
                  loads=None) -> tuple[pd.DataFrame, list[str]]:
    """φ_cv and φ_f per series and specimen under the library's one rule
    (shearbox.reduction.statistics.specimen_phis: a specimen counts only with a usable test at every
    load of its series); ``admit`` "critical_state" (the stop rule met) or "finished"
    (flagged tests that reached the hard limit included); ``loads``: the loads every
    specimen must have (default: every load of its series)."""
    cv, left_out = statistics.specimen_phis(results, by=("series",), value="tau_cv_kpa",
                                            admit=admit, loads=loads)
    peak, _ = statistics.specimen_phis(results, by=("series",), value="tau_f_kpa", admit=admit,
                                       loads=loads)
    merged = cv.rename(columns={"phi_deg": "phi_cv_deg", "phi_se_deg": "phi_cv_se_deg"}).merge(
        peak[["series", "specimen", "phi_deg", "phi_se_deg"]].rename(
            columns={"phi_deg": "phi_f_deg", "phi_se_deg": "phi_f_se_deg"}),
        on=["series", "specimen"], how="left")
    merged["admit"] = admit
    return merged, left_out


def tau_figure(results, curves, colours):
    loads = sorted(results["sigma_kpa"].unique())
    cols = 2 if len(loads) > 1 else 1
    rows = math.ceil(len(loads) / cols)
    figure, axes = plt.subplots(rows, cols, figsize=(11, 3.6 * rows), squeeze=False)
    seeds = sorted(results["seed"].unique())
    for ax, sigma in zip(axes.flat, loads):
        for _, test in results[results["sigma_kpa"] == sigma].iterrows():
            curve = curves[(test["run"], test["test_id"])]
            style = LINE_STYLES[seeds.index(test["seed"]) % len(LINE_STYLES)]
            flag = "" if test["strength_state"] == strength.CRITICAL_STATE else f" ({test['strength_state']})"
            ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], style, lw=0.9,
                    color=colours[test["series"]], label=f"{test['series']} s{test['seed']}{flag}")
            if math.isfinite(test["tau_cv_kpa"]):
                ax.plot([test["cv_start_mm"], test["cv_end_mm"]], [test["tau_cv_kpa"]] * 2,
                        color=colours[test["series"]],
                        **plots.window_bar_style(test["strength_state"], width=4, alpha=0.45))
        for method, ls in (("spring", (0, (1, 1))), ("distance", (0, (3, 1, 1, 1)))):
            value = paper.paper_tau_peak(method, 1500, sigma)
            if value is not None:
                ax.axhline(value, color="k", ls=ls, lw=0.8, label=f"paper {method} τ_f (Table 3)")
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_title(f"σ = {sigma:g} kPa")
        ax.set_xlabel("shear displacement [mm]")
        ax.set_ylabel("τ [kPa]")
        ax.legend(fontsize=6, loc="lower right", ncol=2)
    for ax in list(axes.flat)[len(loads):]:
        ax.set_visible(False)
    figure.suptitle("τ (moving median 0.25 mm) to the stop rule or the 15 mm limit; "
                    "bars: critical-state window at τ_cv (dotted: the window's mean of a test "
                    "without steady strength)", fontsize=9)
    figure.tight_layout()
    return figure


def envelope_figure(results, colours):
    figure, ax = plt.subplots(figsize=(6.5, 4.8))
    sigma_max = results["sigma_kpa"].max()
    for law, group in results.groupby("series"):
        finished = group["strength_state"] == strength.CRITICAL_STATE
        flagged = group["strength_state"] == strength.UNFINISHED
        for mask, face in ((finished, colours[law]), (flagged, "none")):
            part = group[mask]
            ax.errorbar(part["sigma_kpa"], part["tau_cv_kpa"], yerr=part["tau_cv_se_kpa"],
                        fmt="o", mfc=face, mec=colours[law], ecolor=colours[law], ms=5, capsize=2)
        # the fit takes what every φ of the study takes (statistics.usable): a specimen
        # without steady strength at one load gives no test to it
        used = group[statistics.usable(group, "critical_state", value="tau_cv_kpa")]
        if len(used):
            fit = statistics.fit_through_origin(used["sigma_kpa"], used["tau_cv_kpa"])
            s = np.linspace(0, sigma_max * 1.05, 10)
            ax.plot(s, fit.slope * s, color=colours[law], lw=1,
                    label=f"{law}: φ_cv = {fit.phi_deg:.1f}° ({len(used)} finished tests)")
        elif finished.any():
            ax.plot([], [], "o", color=colours[law],
                    label=f"{law}: no φ (a specimen without steady strength)")
    table = paper.tau_peak_table()
    for method, marker in (("spring", "s"), ("distance", "^")):
        rows = table[(table["paper_method"] == method) & (table["n_particles"] == 1500)]
        ax.plot(rows["sigma_kpa"], rows["tau_peak_kpa"], marker, color="k", mfc="none",
                label=f"paper τ_f, {method} (Table 3)")
    ax.set_xlim(0, sigma_max * 1.05)
    ax.axhline(0, color="0.7", lw=0.5)
    ax.set_xlabel("σ (nominal) [kPa]")
    ax.set_ylabel("τ_cv [kPa]")
    ax.set_title("Critical-state envelopes (open: hard limit before the stop rule)", fontsize=9)
    ax.legend(fontsize=7)
    figure.tight_layout()
    return figure


def phi_figure(strict, flagged, colours, level=0.95):
    """φ_cv per specimen: filled where the stop rule was met at every load, open where
    tests flagged at the hard limit are included; the mean ± t interval of each set."""
    figure, ax = plt.subplots(figsize=(6.5, 4.2))
    laws = sorted(set(strict["series"]) | set(flagged["series"]))
    for i, law in enumerate(laws):
        for phis, offset, face, marker in ((strict, -0.12, None, "D"), (flagged, 0.12, "none", "s")):
            part = phis[(phis["series"] == law) & np.isfinite(phis["phi_cv_deg"])]
            x = i + offset + np.linspace(-0.05, 0.05, max(len(part), 1))[:len(part)]
            ax.errorbar(x, part["phi_cv_deg"], yerr=part["phi_cv_se_deg"], fmt="o",
                        color=colours[law], mfc=face or colours[law], capsize=2)
            for xi, (_, row) in zip(x, part.iterrows()):
                ax.annotate(f"s{row['seed']}", (xi, row["phi_cv_deg"]), fontsize=6,
                            xytext=(3, 3), textcoords="offset points")
            interval = statistics.mean_interval(part["phi_cv_deg"], level)
            if math.isfinite(interval.low):
                ax.errorbar([i + 2.2 * offset], [interval.mean],
                            yerr=[[interval.mean - interval.low], [interval.high - interval.mean]],
                            fmt=marker, color="k", mfc=face or "k", capsize=3)
    for value, name in ((paper.paper_phi("spring", 1500), "paper spring (Table 3)"),
                        (paper.paper_phi("distance", 1500), "paper distance (Table 3)")):
        ax.axhline(value, color="k", ls=":", lw=0.8)
        ax.annotate(name, (len(laws) - 0.5, value), fontsize=6, va="bottom", ha="right")
    ax.axhline(27.0, color="0.5", ls="--", lw=0.8)
    ax.annotate("interparticle 27°", (len(laws) - 0.5, 27.0), fontsize=6, va="bottom", ha="right")
    ax.set_xticks(range(len(laws)), laws, fontsize=7)
    ax.set_xlim(-0.5, len(laws) - 0.5)
    ax.set_ylabel("φ_cv per specimen [deg]")
    ax.set_title("φ_cv per specimen, every load sheared to its end\n(filled: stop rule met; "
                 "open: hard-limit tests included; black: mean ± 95 % t interval)", fontsize=8)
    figure.tight_layout()
    return figure


def size_series(folders: list[Path], analysed: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """φ_cv of the spring law per specimen in each ``--sizes`` folder (the paper's box with
    2000 discs, the box scaled with the count), and the tests they rest on. One row per
    specimen: n_particles, box width, φ_cv ± SE, whether flagged tests entered it.
    ``analysed``: the pooled results :func:`load` made (a folder among them is not
    analysed again)."""
    rows, tests = [], []
    for folder in folders:
        if folder.name in set(analysed["run"]):
            results = analysed[analysed["run"] == folder.name]
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                results = analysis.analyze_run(folder).results
        results = results[results["law"] == "spring"].assign(series=folder.name)
        if results.empty:
            continue
        width_cm = 100 * study.load_run_folder(folder).model.box.width_m
        tests.append(sheared_only(results).assign(width_cm=width_cm))
        for admit in ("critical_state", "finished"):
            phis, _ = specimen_phis(results, admit)
            for _, row in phis.iterrows():
                rows.append({"series": folder.name, "n_particles": int(results["n_particles"].iloc[0]),
                             "width_cm": width_cm, "seed": row["seed"], "admit": admit,
                             "phi_cv_deg": row["phi_cv_deg"], "phi_cv_se_deg": row["phi_cv_se_deg"]})
    columns = ["series", "n_particles", "width_cm", "seed", "admit", "phi_cv_deg", "phi_cv_se_deg"]
    return (pd.DataFrame(rows, columns=columns),
            pd.concat(tests, ignore_index=True) if tests else pd.DataFrame())


def size_differences(phis: pd.DataFrame) -> list[str]:
    """Each --sizes series against the first folder's (1500 discs), per admit rule: the
    difference of the mean φ_cv over specimens and Welch's p (different specimens, so not
    paired). Two or more specimens a side, else the line says so."""
    lines = []
    if not len(phis):
        return lines
    reference = phis["series"].iloc[0]
    for admit, rule in phis.groupby("admit", sort=False):
        base = rule.loc[rule["series"] == reference, "phi_cv_deg"]
        for series, group in rule.groupby("series", sort=False):
            if series == reference:
                continue
            part = group["phi_cv_deg"]
            if len(base) < 2 or len(part) < 2:
                lines.append(f"- {series} − {reference} ({admit}): too few specimens for a test "
                             f"({len(part)} against {len(base)})")
                continue
            _, p_value = statistics.welch(part, base)
            lines.append(f"- {series} − {reference} ({admit}): {part.mean() - base.mean():+.2f}° "
                         f"(Welch p = {p_value:.2f}; {len(part)} against {len(base)} specimens)")
    return lines


def size_figure(phis: pd.DataFrame, level=0.95):
    """φ_cv per specimen against the particle count (spring law): the paper's box (20 cm)
    and the box scaled with the count told apart; the paper's spring φ of Tables 3-4 and
    the interparticle 27° beside them."""
    figure, ax = plt.subplots(figsize=(6.5, 4.2))
    for (width, admit), part in phis.groupby(["width_cm", "admit"]):
        marker = "o" if abs(width - 20.0) < 0.5 else "s"
        face = None if admit == "critical_state" else "none"
        shift = -0.012 if admit == "critical_state" else 0.012
        x = part["n_particles"] * (1 + shift)
        ax.errorbar(x, part["phi_cv_deg"], yerr=part["phi_cv_se_deg"], fmt=marker, ms=5,
                    color="C0" if marker == "o" else "C1", mfc=face, capsize=2,
                    label=f"box {width:.0f} cm, {'stop rule met' if face is None else 'flagged included'}")
        for n, group in part.groupby("n_particles"):
            interval = statistics.mean_interval(group["phi_cv_deg"], level)
            if math.isfinite(interval.low):
                ax.errorbar([n * (1 + 3 * shift)], [interval.mean],
                            yerr=[[interval.mean - interval.low], [interval.high - interval.mean]],
                            fmt="_", color="k", ms=12, capsize=3)
    for n in sorted(paper.TABLE_OF):
        ax.plot([n], [paper.paper_phi("spring", n)], "x", color="k", ms=7)
        ax.annotate(f"paper ({paper.TABLE_OF[n]})", (n, paper.paper_phi("spring", n)),
                    fontsize=6, xytext=(4, -8), textcoords="offset points")
    ax.axhline(27.0, color="0.5", ls="--", lw=0.8)
    ax.set_xscale("log")
    counts = sorted(set(phis["n_particles"]) | set(paper.TABLE_OF))
    ax.set_xticks(counts, [str(n) for n in counts])
    ax.minorticks_off()
    ax.set_xlim(min(counts) / 1.15, max(counts) * 1.15)
    ax.annotate("interparticle 27°", (min(counts) / 1.1, 27.0), fontsize=6, va="bottom")
    ax.set_xlabel("discs in the specimen")
    ax.set_ylabel("φ_cv per specimen [deg]")
    ax.set_title("Spring law: φ_cv against the particle count (black: mean ± 95 % t interval)",
                 fontsize=8)
    ax.legend(fontsize=6, loc="lower right")
    figure.tight_layout()
    return figure


def markdown(frame: pd.DataFrame) -> str:
    """A pipe table with one decimal (shearbox.output.report's cells and table)."""
    return report.markdown_table(frame.map(report.format_value))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--sizes", nargs="*", type=Path, default=[],
                        help="run folders of the spring law at other particle counts (the "
                             "paper's 2000 discs, the count series); the first folder "
                             "(1500 discs) joins them in size.png and sizes.csv")
    args = parser.parse_args(argv)
    every, curves = load(args.folders)
    results = sheared_only(every)
    args.output.mkdir(parents=True, exist_ok=True)
    colours = plots.law_colours(sorted(results["series"].unique()))
    strict, strict_out = specimen_phis(every, "critical_state")
    flagged, flagged_out = specimen_phis(every, "finished")
    for name, figure in (("tau_displacement.png", tau_figure(results, curves, colours)),
                         ("envelopes.png", envelope_figure(results, colours)),
                         ("phi_per_specimen.png", phi_figure(strict, flagged, colours))):
        report.save_png(figure, args.output / name, dpi=130)
        plt.close(figure)
    columns = ["test_id", "series", "seed", "sigma_kpa", "strength_state", "disp_reached_mm",
               "tau_f_kpa", "distinct_peak", "tau_cv_kpa", "tau_cv_se_kpa", "cv_start_mm",
               "cv_end_mm", "side_wall_share_cv", "coordination_end", "sliding_fraction_end"]
    tests = results[columns].sort_values(["series", "seed", "sigma_kpa"])
    tests.to_csv(args.output / "tests.csv", index=False)
    specimens = pd.concat([strict, flagged], ignore_index=True)
    specimens.to_csv(args.output / "specimens.csv", index=False)
    print(f"## tests ({len(tests)} sheared)\n")
    print(markdown(tests.drop(columns=["test_id"])))
    for title, frame, left_out in (("stop rule met at every load", strict, strict_out),
                                   ("flagged tests included", flagged, flagged_out)):
        print(f"\n## φ per specimen ({title})\n")
        print(markdown(frame.drop(columns=["admit"])) if len(frame) else "(none yet)")
        for line in left_out:
            print(f"- left out: {line}")
        for series, part in frame.groupby("series"):
            interval = statistics.mean_interval(part["phi_cv_deg"])
            print(f"- {series}: φ_cv over {len(part)} specimen(s) {interval.mean:.2f}° "
                  f"(95 % interval {interval.low:.2f} to {interval.high:.2f})")
    written = "tau_displacement.png, envelopes.png, phi_per_specimen.png, tests.csv, specimens.csv"
    if args.sizes:
        sizes, size_tests = size_series([args.folders[0], *args.sizes], every)
        figure = size_figure(sizes)
        report.save_png(figure, args.output / "size.png", dpi=130)
        plt.close(figure)
        sizes.to_csv(args.output / "sizes.csv", index=False)
        print("\n## the spring law against the particle count (φ_cv per specimen)\n")
        print(markdown(sizes) if len(sizes) else "(none yet)")
        for (series, admit), part in sizes.groupby(["series", "admit"]):
            interval = statistics.mean_interval(part["phi_cv_deg"])
            print(f"- {series} ({admit}): {len(part)} specimen(s), φ_cv {interval.mean:.2f}° "
                  f"(95 % interval {interval.low:.2f} to {interval.high:.2f})")
        for line in size_differences(sizes):
            print(line)
        if len(size_tests):
            print("\n### their tests\n")
            print(markdown(size_tests[["series", "seed", "sigma_kpa", "strength_state",
                                       "disp_reached_mm", "tau_cv_kpa", "tau_cv_se_kpa"]]
                           .sort_values(["series", "seed", "sigma_kpa"])))
        written += ", size.png, sizes.csv"
    print(f"\nwrote {args.output}/{written}")
    return 0
