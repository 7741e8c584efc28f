"""Peak, residual, dilatancy and inertial number on curves with known answers."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from shearbox.physics import regimes
from shearbox.reduction import analysis

from .synthetic import SPACING_M, plate_shape, tau_shape

TAU_PEAK = 60e3
TAU_RESIDUAL = 48e3


def frame(d, tau, plate):
    return pd.DataFrame({"disp_m": d, "tau_pa": tau, "plate_y_m": plate})


def noisy_curve(seed, noise=0.03, psi_deg=8.0):
    rng = np.random.default_rng(seed)
    d = np.arange(0, 5e-3 + SPACING_M / 2, SPACING_M)
    tau = tau_shape(d, TAU_PEAK, TAU_RESIDUAL) + rng.normal(0, noise * TAU_PEAK, len(d))
    plate = plate_shape(d, psi_deg) + rng.normal(0, 1e-7, len(d))
    return d, tau, plate


@pytest.mark.parametrize("seed", range(5))
def test_peak_found_within_tolerance_of_the_true_peak(seed):
    d, tau, plate = noisy_curve(seed)
    curve = analysis.shear_curve(frame(d, tau, plate))
    peak = curve["tau_smooth_kpa"].max()
    assert peak == pytest.approx(TAU_PEAK / 1e3, rel=0.03)
    # the raw maximum is biased upward by the noise, the rule much less
    assert curve["tau_kpa"].max() > peak
    at = curve["disp_mm"].iloc[curve["tau_smooth_kpa"].argmax()]
    assert at == pytest.approx(1.5, abs=0.5)


def test_a_single_spike_does_not_decide_the_peak():
    d, tau, plate = noisy_curve(0, noise=0.0)
    spiky = tau.copy()
    spiky[300] = 5 * TAU_PEAK                 # one absurd sample at 3 mm
    clean = analysis.shear_curve(frame(d, tau, plate))
    spiked = analysis.shear_curve(frame(d, spiky, plate))
    assert spiked["tau_kpa"].max() == pytest.approx(5 * TAU_PEAK / 1e3)
    assert spiked["tau_smooth_kpa"].max() == pytest.approx(clean["tau_smooth_kpa"].max(), rel=1e-3)
    # the median window straddles the peak's cusp: a small, known downward bias
    assert spiked["tau_smooth_kpa"].max() == pytest.approx(TAU_PEAK / 1e3, rel=0.01)


def test_window_widens_for_sparse_samples_so_a_spike_still_cannot_win():
    d = np.arange(0, 5e-3, 0.2e-3)           # samples 0.2 mm apart: 0.25 mm holds 1-2
    tau = tau_shape(d, TAU_PEAK, TAU_RESIDUAL)
    tau[10] = 3 * TAU_PEAK
    curve = analysis.shear_curve(frame(d, tau, np.zeros_like(d)))
    assert curve["tau_smooth_kpa"].max() < 1.05 * TAU_PEAK / 1e3


def summary_of(d, tau, plate, shear_distance_m=5e-3):
    from shearbox.storage import readers, runfolder

    meta = {"test_id": "t", "law": "spring", "n_particles": 10, "seed": 1, "sigma_pa": 1e5,
            "velocity_m_s": 1e-3, "d50_m": 3e-3, "grain_density_kg_m3": 2650.0,
            "shear_distance_m": shear_distance_m}
    series = readers.Series(frame=frame(d, tau, plate), path=None)
    output = readers.TestOutput(folder=None, meta=meta, status=runfolder.Status(stages={"shear": "done"}),
                                shear=series)
    return analysis.summarize_test(output)


RULE = {"min_distance_m": 4e-3, "post_peak_m": 2e-3, "window_fraction": 0.5, "window_m": 2e-3,
        "tau_trend": 0.05, "tau_se_fraction": 0.03, "height_trend_d50": 0.1, "d50_m": 3e-3}


def test_critical_state_is_the_mean_over_the_last_half_and_the_peak_is_distinct():
    from shearbox.reduction import strength

    d, tau, plate = noisy_curve(3)
    rule = strength.StopRule(**RULE)
    found = strength.strength(analysis.shear_curve(frame(d, tau, plate)), rule)
    # the exact mean of the noiseless curve over the window: the last half, 2.5 to 5 mm
    fine = np.linspace(2.5e-3, 5e-3, 100001)
    expected = tau_shape(fine, TAU_PEAK, TAU_RESIDUAL).mean() / 1e3
    assert found.state == "critical_state"
    assert found.critical.start_mm == pytest.approx(2.5, abs=0.02)
    assert found.critical.tau_kpa == pytest.approx(expected, rel=0.01)
    # a peak 20 % above the plateau stands far above its noise: tau_f is the peak
    assert found.distinct_peak and found.tau_f_kpa == pytest.approx(TAU_PEAK / 1e3, rel=0.03)


def test_without_a_distinct_peak_the_strength_is_the_plateau():
    from shearbox.reduction import strength

    d, tau, plate = noisy_curve(4, noise=0.03)
    flat = tau_shape(d, TAU_RESIDUAL, TAU_RESIDUAL) + np.random.default_rng(4).normal(0, 0.03 * TAU_RESIDUAL, len(d))
    found = strength.strength(analysis.shear_curve(frame(d, flat, plate)), strength.StopRule(**RULE))
    assert not found.distinct_peak
    assert found.tau_f_kpa == found.critical.tau_kpa == pytest.approx(TAU_RESIDUAL / 1e3, rel=0.01)


@pytest.mark.parametrize("psi", [3.0, 8.0, 15.0])
def test_peak_dilation_angle_recovered(psi):
    d, tau, plate = noisy_curve(1, psi_deg=psi)
    row = summary_of(d, tau, plate)
    assert row["dilation_angle_deg"] == pytest.approx(psi, abs=0.3)
    rise = math.tan(math.radians(psi)) * 2.0      # mm, over the 2 mm ramp
    assert row["dh_final_mm"] == pytest.approx(rise, abs=0.01)


def test_contraction_gives_a_negative_or_zero_angle():
    d = np.arange(0, 5e-3, SPACING_M)
    plate = 0.1 - 0.05 * d                          # compacts steadily
    row = summary_of(d, tau_shape(d, TAU_PEAK, TAU_RESIDUAL), plate)
    assert row["dilation_angle_deg"] == pytest.approx(-math.degrees(math.atan(0.05)), abs=1e-6)


def test_inertial_number_formula():
    # I = (V / (k d50)) d50 sqrt(rho / sigma) = V / k * sqrt(rho / sigma)
    value = regimes.inertial_number(1e-3, 3e-3, 2650.0, 1e5, band_thickness_d50=10)
    assert value == pytest.approx(1e-4 * math.sqrt(2650.0 / 1e5))
    assert regimes.inertial_number(-1e-3, 3e-3, 2650.0, 1e5, 5) == pytest.approx(2 * value)


def test_negative_velocity_curve_is_read_as_positive_displacement():
    d, tau, plate = noisy_curve(0, noise=0.0)
    curve = analysis.shear_curve(frame(-d, tau, plate))
    assert curve["disp_mm"].iloc[-1] == pytest.approx(5.0)
    assert curve["tau_smooth_kpa"].max() == pytest.approx(TAU_PEAK / 1e3, rel=0.01)


def test_settings_refuse_nonsense():
    with pytest.raises(ValueError, match="peak window"):
        analysis.Settings(peak_window_m=0)
