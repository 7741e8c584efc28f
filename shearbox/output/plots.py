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

from shearbox.reduction import strength  # noqa: E402
# by name: law_colours takes a parameter called laws
from shearbox.physics.laws import LAW_ORDER  # noqa: E402

DPI = 100
CURVE_SIZE = (8.0, 5.0)         # inches: tau-displacement, Mohr-Coulomb
DILATANCY_PANEL = (4.0, 4.0)    # inches per load panel
SNAPSHOT_PANEL = (5.5, 4.5)     # inches per snapshot panel
WALL_GREY = "0.6"
#: the laws in the registry's order (shearbox.physics.laws): each keeps its colour in every figure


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


def spread_labels(targets, gap: float, low: float = 0.0, high: float = 1.0) -> np.ndarray:
    """Heights for a column of labels, each as near its target as the others allow: the
    labels keep the targets' order, stand at least ``gap`` apart and inside [low, high]
    (where they fit: n labels need (n - 1) gap). One pass down pushes each label below the
    one above it; one pass up pulls them back inside the top, so that a crowded column
    fills the height evenly instead of running off its foot."""
    targets = np.clip(np.asarray(targets, float), low, high)
    order = np.argsort(-targets, kind="stable")
    heights = targets[order].copy()
    for i in range(1, len(heights)):
        heights[i] = min(heights[i], heights[i - 1] - gap)
    if len(heights) and heights[-1] < low:
        heights[-1] = low
        for i in range(len(heights) - 2, -1, -1):
            heights[i] = max(heights[i], heights[i + 1] + gap)
    placed = np.empty_like(heights)
    placed[order] = heights
    return placed


def window_bar_style(strength_state: str, width: float, alpha: float) -> dict:
    """Line keywords for the bar at τ_cv over a test's critical-state window: ``width`` and
    ``alpha`` as the figure asks; a test without steady strength has a window mean too,
    but it is no critical state, so its bar is thin and dotted, so as not to be read as one."""
    if strength_state == strength.NO_STEADY_STRENGTH:
        return {"lw": 1.2, "ls": ":", "alpha": 0.9}
    return {"lw": width, "ls": "-", "alpha": alpha, "solid_capstyle": "butt"}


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
        colour = colours.get(peak["law"], "k")
        if bool(peak.get("distinct_peak", False)) and np.isfinite(peak["tau_peak_kpa"]):
            ax.plot(peak["disp_at_peak_mm"], peak["tau_peak_kpa"], "o", color=colour, ms=7,
                    mfc="none")
        start, end = peak.get("cv_start_mm", np.nan), peak.get("cv_end_mm", np.nan)
        if np.isfinite(peak.get("tau_cv_kpa", np.nan)) and np.isfinite(start):
            ax.plot([start, end], [peak["tau_cv_kpa"]] * 2, color=colour,
                    **window_bar_style(peak.get("strength_state"), width=3, alpha=0.6))
        elif not peak["complete"] and np.isfinite(peak["tau_peak_kpa"]):
            ax.plot(peak["disp_at_peak_mm"], peak["tau_peak_kpa"], "x", color=colour, ms=7)
    ax.set_xlabel("horizontal displacement (mm)")
    ax.set_ylabel("shear stress τ (kPa)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.set_xlim(left=0)
    if labelled:
        ax.legend(title="thin: raw; thick: moving median; o: distinct peak; bar: critical "
                        "state τ_cv over its window;\ndotted bar: the window's mean, no "
                        "steady strength; dashed, x: incomplete",
                  fontsize=8, title_fontsize=8)
    figure.tight_layout()
    return figure


def mohr_coulomb_figure(results: pd.DataFrame, phi: pd.DataFrame, title: str,
                        paper: pd.DataFrame | None = None) -> Figure:
    """Strength tau_f against normal stress with eq. (10) fitted (Figs. 13-14): solid line
    through the origin, dashed with free c; hollow markers: tests that did not reach their
    critical state (not fitted); tests without steady strength are not drawn.
    ``paper``: optional paper_method, sigma_kpa, tau_peak_kpa drawn as black marks."""
    figure, ax = _new_figure(CURVE_SIZE)
    colours = law_colours(results["law"].unique() if len(results) else [])
    sigma_max = float(np.nanmax(results["sigma_kpa"])) if len(results) else 1.0
    line_sigma = np.linspace(0, 1.1 * sigma_max, 50)
    for law, group in results.groupby("law", sort=True):
        colour = colours[law]
        state = group["strength_state"].astype(str)
        done = group[state == "critical_state"]
        partial = group[(state != "critical_state") & np.isfinite(group["tau_f_kpa"])]
        ax.plot(done["sigma_kpa"], done["tau_f_kpa"], "o", color=colour, label=f"{law}")
        if len(partial):
            ax.plot(partial["sigma_kpa"], partial["tau_f_kpa"], "o", mfc="none", color=colour,
                    label=f"{law} (unfinished or incomplete, not fitted)")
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
    ax.set_ylabel("shear strength τ_f (kPa)")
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


# --------------------------------------------------------------------------- force network
FORCE_PANEL = (6.0, 4.2)        # inches per force-network panel
FORCE_MAX_WIDTH_PT = 4.0        # line width of the largest normal force, in points
ROTATION_SIZE = (10.0, 4.6)     # inches: rotation map and its profile


def force_widths(forces, scale_n: float, max_width_pt: float = FORCE_MAX_WIDTH_PT) -> np.ndarray:
    """Line widths (points) proportional to the normal forces: ``scale_n`` gets
    ``max_width_pt``; tensile (negative) forces get 0."""
    forces = np.clip(np.asarray(forces, float), 0.0, None)
    if not scale_n > 0:
        return np.zeros_like(forces)
    return max_width_pt * forces / scale_n


def draw_force_network(ax, atoms: pd.DataFrame, contacts: pd.DataFrame, scale_n: float,
                       max_width_pt: float = FORCE_MAX_WIDTH_PT):
    """The discs to scale in pale outline, and every compressive contact as a segment
    between the two centres, its width proportional to the normal force (``scale_n`` N
    draws ``max_width_pt`` points). ``contacts``: fn_n, x_i, y_i, x_j, y_j (m). Returns
    the LineCollection."""
    from matplotlib.collections import LineCollection

    draw_discs(ax, atoms, None)
    for collection in ax.collections:          # discs as a faint backdrop
        collection.set_alpha(0.25)
        collection.set_linewidth(0.05)
    loaded = contacts[contacts["fn_n"] > 0]
    segments = np.stack([loaded[["x_i", "y_i"]].to_numpy() * 1e3,
                         loaded[["x_j", "y_j"]].to_numpy() * 1e3], axis=1) \
        if len(loaded) else np.zeros((0, 2, 2))
    lines = LineCollection(segments, linewidths=force_widths(loaded["fn_n"], scale_n, max_width_pt),
                           colors="k", capstyle="round", zorder=3)
    ax.add_collection(lines)
    return lines


def force_network_figure(panels: list[tuple[str, pd.DataFrame, pd.DataFrame]], title: str,
                         split_y_m: float | None = None) -> Figure:
    """Force chains (Cundall's picture), one panel per frame, one width scale for all:
    the largest normal force over the panels draws FORCE_MAX_WIDTH_PT points. Each panel:
    (title, atoms, contacts with positions)."""
    n = max(1, len(panels))
    height = panel_height(panels[0][1] if panels else pd.DataFrame(), FORCE_PANEL[0], 1.4)
    figure = Figure(figsize=(FORCE_PANEL[0] * n, height), dpi=DPI)
    axes = figure.subplots(1, n, squeeze=False)[0]
    forces = [c["fn_n"].to_numpy() for _, _, c in panels if len(c)]
    scale = float(max((f.max() for f in forces), default=0.0))
    for ax, (panel_title, atoms, contacts) in zip(axes, panels):
        draw_force_network(ax, atoms, contacts, scale)
        if split_y_m is not None:
            ax.axhline(split_y_m * 1e3, color="tab:red", lw=0.6, ls="--")
        loaded = contacts[contacts["fn_n"] > 0]
        mean = float(loaded["fn_n"].mean()) if len(loaded) else float("nan")
        ax.set_title(f"{panel_title}\n{len(loaded)} loaded contacts, mean {mean:.2g} N",
                     fontsize=9)
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    figure.suptitle(f"{title}\nline width ∝ normal force ({FORCE_MAX_WIDTH_PT:g} pt = "
                    f"{scale:.3g} N, the largest); dashed: the split plane", fontsize=10)
    figure.tight_layout()
    return figure


def panel_height(atoms: pd.DataFrame, width_in: float, extra_in: float) -> float:
    """Inches of a panel ``width_in`` wide that shows the specimen to scale without
    white bands, plus ``extra_in`` for titles and labels (2.5-9 inches)."""
    if not len(atoms):
        return width_in * 0.7
    w = float(atoms["x_m"].max() - atoms["x_m"].min())
    h = float(atoms["y_m"].max() - atoms["y_m"].min())
    return min(9.0, max(2.5, 0.85 * width_in * h / max(w, 1e-12) + extra_in))


def rotation_limit_deg(rotations_deg) -> float:
    """Colour limit of a rotation map: the 98th percentile of |rotation| (a few rattlers
    spin far more than the band and would wash it out), at least 1 degree."""
    values = np.abs(np.asarray(rotations_deg, float))
    values = values[np.isfinite(values)]
    return max(1.0, float(np.percentile(values, 98))) if len(values) else 1.0


def rotation_map_figure(atoms: pd.DataFrame, profile: pd.DataFrame, title: str,
                        split_y_m: float | None = None) -> Figure:
    """Each disc coloured by its rotation accumulated since the start of the shear
    (``rot_deg``, + counterclockwise), and beside it the median |rotation| in horizontal
    slices (``profile``: y_mm, median_abs_rot_deg): the band is where both peak."""
    figure = Figure(figsize=(ROTATION_SIZE[0], panel_height(atoms, 0.62 * ROTATION_SIZE[0], 1.0)),
                    dpi=DPI)
    grid = figure.add_gridspec(1, 2, width_ratios=(4, 1))
    ax = figure.add_subplot(grid[0, 0])
    side = figure.add_subplot(grid[0, 1], sharey=ax)
    grains = atoms[atoms["type"] == 1]
    limit = rotation_limit_deg(grains["rot_deg"]) if len(grains) else 1.0
    from matplotlib.colors import Normalize
    collection = draw_discs(ax, atoms, "rot_deg", cmap="RdBu_r", norm=Normalize(-limit, limit))
    if collection is not None:
        figure.colorbar(collection, ax=ax, shrink=0.8, extend="both",
                        label="accumulated rotation (°, + counterclockwise)")
    side.plot(profile["median_abs_rot_deg"], profile["y_mm"], "-o", color="k", ms=3)
    side.set_xlabel("median |rotation| (°)")
    side.grid(alpha=0.3)
    side.tick_params(labelleft=False)
    side.set_xlim(left=0)
    if split_y_m is not None:
        for a in (ax, side):
            a.axhline(split_y_m * 1e3, color="tab:green", lw=0.8, ls="--")
    ax.set_title(title, fontsize=10)
    side.set_title("per slice of one d50", fontsize=9)
    figure.tight_layout()
    return figure
