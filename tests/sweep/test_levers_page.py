"""The levers' table (shearbox.studies.pages.levers) against calculations by hand: the
pooling of variants that add specimens, phi_cv through the origin, the paired interval,
the pooled SD, the Pareto front and the whole study's factor."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from shearbox.studies import sweep
from shearbox.studies.pages import levers


def test_variants_that_differ_only_in_their_seeds_are_one_setting():
    variants = [sweep.Variant("v15", {"study.seeds": [1, 2]}),
                sweep.Variant("dt0p65", {"study.seeds": [1, 2], "time.dt_s": 5.9e-7}),
                sweep.Variant("v15_s34", {"study.seeds": [3, 4]}),
                sweep.Variant("dt0p65_s34", {"time.dt_s": 5.9e-7, "study.seeds": [3, 4]}),
                sweep.Variant("dt0p2", {"study.seeds": [1, 2], "time.dt_s": 1.8e-7})]
    found = levers.settings_of(variants)
    assert {name: [v.name for v in vs] for name, vs in found.items()} == {
        "v15": ["v15", "v15_s34"], "dt0p65": ["dt0p65", "dt0p65_s34"], "dt0p2": ["dt0p2"]}


def _tests(setting: str, phis_deg: dict[str, float], noise: dict[str, float] | None = None):
    """Test rows whose tau_cv lie on tau = tan(phi) sigma, the 400 kPa one moved by noise."""
    rows = []
    for specimen, phi in phis_deg.items():
        for sigma in levers.LOADS_KPA:
            tau = math.tan(math.radians(phi)) * sigma
            if sigma == 400.0 and noise:
                tau += noise.get(specimen, 0.0)
            rows.append({"setting": setting, "specimen": specimen, "sigma_kpa": sigma,
                         "tau_cv_kpa": tau, "tau_cv_valid": True, "core_s": 100.0,
                         "atom_steps": 1e9})
    return pd.DataFrame(rows)


def test_phi_through_the_origin_of_two_loads():
    exact = levers.specimen_phis(_tests("a", {"s1": 20.0, "s2": 25.0}))
    assert exact["s1"] == pytest.approx(20.0) and exact["s2"] == pytest.approx(25.0)
    # by hand: slope = (100 tau_100 + 400 tau_400) / (100^2 + 400^2)
    moved = levers.specimen_phis(_tests("a", {"s1": 20.0}, noise={"s1": 17.0}))
    t100, t400 = math.tan(math.radians(20.0)) * 100, math.tan(math.radians(20.0)) * 400 + 17.0
    slope = (100 * t100 + 400 * t400) / (100 ** 2 + 400 ** 2)
    assert moved["s1"] == pytest.approx(math.degrees(math.atan(slope)))


def test_the_paired_interval_and_the_pooled_sd_by_hand():
    base = {"s1": 20.0, "s2": 21.0, "s3": 19.0, "s4": 20.5}
    shift = {"s1": 0.3, "s2": 0.9, "s3": -0.2, "s4": 0.6}
    other = {s: base[s] + shift[s] for s in base}
    table = levers.lever_table({"v15": ("base", _tests("v15", base)),
                                "x": ("time-step ratio", _tests("x", other)),
                                "y": ("damping ratio", _tests("y", {"s1": 22.0, "s2": 20.0}))})
    row = table.set_index("setting").loc["x"]
    d = np.array(list(shift.values()))
    half = stats.t.ppf(0.975, 3) * d.std(ddof=1) / 2
    assert row["delta_phi_cv_deg"] == pytest.approx(d.mean(), abs=1e-9)
    assert row["ci_low_deg"] == pytest.approx(d.mean() - half, abs=1e-9)
    assert row["ci_high_deg"] == pytest.approx(d.mean() + half, abs=1e-9)
    assert row["n_specimens"] == 4 and row["specimens"] == "s1 s2 s3 s4"
    # y pairs on s1 and s2 only: differences +2 and -1
    sd, dof = levers.pooled_paired_sd(table)
    y_sd = np.std([2.0, -1.0], ddof=1)
    assert dof == 3 + 1
    assert sd == pytest.approx(math.sqrt((3 * d.var(ddof=1) + 1 * y_sd ** 2) / 4), abs=1e-9)


def test_the_pareto_front_keeps_only_settings_no_cheaper_one_beats():
    table = pd.DataFrame({"setting": ["a", "b", "c", "d", "e"],
                          "study_core_hours": [1.0, 2.0, 3.0, 4.0, 5.0],
                          "delta_phi_cv_deg": [1.5, -2.0, 0.4, -0.6, 0.0]})
    assert levers.pareto_front(table) == ["a", "c", "e"]


def test_the_whole_study_counts_two_sizes_three_laws_four_loads():
    parsed = sweep.load_sweep(levers.shipped_sweep())
    factor = levers.study_factor(sweep.variant_case(parsed.base, parsed.variants[0]))
    # 4 loads x (1 + 1 + 2 steps) x (1 + atoms(2000) / atoms(1500)); the walls and plate
    # add the same few hundred atoms to both sizes, so the ratio lies between 1 and 4/3
    assert 16 * 2 < factor < 16 * (1 + 4 / 3)


def test_the_chart_is_written(tmp_path):
    table = pd.DataFrame({"setting": ["v15", "x"], "n_specimens": [4, 4],
                          "study_core_hours": [3.0, 1.0], "delta_phi_cv_deg": [0.0, 0.6],
                          "ci_low_deg": [math.nan, -0.8], "ci_high_deg": [math.nan, 2.0]})
    path = levers.chart(table, tmp_path / "levers.png")
    assert path.stat().st_size > 10_000


def test_a_setting_carries_the_worst_stability_figures_of_its_variants(tmp_path):
    sweep_file = levers.shipped_sweep()
    pd.DataFrame({"variant": ["v15", "v15_s34", "k0p1", "elsewhere"],
                  "max_overlap_share": [0.001, 0.002, 0.01, 0.5],
                  "chatter_share": [0.0, 0.003, 0.0, 0.9], "energy_ratio": [1.1, 1.2, 1.3, 50.0],
                  "stable": [True, False, True, False]}).to_csv(tmp_path / "sweep.csv", index=False)
    found = levers.stability_of(tmp_path, sweep_file).set_index("setting")
    assert list(found.index) == ["v15", "k0p1"]
    assert found.loc["v15", "max_overlap_share"] == 0.002 and found.loc["v15", "chatter_share"] == 0.003
    assert not found.loc["v15", "stable"] and found.loc["k0p1", "stable"]
    assert levers.stability_of(tmp_path / "none", sweep_file).empty
