"""Figures as PNG files, and analyze + report end to end through the CLI."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from matplotlib import image

from shearbox.physics import regimes
from shearbox.reduction import analysis
from shearbox.output import plots, report
from shearbox.cli import main

TRUE_PHI = {"spring": 20.0, "distance": 25.0}


def check_png(path, expected_shape):
    pixels = image.imread(path)
    assert pixels.shape[:2] == expected_shape, path
    grey = pixels[..., :3].mean(axis=2)
    assert (grey < 0.9).mean() > 0.005, f"{path} is (nearly) blank"
    assert grey.std() > 0.01


def test_every_figure_saves_a_non_empty_png_of_its_size(tmp_path, synthetic_run):
    run = synthetic_run()
    result = analysis.analyze_run(run)
    figures = report.make_figures(run, result, snapshots="seed0", out_dir=tmp_path)
    assert len(figures["tau"]) == 4 and len(figures["mohr"]) == 1
    assert len(figures["dilatancy"]) == 1 and len(figures["snapshots"]) == 8
    inches = {
        "tau": plots.CURVE_SIZE, "mohr": plots.CURVE_SIZE,
        "dilatancy": (plots.DILATANCY_PANEL[0] * 4, plots.DILATANCY_PANEL[1]),
        "snapshots": (plots.SNAPSHOT_PANEL[0] * 3, plots.SNAPSHOT_PANEL[1]),
    }
    assert "visual" not in figures      # the synthetic run has no visual frames
    for kind, items in figures.items():
        if not items:
            continue
        width, height = inches[kind]
        for _, path in items:
            check_png(path, (round(height * plots.DPI), round(width * plots.DPI)))


def test_a_window_without_steady_strength_is_not_drawn_as_a_critical_state():
    """The τ_cv bar marks a critical state; a test with no steady strength has a window mean
    too, which must not look like one (thin and dotted instead of the thick solid bar)."""
    disp = np.linspace(0.0, 15.0, 31)
    curves = pd.concat([
        pd.DataFrame({"test_id": test_id, "law": law, "disp_mm": disp, "tau_kpa": tau,
                      "tau_smooth_kpa": tau, "complete": True})
        for test_id, law, tau in (("a", "spring", np.full_like(disp, 40.0)),
                                  ("b", "distance", np.linspace(60.0, -20.0, disp.size)))])
    peaks = pd.DataFrame({
        "test_id": ["a", "b"], "law": ["spring", "distance"], "complete": [True, True],
        "distinct_peak": [False, False], "disp_at_peak_mm": [8.0, 0.0],
        "tau_peak_kpa": [40.0, 60.0], "tau_cv_kpa": [40.0, 5.0],
        "cv_start_mm": [7.5, 7.5], "cv_end_mm": [15.0, 15.0],
        "strength_state": ["critical_state", "no_steady_strength"]})
    figure = plots.tau_displacement_figure(curves, peaks, "bars")
    bars = {round(float(line.get_ydata()[0]), 6): line for line in figure.axes[0].lines
            if len(line.get_xdata()) == 2 and list(line.get_xdata()) == [7.5, 15.0]}
    assert set(bars) == {40.0, 5.0}
    assert bars[40.0].get_linestyle() == "-" and bars[40.0].get_linewidth() == 3
    assert bars[5.0].get_linestyle() == ":" and bars[5.0].get_linewidth() < 3


@pytest.mark.parametrize("top_mm", [100.0, 300.0])      # a square and a tall box
def test_discs_are_drawn_to_scale(top_mm):
    """Render one 10 mm grain and measure it in pixels against the axes' own scale."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    atoms = pd.DataFrame({"type": [1, 2, 2], "diameter_m": [0.010, 0.001, 0.001],
                          "x_m": [0.05, 0.0, 0.1], "y_m": [0.05, 0.0, top_mm / 1e3]})
    figure = plots.specimen_figure([("one", atoms, None, "")], "scale")
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    ax = figure.axes[0]
    assert ax.get_aspect() == 1.0
    (x0, y0), (x1, _) = ax.transData.transform([(50.0, 50.0), (60.0, 50.0)])
    expected = x1 - x0                                   # pixels for 10 mm
    pixels = np.asarray(canvas.buffer_rgba())[..., :3].astype(float) / 255
    row = pixels[int(round(canvas.get_width_height()[1] - y0))]
    tan = np.array([0.824, 0.706, 0.549])                # matplotlib's "tan"
    width = int((np.abs(row - tan).sum(axis=1) < 0.05).sum())
    assert width == pytest.approx(expected, abs=2)


def test_analyze_and_report_end_to_end(tmp_path, synthetic_run, capsys):
    from .synthetic import write_test

    run = synthetic_run(laws=TRUE_PHI)
    # a third seed killed half-way through the 300 kPa spring test
    write_test(run, test_id="spring_n1500_s300_seed3", law="spring", n_particles=1500, seed=3,
               sigma_pa=3e5, phi_deg=20.0, stop_at_m=2.0e-3, state="running",
               cut_last_line=True)
    assert main(["analyze", str(run)]) == 0
    out = capsys.readouterr().out
    assert "17 test(s) (16 critical_state, 1 incomplete)" in out
    # the answer comes last: phi_cv over the specimens, the other law against spring
    spring, distance = out.split("headline:\n")[1].splitlines()
    assert spring.startswith("  spring, 1500 discs: φ_cv = ") and "2 specimens)" in spring
    assert spring.endswith("; 1 of 3 specimens kept out (1 incomplete)")
    assert distance.startswith("  distance, 1500 discs: φ_cv = ")
    assert "minus spring on the same 2 specimens: +" in distance

    results = pd.read_csv(run / "results.csv")
    for column in ("test_id", "law", "n_particles", "seed", "sigma_kpa", "tau_f_kpa",
                   "tau_peak_kpa", "tau_peak_raw_kpa", "disp_at_peak_mm", "tau_cv_kpa",
                   "tau_cv_se_kpa", "strength_state", "distinct_peak", "sigma_bottom_cv_kpa",
                   "area_fraction_compacted", "coordination_end", "sliding_fraction_end",
                   "dilation_angle_deg", "inertial_number", "complete", "n_samples"):
        assert column in results.columns
    assert len(results) == 17
    killed = results.set_index("test_id").loc["spring_n1500_s300_seed3"]
    assert not killed["complete"] and killed["n_samples"] == 200
    done = results[results["complete"]]
    expected = done["sigma_kpa"] * np.tan(np.radians(done["law"].map(TRUE_PHI)))
    assert done["tau_peak_kpa"].to_numpy() == pytest.approx(expected.to_numpy(), rel=0.03)
    # a peak 20 % above the residual is distinct: tau_f is the peak; tau_cv the residual
    assert done["distinct_peak"].all() and (done["strength_state"] == "critical_state").all()
    assert done["tau_f_kpa"].to_numpy() == pytest.approx(expected.to_numpy(), rel=0.03)
    assert done["tau_cv_kpa"].to_numpy() == pytest.approx(0.8 * expected.to_numpy(), rel=0.04)
    assert done["dilation_angle_deg"].to_numpy() == pytest.approx(8.0, abs=0.3)

    phi = pd.read_csv(run / "phi.csv").set_index("law")
    for column in ("n_particles", "n_tests", "phi_origin_deg", "phi_origin_se_deg",
                   "phi_free_deg", "phi_free_se_deg", "c_free_kpa", "c_free_se_kpa", "n_seeds",
                   "phi_seed_ci_low_deg", "phi_seed_ci_high_deg", "n_incomplete_excluded"):
        assert column in phi.columns
    for law, true in TRUE_PHI.items():
        assert phi.loc[law, "phi_origin_deg"] == pytest.approx(true, abs=0.4)
        assert phi.loc[law, "phi_free_deg"] == pytest.approx(true, abs=0.8)
        assert abs(phi.loc[law, "c_free_kpa"]) < 3
    assert phi.loc["spring", "n_incomplete_excluded"] == 1
    assert phi.loc["spring", "n_tests"] == 8 and phi.loc["spring", "n_seeds"] == 2
    assert phi.loc["distance", "n_incomplete_excluded"] == 0

    assert main(["report", str(run)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-2:] == [spring, distance]
    text = (run / "report.md").read_text()
    assert "## Headline\n\n" in text and f"- {spring.strip()}\n- {distance.strip()}\n" in text
    assert "shearbox run cases/synthetic.toml -o X" in text
    assert f"shearbox analyze {run}" in text and f"shearbox report {run}" in text
    assert "incomplete test `spring_n1500_s300_seed3`" in text
    assert "| 1500 | 100 |" in text and "46.2" in text and "47.0" in text   # Table 3 beside
    assert "16.7" in text and "16.2" in text
    images = [line.split("(")[1].rstrip(")") for line in text.splitlines()
              if line.startswith("![")]
    assert len(images) == 4 + 1 + 1 + 4 * 2
    for name in images:
        assert (run / name).exists(), name
        assert image.imread(run / name).size > 0


def test_analyze_reports_clear_errors(tmp_path, capsys, synthetic_run):
    assert main(["analyze", str(tmp_path / "nowhere")]) == 2
    assert "nowhere: run folder not found" in capsys.readouterr().err
    run = synthetic_run(laws={"spring": 20.0}, sigmas_kpa=(100,), seeds=(1,), data_files=False)
    (run / "tests" / "spring_n1500_s100_seed1" / "test.json").write_text("[]")
    assert main(["analyze", str(run), "--strict"]) == 2
    assert "test.json: expected a JSON object" in capsys.readouterr().err
    assert main(["analyze", str(run)]) == 2
    assert "no usable test folder" in capsys.readouterr().err


def test_report_reuses_the_analysis_settings(synthetic_run):
    run = synthetic_run(laws={"spring": 20.0}, sigmas_kpa=(100, 200, 300), seeds=(1,),
                        data_files=False)
    assert main(["analyze", str(run), "--peak-window-mm", "0.5", "--band-thickness-d50", "5"]) == 0
    assert main(["report", str(run), "--snapshots", "none"]) == 0
    text = (run / "report.md").read_text()
    assert "--peak-window-mm 0.5" in text and "over 0.5 mm" in text and "(5 d50)" in text
    results = pd.read_csv(run / "results.csv")
    assert results["inertial_number"].iloc[0] == pytest.approx(
        regimes.inertial_number(1e-3, 3e-3, 2650.0, 1e5, 5), rel=1e-6)   # 8 digits in CSV
    assert not math.isnan(results["tau_cv_kpa"].iloc[0])


def _diagnosed(rows: list[dict]) -> pd.DataFrame:
    """Results rows as the report reads them: the analysis columns the warnings section
    looks at, with the diagnostics' stable and warnings."""
    base = {"complete": True, "strength_state": "critical_state", "strength_reason": "",
            "incomplete_reason": "", "warnings": "", "stable": True}
    return pd.DataFrame([{**base, **row} for row in rows])


def test_only_a_finding_makes_a_test_unstable_in_the_report():
    """A test whose shear has not run (queued, or stopped from outside) and that has no
    finding is an incomplete test, not an unstable one: the report lists it once, and its
    row of the every-test table has no verdict; a test with a finding is unstable, and a
    finished one without is stable."""
    results = _diagnosed([
        {"test_id": "done"},
        {"test_id": "not-run", "complete": False, "stable": False,
         "incomplete_reason": "shear not done"},
        {"test_id": "blew-up", "complete": False, "stable": False,
         "incomplete_reason": "shear failed", "warnings": "shear failed: NaN in thermo"},
    ])
    lines = report.warning_lines(results, [], [])
    unstable = [line for line in lines if "unstable region" in line]
    assert unstable == ["- **unstable region** `blew-up`: shear failed: NaN in thermo "
                        "(checks and limits: docs/stability.md)"]
    assert "- incomplete test `not-run`: shear not done" in lines
    # the every-test table's column: yes, no verdict, no
    from shearbox.reduction import diagnostics
    assert list(diagnostics.stability_verdicts(results)) == [True, None, False]
    assert report.warning_lines(_diagnosed([{"test_id": "done"}]), [], []) == []
