"""A film of one test's shear (docs/visualise.md): the discs to scale, coloured by their
horizontal displacement since the start of the shear or by their accumulated rotation,
beside the tau-displacement curve growing with it.

Frames are the test's visual dumps (shearbox.output.visual). The picture is drawn once; each
frame then only moves and recolours the discs (EllipseCollection offsets and colour
array), extends the curve and redraws those artists over the saved background (blitting),
and the raw pixels go straight to ffmpeg (MP4, H.264) or, where there is no ffmpeg, to
Pillow (GIF).
"""

from __future__ import annotations

import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from shearbox.storage import runfolder  # noqa: E402
from shearbox.output import plots, visual
from shearbox.errors import MissingFileError, ShearboxError, UserError  # noqa: E402

COLOURINGS = {
    "displacement": ("horizontal displacement (mm)", "coolwarm"),
    "rotation": ("rotation since the start (°, + ccw)", "RdBu_r"),
}
FIGURE_WIDTH_IN = 12.0
DPI = 100


@dataclass
class MovieResult:
    path: Path
    frames: int
    seconds_to_render: float
    fps: int
    note: str = ""


def ffmpeg() -> str | None:
    return shutil.which("ffmpeg")


def output_path(run_dir: Path, test_id: str, colour: str, out: Path | None) -> tuple[Path, str]:
    """The film's path (default RUN_DIR/movie_<test>_<colour>.mp4) and a note; an .mp4
    asked for without ffmpeg becomes a .gif beside it."""
    if out is None:
        out = Path(run_dir) / runfolder.MOVIE_FILE.format(test_id=test_id, colour=colour)
    out = Path(out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise UserError(f"{out}: the film is written as .mp4 or .gif")
    if out.suffix.lower() == ".mp4" and ffmpeg() is None:
        gif = out.with_suffix(".gif")
        return gif, f"ffmpeg not found (Debian package ffmpeg): writing a GIF, {gif}"
    return out, ""


def _even(n: float) -> int:
    return int(round(n / 2)) * 2


def _frame_values(atoms: pd.DataFrame, first: visual.Frame, frame: visual.Frame,
                  colour: str) -> np.ndarray:
    if colour == "rotation":
        return np.degrees(atoms["rot_rad"].to_numpy())
    ids, ids0 = atoms["id"].to_numpy(), first.atoms["id"].to_numpy()
    if len(ids) == len(ids0) and np.array_equal(ids, ids0):    # the usual case: no atom lost
        return (atoms["x_m"].to_numpy() - first.atoms["x_m"].to_numpy()) * 1e3
    return visual.displacement_since(frame, first)["ux_mm"].to_numpy()


class _Canvas:
    """The figure, its static background and the artists each frame changes."""

    def __init__(self, first: visual.Frame, last: visual.Frame, series: pd.DataFrame,
                 colour: str, title: str, split_y_m: float | None):
        atoms = first.atoms
        grains = atoms["type"].to_numpy() == 1
        last_atoms = last.atoms
        xs = np.concatenate([atoms["x_m"], last_atoms["x_m"]]) * 1e3
        ys = np.concatenate([atoms["y_m"], last_atoms["y_m"]]) * 1e3
        r = 0.5 * float(atoms["diameter_m"].max()) * 1e3
        xlim, ylim = (xs.min() - r, xs.max() + r), (ys.min() - r, ys.max() + r)
        aspect = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
        height_in = min(8.0, max(3.0, 0.62 * FIGURE_WIDTH_IN * aspect * 0.9 + 1.2))
        self.figure = Figure(figsize=(_even(FIGURE_WIDTH_IN * DPI) / DPI,
                                      _even(height_in * DPI) / DPI), dpi=DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        grid = self.figure.add_gridspec(1, 2, width_ratios=(1.7, 1), left=0.06, right=0.98,
                                        bottom=0.14, top=0.82, wspace=0.25)
        ax = self.figure.add_subplot(grid[0, 0])
        curve_ax = self.figure.add_subplot(grid[0, 1])
        self.grains = grains
        label, cmap = COLOURINGS[colour]
        if colour == "rotation":
            limit = plots.rotation_limit_deg(np.degrees(last_atoms.loc[
                last_atoms["type"] == 1, "rot_rad"]))
            norm = Normalize(-limit, limit)
        else:
            norm = Normalize(0.0, max(last.disp_m * 1e3, 1e-6))
        d = atoms["diameter_m"].to_numpy() * 1e3
        xy = np.column_stack([atoms["x_m"], atoms["y_m"]]) * 1e3
        # widths/heights in data units ('xy'): the discs stay to scale (axes of equal aspect)
        self.walls = EllipseCollection(d[~grains], d[~grains], 0.0, units="xy",
                                       offsets=xy[~grains], offset_transform=ax.transData,
                                       facecolors=plots.WALL_GREY, edgecolors="none",
                                       animated=True)
        self.discs = EllipseCollection(d[grains], d[grains], 0.0, units="xy",
                                       offsets=xy[grains], offset_transform=ax.transData,
                                       cmap=cmap, norm=norm, edgecolors="k",
                                       linewidths=0.1, animated=True)
        self.discs.set_array(np.zeros(int(grains.sum())))
        ax.add_collection(self.walls)
        ax.add_collection(self.discs)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        if split_y_m is not None:
            ax.axhline(split_y_m * 1e3, color="k", lw=0.5, ls=":")
        self.figure.colorbar(self.discs, ax=ax, label=label, shrink=0.85, pad=0.02,
                             extend="both" if colour == "rotation" else "neither")
        disp_mm = series["disp_m"].to_numpy() * 1e3
        tau_kpa = series["tau_pa"].to_numpy() / 1e3
        self.series_step = series["step"].to_numpy()
        self.series_disp, self.series_tau = disp_mm, tau_kpa
        curve_ax.set_xlim(0, max(float(np.nanmax(disp_mm)) if len(disp_mm) else 0, last.disp_m * 1e3,
                                 1e-6))
        top = float(np.nanmax(tau_kpa)) if len(tau_kpa) else 1.0
        bottom = min(0.0, float(np.nanmin(tau_kpa))) if len(tau_kpa) else 0.0
        curve_ax.set_ylim(bottom, 1.1 * top if top > 0 else 1.0)
        curve_ax.set_xlabel("horizontal displacement (mm)")
        curve_ax.set_ylabel("shear stress τ (kPa)")
        curve_ax.grid(alpha=0.3)
        (self.line,) = curve_ax.plot([], [], color="tab:blue", lw=1.0, animated=True)
        (self.marker,) = curve_ax.plot([], [], "o", color="tab:red", ms=5, animated=True)
        self.text = self.figure.text(0.5, 0.89, "", ha="center", va="center", fontsize=10,
                                     animated=True)
        self.figure.suptitle(title, fontsize=11, y=0.975)
        self.ax, self.curve_ax = ax, curve_ax
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.figure.bbox)
        self.size = self.canvas.get_width_height()    # (width, height) in pixels

    def render(self, frame: visual.Frame, values: np.ndarray) -> memoryview:
        atoms = frame.atoms
        xy = np.column_stack([atoms["x_m"].to_numpy(), atoms["y_m"].to_numpy()]) * 1e3
        grains = atoms["type"].to_numpy() == 1
        self.discs.set_offsets(xy[grains])
        self.discs.set_array(values[grains])
        self.walls.set_offsets(xy[~grains])
        upto = self.series_step <= frame.step
        self.line.set_data(self.series_disp[upto], self.series_tau[upto])
        tau_now = float(self.series_tau[upto][-1]) if upto.any() else float("nan")
        disp_now = frame.disp_m * 1e3
        self.marker.set_data([disp_now], [tau_now])
        self.text.set_text(f"{disp_now:.2f} mm, τ = {tau_now:.1f} kPa")
        self.canvas.restore_region(self.background)
        for artist in (self.walls, self.discs):
            self.ax.draw_artist(artist)
        self.curve_ax.draw_artist(self.line)
        self.curve_ax.draw_artist(self.marker)
        self.figure.draw_artist(self.text)
        return self.canvas.buffer_rgba()


def _even_subset(steps: list[int], max_frames: int | None) -> list[int]:
    if not max_frames or len(steps) <= max_frames:
        return steps
    index = np.unique(np.round(np.linspace(0, len(steps) - 1, max_frames)).astype(int))
    return [steps[i] for i in index]


def write_movie(run_dir: Path, test_id: str, out: Path | None = None,
                colour: str = "displacement", fps: int = 25,
                max_frames: int | None = None) -> MovieResult:
    """Render the film of one test; NoFramesError (one line, how to get frames) when the
    test has none. The command line's values are checked here (UserError), so that a bad
    --colour, --fps or -o reads as one line, not as a stack."""
    if colour not in COLOURINGS:
        raise UserError(f"colour must be one of {', '.join(COLOURINGS)}, not {colour!r}")
    if fps < 1:
        raise UserError(f"fps must be >= 1, not {fps}")
    if max_frames is not None and max_frames < 1:
        raise UserError(f"max_frames must be >= 1, not {max_frames}")
    run_dir = Path(run_dir)
    test_dir = runfolder.test_folder(run_dir, test_id)
    if not (test_dir / runfolder.TEST_FILE).exists():
        tests_dir = runfolder.tests_dir(run_dir)
        known = sorted(p.name for p in tests_dir.glob("*") if p.is_dir()) \
            if tests_dir.is_dir() else []
        raise MissingFileError(f"no test {test_id!r} in {run_dir}"
                               + (f" (tests: {', '.join(known[:6])}{', …' if len(known) > 6 else ''})"
                                  if known else ""))
    steps = _even_subset(visual.usable_steps(test_dir), max_frames)
    if not steps:
        raise visual.NoFramesError(visual.no_frames_message(test_dir))
    path, note = output_path(run_dir, test_id, colour, out)
    start = time.perf_counter()
    step_m = visual.step_length_m(test_dir)
    first = visual.load_frame(test_dir, steps[0], contacts=False, step_m=step_m)
    last = visual.load_frame(test_dir, steps[-1], contacts=False, step_m=step_m)
    if first is None or last is None:
        raise visual.NoFramesError(f"{visual.visual_dir(test_dir)}: its first or last frame "
                                   "is unreadable (cut short?)")
    shear_csv = runfolder.series_path(test_dir, "shear")
    series = pd.read_csv(shear_csv) if shear_csv.exists() else \
        pd.DataFrame({"step": [], "disp_m": [], "tau_pa": []})
    series = series.assign(disp_m=(series["disp_m"] - series["disp_m"].iloc[0]).abs()
                           if len(series) else series["disp_m"])
    meta = runfolder.read_test(test_dir).as_dict()
    title = (f"{test_id}: {meta.get('law')}, {meta.get('n_particles')} discs, "
             f"σ = {float(meta.get('sigma_pa', float('nan'))) / 1e3:g} kPa")
    canvas = _Canvas(first, last, series, colour, title, meta.get("split_height_m"))
    width, height = canvas.size
    path.parent.mkdir(parents=True, exist_ok=True)
    written = 0
    if path.suffix.lower() == ".mp4":
        command = [ffmpeg(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba",
                   "-s", f"{width}x{height}", "-r", str(fps), "-i", "-", "-an",
                   "-c:v", "libx264", "-preset", "veryfast", "-crf", "23",
                   "-pix_fmt", "yuv420p", "-movflags", "+faststart", str(path)]
        encoder = subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            for step in steps:
                frame = visual.load_frame(test_dir, step, contacts=False, step_m=step_m)
                if frame is None:
                    continue
                encoder.stdin.write(canvas.render(frame, _frame_values(frame.atoms, first,
                                                                       frame, colour)))
                written += 1
            encoder.stdin.close()
        except BrokenPipeError:
            pass
        error = encoder.stderr.read().decode(errors="replace")
        if encoder.wait() != 0:
            raise ShearboxError(f"ffmpeg failed writing {path}: {error.strip()[-500:]}")
    else:
        from PIL import Image

        images = []
        for step in steps:
            frame = visual.load_frame(test_dir, step, contacts=False, step_m=step_m)
            if frame is None:
                continue
            pixels = np.asarray(canvas.render(frame, _frame_values(frame.atoms, first,
                                                                   frame, colour)))
            images.append(Image.fromarray(pixels[:, :, :3].copy()).quantize(
                colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE))
        written = len(images)
        images[0].save(path, save_all=True, append_images=images[1:],
                       duration=int(round(1000 / fps)), loop=0, optimize=False)
    return MovieResult(path=path, frames=written, seconds_to_render=time.perf_counter() - start,
                       fps=fps, note=note)


def save_frame_png(run_dir: Path, test_id: str, out: Path, step: int | None = None,
                   colour: str = "displacement") -> Path:
    """One frame of the film as PNG (the last one, or the one nearest ``step``), drawn
    exactly as the film draws it."""
    from PIL import Image

    test_dir = runfolder.test_folder(run_dir, test_id)
    steps = visual.usable_steps(test_dir)
    if not steps:
        raise visual.NoFramesError(visual.no_frames_message(test_dir))
    chosen = steps[-1] if step is None else min(steps, key=lambda s: abs(s - step))
    step_m = visual.step_length_m(test_dir)
    first = visual.load_frame(test_dir, steps[0], contacts=False, step_m=step_m)
    last = visual.load_frame(test_dir, steps[-1], contacts=False, step_m=step_m)
    frame = visual.load_frame(test_dir, chosen, contacts=False, step_m=step_m)
    series = pd.read_csv(runfolder.series_path(test_dir, "shear"))
    series = series.assign(disp_m=(series["disp_m"] - series["disp_m"].iloc[0]).abs())
    meta = runfolder.read_test(test_dir).as_dict()
    title = (f"{test_id}: {meta.get('law')}, {meta.get('n_particles')} discs, "
             f"σ = {float(meta.get('sigma_pa', float('nan'))) / 1e3:g} kPa")
    canvas = _Canvas(first, last, series, colour, title, meta.get("split_height_m"))
    pixels = np.asarray(canvas.render(frame, _frame_values(frame.atoms, first, frame, colour)))
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels[:, :, :3].copy()).save(out)
    return Path(out)
