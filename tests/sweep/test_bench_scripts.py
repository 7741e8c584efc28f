"""The rules of the published pages and the benchmarks, on hand-made tables and files (no
LAMMPS)."""

import math

import pandas as pd
import pytest

from shearbox.physics import geometry
from shearbox.reduction import microstructure
from shearbox.studies.pages import engines, maru2019, performance


def test_the_band_area_is_the_circle_segment_area():
    """The band's grain area: a disc wholly inside counts pi r^2; cut through its centre,
    half; cut at y_c + r/2, the segment below the line, r^2 (2pi/3 + sqrt(3)/4) by hand."""
    r = 0.001
    atoms = pd.DataFrame({"type": [1, 1, 1, 2], "diameter_m": [2 * r] * 4,
                          "x_m": [0.01, 0.02, 0.03, 0.04], "y_m": [0.05, 0.02, 0.0295, 0.05]})
    # band 0.0200-0.0300 m, 0.04 m wide: the first disc is out, the second is cut through its
    # centre (upper half inside), the third's centre is r/2 below the band's top; the wall
    # disc (type 2) is not a grain
    segment = r**2 * (2 * math.pi / 3 + math.sqrt(3) / 4)
    expected = (0.5 * math.pi * r**2 + segment) / (0.04 * 0.01)
    assert microstructure.band_area_fraction(atoms, 0.04, 0.02, 0.03) == pytest.approx(expected, rel=1e-12)


def test_scale_tiles_keep_every_grain_and_stack_without_overlap(tmp_path):
    d = [0.002, 0.003, 0.004]
    grains = geometry.Atoms(type=[1, 1, 1], diameter=d, x=[0.002, 0.01, 0.017], y=[0.001, 0.0015, 0.002])
    geometry.write_data(tmp_path / "packed.data", grains,
                        {"xlo": 0, "xhi": 0.02, "ylo": 0, "yhi": 0.01, "zlo": -0.5, "zhi": 0.5},
                        {1: 26.5})
    tiled = performance.tiled_grains(tmp_path / "packed.data", 3, 0.02, 1e-5)
    assert len(tiled.diameter) == 27
    assert sorted(set(round(float(x), 9) for x in tiled.x)) == sorted(
        round(x + i * 0.02, 9) for i in range(3) for x in (0.002, 0.01, 0.017))
    # each tile's bottom sits a clearance above the highest top below (0.004 m)
    assert float(max(tiled.y)) == pytest.approx(0.002 + 2 * (0.004 + 1e-5))
    assert geometry.min_gap(tiled) > 0


def test_the_study_page_fits_no_envelope_to_a_law_without_steady_strength():
    """The study page's envelopes (shearbox.studies.pages.maru2019) take what every φ takes (statistics.usable): one
    test in the critical state of a specimen that has no steady strength at another load
    gives no line (it drew φ = 31.5° through the distance law's one 400 kPa test)."""
    page = maru2019
    rows = []
    for law, states in (("spring", ["critical_state"] * 2),
                        ("distance", ["no_steady_strength", "critical_state"])):
        for sigma, state in zip((200.0, 400.0), states):
            rows.append({"series": law, "law": law, "n_particles": 1500, "seed": 1,
                         "sigma_kpa": sigma, "strength_state": state, "complete": True,
                         "tau_cv_kpa": 0.36 * sigma if law == "spring" else 0.61 * sigma,
                         "tau_cv_se_kpa": 1.0, "tau_f_kpa": 0.36 * sigma})
    figure = page.envelope_figure(pd.DataFrame(rows), {"spring": "C0", "distance": "C1"})
    labels = [line.get_label() for line in figure.axes[0].get_lines()]
    assert any(label.startswith("spring: φ_cv = 19.8°") for label in labels), labels
    assert not any(label.startswith("distance: φ_cv") for label in labels), labels
    assert any(label.startswith("distance: no φ") for label in labels), labels


def test_the_size_series_is_compared_with_the_first_folder_by_welch():
    """The count series' difference of mean φ_cv and its Welch p, against a hand calculation:
    a = (19, 20, 21), b = (18, 19): difference -1.5, s² 1 and 0.5, so t = -1.5 / sqrt(1/3 +
    0.5/2) = -1.964 with Welch-Satterthwaite df = 0.583² / ((1/3)²/2 + 0.25²/1) = 2.88,
    two-sided p = 0.148 (0.144 at 3 df, 0.188 at 2). One specimen a side gives no test."""
    page = maru2019
    phis = pd.DataFrame({"series": ["a"] * 3 + ["b"] * 2 + ["c"],
                         "admit": ["finished"] * 6,
                         "phi_cv_deg": [19.0, 20.0, 21.0, 18.0, 19.0, 25.0]})
    lines = page.size_differences(phis)
    assert len(lines) == 2
    assert lines[0].startswith("- b − a (finished): -1.50° (Welch p = 0.15;"), lines
    assert lines[1].startswith("- c − a (finished): too few specimens"), lines


def test_two_curves_track_each_other_until_they_part_by_a_tenth_of_sigma():
    """shearbox.studies.pages.engines.tracking_mm on hand-made curves: equal up to 2 mm, then 30 kPa
    apart at sigma = 200 kPa (more than 0.1 sigma = 20 kPa): they part at the first
    displacement past 2 mm; curves that never part track to the end of the shorter one."""
    disp = [i * 0.25 for i in range(41)]                      # 0 to 10 mm
    ref = pd.DataFrame({"disp_mm": disp, "tau_smooth_kpa": [60.0] * 41})
    parted = pd.DataFrame({"disp_mm": disp,
                           "tau_smooth_kpa": [60.0 if d <= 2.0 else 90.0 for d in disp]})
    assert engines.tracking_mm(parted, ref, 200.0) == pytest.approx(2.25)
    close = pd.DataFrame({"disp_mm": disp[:30], "tau_smooth_kpa": [75.0] * 30})   # 15 kPa
    assert engines.tracking_mm(close, ref, 200.0) == pytest.approx(disp[29])
