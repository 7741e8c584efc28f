"""The force network: segments between the centres, widths proportional to the forces."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection

from shearbox.output import plots, visual

from .frames import grid_atoms, make_run


def _frame(forces):
    atoms = grid_atoms()
    contacts = pd.DataFrame({"id_i": [1, 2, 3, 7, 8], "id_j": [2, 3, 4, 8, 9],
                             "fn_n": forces})
    return visual.Frame(step=0, disp_m=0.0, atoms=atoms, contacts=contacts)


def _lines(figure):
    return [c for ax in figure.axes for c in ax.collections if isinstance(c, LineCollection)]


def test_segments_join_the_centres_and_widths_follow_the_forces():
    forces = [1.0, 2.0, 4.0, 0.5, 8.0]
    frame = _frame(forces)
    contacts = visual.with_positions(frame)
    where = frame.atoms.set_index("id")
    assert np.allclose(contacts["x_i"], where.loc[contacts["id_i"], "x_m"])
    assert np.allclose(contacts["y_j"], where.loc[contacts["id_j"], "y_m"])
    figure = plots.force_network_figure([("hand-made", frame.atoms, contacts)], "t")
    (lines,) = _lines(figure)
    widths = np.asarray(lines.get_linewidths())
    assert len(widths) == len(forces)
    # proportional: the largest force gets FORCE_MAX_WIDTH_PT, every other its share
    assert np.allclose(widths, plots.FORCE_MAX_WIDTH_PT * np.array(forces) / max(forces))
    segments = lines.get_segments()
    assert np.allclose(segments[4][0], [contacts["x_i"][4] * 1e3, contacts["y_i"][4] * 1e3])
    assert np.allclose(segments[4][1], [contacts["x_j"][4] * 1e3, contacts["y_j"][4] * 1e3])


def test_tension_and_zero_forces_are_not_drawn_and_panels_share_one_scale():
    first = _frame([1.0, -2.0, 0.0, 3.0, 2.0])
    second = _frame([6.0, 1.0, 1.0, 1.0, 1.0])
    figure = plots.force_network_figure(
        [("a", first.atoms, visual.with_positions(first)),
         ("b", second.atoms, visual.with_positions(second))], "t")
    a, b = _lines(figure)
    assert np.allclose(a.get_linewidths(), plots.FORCE_MAX_WIDTH_PT * np.array([1, 3, 2]) / 6)
    assert np.allclose(b.get_linewidths(), plots.FORCE_MAX_WIDTH_PT * np.array([6, 1, 1, 1, 1]) / 6)


def test_force_widths_scale():
    assert np.allclose(plots.force_widths([0, 5, 10, -1], 10.0, 4.0), [0, 2, 4, 0])
    assert np.allclose(plots.force_widths([1, 2], 0.0), [0, 0])


def test_report_frames_pick_the_plateau_start_and_the_end(tmp_path):
    run = make_run(tmp_path)
    test = run / "tests" / "n36-s1-spring-100kpa"
    from shearbox.reduction import analysis
    curve = analysis.shear_curve(pd.read_csv(test / "shear.csv"))
    plateau = float(curve["tau_smooth_kpa"].iloc[-20:].mean())
    frames = visual.report_frames(test, curve, False, float("nan"), plateau)
    labels = [label for label, _ in frames]
    assert labels[0].startswith("start of the plateau") and labels[-1].startswith("end of the shear")
    assert frames[-1][1].step == 12000
    assert list(frames[-1][1].contacts["fn_n"]) == [1.0, 2.0, 15.0]


@pytest.mark.parametrize("peaked", [True, False])
def test_key_displacement_peak_or_plateau(peaked):
    d = np.linspace(0, 5, 501)
    tau = 50 * (1 - np.exp(-d / 0.3))
    if peaked:
        tau = tau + 20 * np.exp(-((d - 1.0) / 0.3) ** 2)
    curve = pd.DataFrame({"disp_mm": d, "tau_smooth_kpa": tau})
    # where the peak is distinct is shearbox.reduction.strength's call (results.csv): given here
    where, label = visual.key_displacement(curve, peaked, 1.0 if peaked else float("nan"), 50.0)
    if peaked:
        assert label == "peak" and abs(where - 1.0) < 0.1
    else:
        assert label.startswith("start of the plateau")
        # tau reaches 95 % of the plateau tau_cv = 50 kPa at 0.3 ln 20 = 0.90 mm
        assert abs(where - 0.3 * np.log(20)) < 0.02


def test_report_draws_forces_and_rotation_for_tests_with_frames(tmp_path):
    from shearbox.reduction import analysis
    from shearbox.output import report
    run = make_run(tmp_path)
    test_id = "n36-s1-spring-100kpa"
    curve = analysis.shear_curve(pd.read_csv(run / "tests" / test_id / "shear.csv"))
    strength = {"distinct_peak": False, "disp_at_peak_mm": float("nan"),
                "tau_cv_kpa": float(curve["tau_smooth_kpa"].iloc[-20:].mean())}
    results = pd.DataFrame([{"test_id": test_id, "law": "spring", "n_particles": 36,
                             "sigma_kpa": 100.0, **strength},
                            {"test_id": "n36-s1-spring-200kpa", "law": "spring",
                             "n_particles": 36, "sigma_kpa": 200.0, **strength}])
    result = analysis.RunAnalysis(results=results, phi=pd.DataFrame(),
                                  curves={test_id: curve})
    found = report.visual_figures(run, result, tmp_path)
    names = sorted(path.name for _, path in found)
    assert names == [f"forces_{test_id}.png", f"rotation_{test_id}.png"]
    assert all(path.stat().st_size > 0 for _, path in found)


def _dense_network(n_x=75, n_y=40, d=0.003, seed=1):
    """A triangular lattice of n_x x n_y grains (3000 by default: the largest specimens of
    the committed studies) with every lattice bond loaded by an exponentially distributed
    force: denser line art than a real force network, which loads fewer bonds."""
    rng = np.random.default_rng(seed)
    ids, xs, ys = [], [], []
    for j in range(n_y):
        for i in range(n_x):
            ids.append(len(ids) + 1)
            xs.append((i + 0.5 * (j % 2)) * d)
            ys.append(j * d * np.sqrt(3) / 2)
    atoms = pd.DataFrame({"id": ids, "type": 1, "x_m": xs, "y_m": ys,
                          "diameter_m": rng.uniform(0.9, 1.0, len(ids)) * d, "rot_rad": 0.0})
    index = {(i, j): i + j * n_x + 1 for j in range(n_y) for i in range(n_x)}
    pairs = []
    for (i, j), a in index.items():
        shift = j % 2
        for other in ((i + 1, j), (i - 1 + shift, j + 1), (i + shift, j + 1)):
            if other in index:
                pairs.append((a, index[other]))
    ids_i, ids_j = zip(*pairs)
    contacts = pd.DataFrame({"id_i": ids_i, "id_j": ids_j,
                             "fn_n": rng.exponential(10.0, len(pairs))})
    return atoms, contacts


def test_a_dense_force_network_is_saved_under_the_figure_budget(tmp_path):
    """report.save_png writes a 256-colour PNG of the figure's own pixel size, and a force
    network of 3000 grains with every bond loaded (two panels, as in a report) stays under
    report.FIGURE_BUDGET_BYTES, which docs/ is held to (tests/packaging/test_docs_size.py)."""
    from PIL import Image

    from shearbox.output import report

    atoms, contacts = _dense_network()
    frame = visual.Frame(step=0, disp_m=0.0, atoms=atoms, contacts=contacts)
    with_positions = visual.with_positions(frame)
    figure = plots.force_network_figure([("peak", atoms, with_positions),
                                         ("end", atoms, with_positions)], "dense")
    path = report.save_png(figure, tmp_path / "forces.png")
    with Image.open(path) as image:
        assert image.mode == "P"
        assert (image.height, image.width) == plots.pixel_size(figure)
    assert path.stat().st_size < report.FIGURE_BUDGET_BYTES, path.stat().st_size
