"""Figures: DataFrames in, matplotlib Figures out. Reads no files, writes none (the caller
saves them). Every figure has a fixed size in inches at ``DPI``, so a saved PNG has a
known pixel size (``pixel_size``)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

DPI = 100
CURVE_SIZE = (8.0, 5.0)         # inches: tau-displacement, Mohr-Coulomb
DILATANCY_PANEL = (4.0, 4.0)    # inches per load panel
SNAPSHOT_PANEL = (5.5, 4.5)     # inches per snapshot panel
WALL_GREY = "0.6"
LAW_ORDER = ("spring", "spring_literal", "distance", "hertz_mindlin")


def pixel_size(figure: Figure) -> tuple[int, int]:
    """(height, width) in pixels of the figure saved at its dpi without cropping."""
    width, height = figure.get_size_inches()
    return int(round(height * figure.dpi)), int(round(width * figure.dpi))


def law_colours(laws) -> dict[str, tuple]:
    """One colour per law, the same in every figure."""
    cycle = plt.get_cmap("tab10")
    known = {law: cycle(i) for i, law in enumerate(LAW_ORDER)}
    extra = [law for law in sorted(set(laws)) if law not in known]
    known.update({law: cycle(len(LAW_ORDER) + i) for i, law in enumerate(extra)})
    return known


def _new_figure(size) -> tuple[Figure, object]:
    figure = Figure(figsize=size, dpi=DPI)
    return figure, figure.add_subplot()


def tau_displacement_figure(curves: pd.DataFrame, peaks: pd.DataFrame, title: str) -> Figure:
    """tau against shear displacement for one load and particle count, laws overlaid
    (the paper's Figs. 5-12). ``curves``: long form with test_id, law, disp_mm, tau_kpa,
    tau_smooth_kpa; ``peaks``: test_id, law, disp_at_peak_mm, tau_peak_kpa, complete."""
    figure, ax = _new_figure(CURVE_SIZE)
    colours = law_colours(curves["law"].unique() if len(curves) else [])
    labelled = set()
    for test_id, curve in curves.groupby("test_id", sort=True):
        law = curve["law"].iloc[0]
        colour = colours[law]
        ax.plot(curve["disp_mm"], curve["tau_kpa"], color=colour, alpha=0.25, lw=0.6)
        label = law if law not in labelled else None
        labelled.add(law)
        complete = bool(curve["complete"].iloc[0]) if "complete" in curve else True
        ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], color=colour, lw=1.6, label=label,
                ls="-" if complete else "--")
    for _, peak in peaks.iterrows():
        if np.isfinite(peak["tau_peak_kpa"]):
            ax.plot(peak["disp_at_peak_mm"], peak["tau_peak_kpa"], "o" if peak["complete"] else "x",
                    color=colours.get(peak["law"], "k"), ms=7, mfc="none" if peak["complete"] else None)
    ax.set_xlabel("horizontal displacement (mm)")
    ax.set_ylabel("shear stress τ (kPa)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.set_xlim(left=0)
    if labelled:
        ax.legend(title="thin: raw; thick: moving median; o: peak; dashed, x: incomplete",
                  fontsize=8, title_fontsize=8)
    figure.tight_layout()
    return figure


def mohr_coulomb_figure(results: pd.DataFrame, phi: pd.DataFrame, title: str,
                        paper: pd.DataFrame | None = None) -> Figure:
    """Peak strength against normal stress with eq. (10) fitted (Figs. 13-14): solid line
    through the origin, dashed with free c; hollow markers: incomplete tests (not fitted).
    ``paper``: optional paper_method, sigma_kpa, tau_peak_kpa drawn as black marks."""
    figure, ax = _new_figure(CURVE_SIZE)
    colours = law_colours(results["law"].unique() if len(results) else [])
    sigma_max = float(np.nanmax(results["sigma_kpa"])) if len(results) else 1.0
    line_sigma = np.linspace(0, 1.1 * sigma_max, 50)
    for law, group in results.groupby("law", sort=True):
        colour = colours[law]
        done = group[group["complete"].astype(bool)]
        partial = group[~group["complete"].astype(bool)]
        ax.plot(done["sigma_kpa"], done["tau_peak_kpa"], "o", color=colour, label=f"{law}")
        if len(partial):
            ax.plot(partial["sigma_kpa"], partial["tau_peak_kpa"], "o", mfc="none", color=colour,
                    label=f"{law} (incomplete)")
        fit = phi[phi["law"] == law]
        if len(fit):
            row = fit.iloc[0]
            if np.isfinite(row["phi_origin_deg"]):
                ax.plot(line_sigma, np.tan(np.radians(row["phi_origin_deg"])) * line_sigma,
                        "-", color=colour, lw=1.2,
                        label=f"{law}: c=0, φ={row['phi_origin_deg']:.1f}°")
            if np.isfinite(row["phi_free_deg"]):
                ax.plot(line_sigma, row["c_free_kpa"] + np.tan(np.radians(row["phi_free_deg"]))
                        * line_sigma, "--", color=colour, lw=1.0,
                        label=f"{law}: c={row['c_free_kpa']:.1f} kPa, φ={row['phi_free_deg']:.1f}°")
    if paper is not None and len(paper):
        for method, marker in (("spring", "s"), ("distance", "^")):
            sub = paper[paper["paper_method"] == method]
            if len(sub):
                ax.plot(sub["sigma_kpa"], sub["tau_peak_kpa"], marker, color="k", mfc="none",
                        label=f"paper, {method}")
    ax.set_xlim(0, 1.1 * sigma_max)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("normal stress σ (kPa)")
    ax.set_ylabel("peak shear strength τ_f (kPa)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if len(results):
        ax.legend(fontsize=7, loc="upper left")
    figure.tight_layout()
    return figure


def dilatancy_figure(curves: pd.DataFrame, title: str) -> Figure:
    """Plate rise against shear displacement, one panel per load, laws overlaid.
    ``curves``: long form with test_id, law, sigma_kpa, disp_mm, dh_smooth_mm."""
    loads = sorted(curves["sigma_kpa"].unique()) if len(curves) else [np.nan]
    figure = Figure(figsize=(DILATANCY_PANEL[0] * len(loads), DILATANCY_PANEL[1]), dpi=DPI)
    axes = figure.subplots(1, len(loads), sharey=True, squeeze=False)[0]
    colours = law_colours(curves["law"].unique() if len(curves) else [])
    for ax, sigma in zip(axes, loads):
        labelled = set()
        for test_id, curve in curves[curves["sigma_kpa"] == sigma].groupby("test_id", sort=True):
            law = curve["law"].iloc[0]
            ax.plot(curve["disp_mm"], curve["dh_smooth_mm"], color=colours[law],
                    label=law if law not in labelled else None)
            labelled.add(law)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(f"σ = {sigma:g} kPa")
        ax.set_xlabel("horizontal displacement (mm)")
        ax.grid(alpha=0.3)
        if labelled:
            ax.legend(fontsize=8)
    axes[0].set_ylabel("plate rise Δh (mm, + dilation)")
    figure.suptitle(title)
    figure.tight_layout()
    return figure


def draw_discs(ax, atoms: pd.DataFrame, value: str | None = None, cmap: str = "viridis",
               norm=None):
    """Discs to scale (data-unit diameters) on ``ax``: grains (type 1) coloured by the
    column ``value`` (or one colour), walls and plate (types 2-4) grey. Positions in mm.
    Returns the grains' collection (for a colour bar) or None."""
    walls = atoms[atoms["type"] != 1]
    grains = atoms[atoms["type"] == 1]
    grain_collection = None
    # Circle patches live in data coordinates, so they stay to scale however the axes
    # are resized (EllipseCollection's 'xy' units were seen to draw tall boxes too small)
    for part, is_grain in ((walls, False), (grains, True)):
        if not len(part):
            continue
        circles = [Circle((x * 1e3, y * 1e3), 0.5 * d * 1e3) for x, y, d in
                   zip(part["x_m"].to_numpy(), part["y_m"].to_numpy(),
                       part["diameter_m"].to_numpy())]
        collection = PatchCollection(circles, edgecolors="k", linewidths=0.1)
        if not is_grain:
            collection.set_facecolor(WALL_GREY)
        elif value is not None:
            collection.set_array(part[value].to_numpy())
            collection.set_cmap(plt.get_cmap(cmap).with_extremes(bad="0.85"))
            if norm is not None:
                collection.set_norm(norm)
            grain_collection = collection
        else:
            collection.set_facecolor("tan")
        ax.add_collection(collection)
    if len(atoms):
        radius = 0.5 * float(atoms["diameter_m"].max()) * 1e3
        ax.set_xlim(atoms["x_m"].min() * 1e3 - radius, atoms["x_m"].max() * 1e3 + radius)
        ax.set_ylim(atoms["y_m"].min() * 1e3 - radius, atoms["y_m"].max() * 1e3 + radius)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    return grain_collection


def specimen_figure(panels: list[tuple[str, pd.DataFrame, str | None, str]], title: str) -> Figure:
    """Snapshots side by side (Figs. 2-4). Each panel: (title, atoms, value column or
    None, colour-bar label). ``atoms``: type, diameter_m, x_m, y_m and the value column."""
    n = max(1, len(panels))
    figure = Figure(figsize=(SNAPSHOT_PANEL[0] * n, SNAPSHOT_PANEL[1]), dpi=DPI)
    axes = figure.subplots(1, n, squeeze=False)[0]
    for ax, (panel_title, atoms, value, label) in zip(axes, panels):
        cmap = "coolwarm" if value and value.startswith("ux") else "viridis"
        collection = draw_discs(ax, atoms, value, cmap=cmap)
        ax.set_title(panel_title, fontsize=10)
        if collection is not None:
            figure.colorbar(collection, ax=ax, label=label, shrink=0.8)
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    figure.suptitle(title)
    figure.tight_layout()
    return figure
