"""The levers' table (shearbox.studies.pages.levers) against calculations by hand: the
pooling of variants that add specimens, phi_cv through the origin, the paired interval,
the pooled SD, the Pareto front and the whole study's factor."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from shearbox.reduction import analysis, strength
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
    # each law's settings against its own base: another law's cheaper setting beats none
    other = pd.DataFrame({"setting": ["hm_a", "hm_b"], "study_core_hours": [0.5, 6.0],
                          "delta_phi_cv_deg": [0.1, 0.05], "law": ["hertz_mindlin"] * 2})
    both = pd.concat([table.assign(law="spring"), other], ignore_index=True)
    assert levers.pareto_front(both) == ["a", "c", "e", "hm_a", "hm_b"]


def test_the_whole_study_counts_two_sizes_three_laws_four_loads():
    parsed = sweep.load_sweep(levers.shipped_sweep())
    factor = levers.study_factor(sweep.variant_case(parsed.base, parsed.variants[0]))
    # 4 loads x (1 + 1 + 2 steps) x (1 + atoms(2000) / atoms(1500)); the walls and plate
    # add the same few hundred atoms to both sizes, so the ratio lies between 1 and 4/3
    assert 16 * 2 < factor < 16 * (1 + 4 / 3)


def test_the_chart_is_written(tmp_path):
    table = pd.DataFrame({"setting": ["v15", "x", "y"], "n_specimens": [4, 4, 0],
                          "study_core_hours": [3.0, 1.0, 2.0],
                          "delta_phi_cv_deg": [0.0, 0.6, math.nan],
                          "ci_low_deg": [math.nan, -0.8, math.nan],
                          "ci_high_deg": [math.nan, 2.0, math.nan],
                          "n_specimens_all": [4, 4, 2], "delta_phi_cv_deg_all": [0.0, 0.5, 1.0],
                          "ci_low_deg_all": [math.nan, -0.9, -3.0],
                          "ci_high_deg_all": [math.nan, 1.9, 5.0]})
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


def test_a_variant_part_way_gives_its_figures_so_far_and_no_verdict(tmp_path):
    # k0p1 has run some of its tests (figures, no verdict yet); k0p1_s34 is complete and
    # stable. v15_s34 is part-way too, but v15 itself is unstable, and that verdict stands
    sweep_file = levers.shipped_sweep()
    pd.DataFrame({"variant": ["v15", "v15_s34", "k0p1", "k0p1_s34"],
                  "max_overlap_share": [0.001, 0.004, 0.03, 0.01],
                  "chatter_share": [0.0, 0.0, 0.0, 0.002],
                  "energy_ratio": [1.1, 1.0, 1.3, 1.2],
                  "stable": [False, None, None, True]}).to_csv(tmp_path / "sweep.csv",
                                                              index=False)
    found = levers.stability_of(tmp_path, sweep_file).set_index("setting")
    assert found.loc["k0p1", "max_overlap_share"] == 0.03
    assert found.loc["k0p1", "chatter_share"] == 0.002
    assert found.loc["k0p1", "stable"] is None
    assert found.loc["v15", "stable"] is False and found.loc["v15", "max_overlap_share"] == 0.004


# --------------------------------------------------------------------------- which tests count

#: the shipped rule at d50 = 3 mm (cases/levers_cs.toml's test.json records)
RULE = strength.StopRule(min_distance_m=0.005, post_peak_m=0.003, window_fraction=0.5,
                         window_m=0.003, tau_trend=0.05, tau_se_fraction=0.03,
                         height_trend_d50=0.1, d50_m=0.003)


def _curve(d_mm, tau_kpa):
    frame = pd.DataFrame({"disp_m": np.asarray(d_mm) / 1e3, "tau_pa": np.asarray(tau_kpa) * 1e3,
                          "plate_y_m": 0.1 + 0 * np.asarray(d_mm)})
    return analysis.shear_curve(frame)


def test_a_plateau_stops_at_the_first_look_past_the_least_distance():
    rng = np.random.default_rng(3)
    d = np.arange(0, 20.0001, 0.01)
    tau = 50.0 * np.minimum(d / 1.0, 1.0) + rng.normal(0, 0.3, len(d))
    judged = levers.study_strength(_curve(d, tau), RULE)
    # every criterion holds on a flat plateau from 1 mm, so the rule is met at the first
    # look at or past min_distance (5 mm), and the window there is 2-5 mm (at least 3 mm)
    assert judged.state == strength.CRITICAL_STATE
    assert judged.stop_mm == pytest.approx(5.0)
    assert judged.tau_cv_kpa == pytest.approx(tau[(d >= 2.0) & (d <= 5.0 + 1e-9)].mean(), rel=1e-3)


def test_a_curve_still_rising_at_15_mm_is_unfinished_and_read_up_to_15_mm_only():
    d = np.arange(0, 20.0001, 0.01)
    judged = levers.study_strength(_curve(d, 10.0 + 5.0 * d), RULE)
    assert judged.state == strength.UNFINISHED and math.isnan(judged.stop_mm)
    # the window is the last half of the 15 mm: the mean of 10 + 5 d over 7.5-15 mm
    assert judged.tau_cv_kpa == pytest.approx(10.0 + 5.0 * 11.25, rel=1e-3)


def test_a_flagged_test_takes_its_specimen_out_of_the_headline_only():
    tests = _tests("x", {"s1": 20.0, "s2": 22.0}).assign(counts=True)
    tests.loc[(tests["specimen"] == "s2") & (tests["sigma_kpa"] == 400.0), "counts"] = False
    assert list(levers.specimen_phis(tests).index) == ["s1"]
    assert list(levers.specimen_phis(tests, flagged_included=True).index) == ["s1", "s2"]
    base = _tests("v15", {"s1": 19.0, "s2": 21.5}).assign(counts=True)
    row = levers.lever_table({"v15": ("base", base), "x": ("time-step ratio", tests)}
                             ).set_index("setting").loc["x"]
    assert row["n_specimens"] == 1 and row["delta_phi_cv_deg"] == pytest.approx(1.0)
    assert row["n_specimens_all"] == 2 and row["delta_phi_cv_deg_all"] == pytest.approx(0.75)
    assert row["tests_counted"] == 3 and row["tests"] == 4


def test_the_stop_rule_lever_reads_the_study_tau_cv_and_the_cost_to_the_stop():
    tests = pd.DataFrame({"specimen": ["s1"], "sigma_kpa": [100.0], "tau_cv_kpa": [40.0],
                          "tau_cv_study_kpa": [41.0], "core_s": [300.0],
                          "core_s_to_stop": [150.0], "atom_steps": [2e9],
                          "atom_steps_to_stop": [1e9]})
    read = levers.read_with_stop_rule(tests, "v15 + stop rule")
    assert read.loc[0, "tau_cv_kpa"] == 41.0 and read.loc[0, "core_s"] == 150.0
    assert read.loc[0, "atom_steps"] == 1e9 and read.loc[0, "setting"] == "v15 + stop rule"


def test_the_rate_law_fits_the_base_and_the_velocities_of_the_levers_box_only():
    def at(setting, velocity, phis):
        return _tests(setting, phis).assign(velocity_mm_s=velocity, counts=True)

    # phi = specimen + 0.1 deg per mm/s, exactly: the linear law's slope is 0.1, so
    # phi(5) - phi(1) = 0.4 deg; the protocol (another box) is left out, or the 9 deg
    # offset would show
    settings = {"v15": ("base", at("v15", 15.0, {"s1": 21.5, "s2": 23.5})),
                "v5": ("shear velocity", at("v5", 5.0, {"s1": 20.5, "s2": 22.5})),
                "v2p5": ("shear velocity", at("v2p5", 2.5, {"s1": 20.25, "s2": 22.25})),
                "protocol": ("shear velocity", at("protocol", 5.0, {"s1": 29.5, "s2": 31.5}))}
    fits = levers.rate_law(settings)
    linear = fits[(fits["model"] == "linear in V") & (fits["tests"] == "default rule")].iloc[0]
    assert linear["velocities"] == "2.5 5 15" and linear["specimens"] == 2
    # phi through the origin of tau = tan(phi) sigma is phi itself, so the slope is exact
    assert linear["dphi"] == pytest.approx(0.4, abs=1e-9)


def test_the_study_budget_multiplies_specimens_loads_and_the_cost_of_a_test():
    parsed = sweep.load_sweep(levers.shipped_sweep())
    case = sweep.variant_case(parsed.base, parsed.variants[0])
    budget = pd.DataFrame({"rule": ["critical_state"], "specimens_for_0.5deg": [7],
                           "specimens_for_0.5deg_at_upper_sd": [18]})
    found = levers.study_budget(1000.0, case, budget).set_index(["law", "n_particles", "sd_from"])
    spring = found.loc[("spring", 1500, "pooled SD")]
    assert spring["core_s_per_test"] == 1000.0 and spring["specimens"] == 7
    assert spring["core_hours"] == pytest.approx(7 * 4 * 1000.0 / 3600)
    # Hertz/Mindlin at half the step: twice the steps on the same atoms
    assert found.loc[("hertz_mindlin", 1500, "its upper bound"), "core_hours"] == pytest.approx(
        18 * 4 * 2000.0 / 3600)
    bigger = found.loc[("distance", 2000, "pooled SD"), "core_s_per_test"]
    assert 1000.0 < bigger < 1000.0 * 4 / 3


def test_the_missed_criteria_are_read_from_the_strength_reason():
    reason = ("hard limit reached before the stop rule was met: tau's change, +3 kPa over the "
              "window (90% interval -1 to +7), is not yet shown within +-2 kPa; the window's "
              "mean tau 40 ± 3 kPa is not yet precise to 3%; plate height changes by +0.5 mm "
              "over the window (limit 0.3 mm)")
    assert levers.missed_criteria(reason) == [
        "tau's change not shown within the tolerance",
        "the window's mean not precise to the target", "the plate height still changes"]


def test_each_setting_carries_its_dimensionless_numbers_by_hand():
    found = levers.setting_numbers(levers.shipped_sweep(),
                                   ["v15", "k0p3", "protocol", "v15 + stop rule"]).set_index("setting")
    # kappa = k_n / (sigma t): 1e8 / (1e5 Pa x 0.01 m) = 1e5, and 0.3 of it for k x 0.3
    assert found.loc["v15", "kappa_100kpa"] == pytest.approx(1e5)
    assert found.loc["k0p3", "kappa_100kpa"] == pytest.approx(3e4)
    # I = gamma_dot d50 sqrt(rho / sigma), gamma_dot = V / (10 d50): V / 10 sqrt(rho / sigma)
    assert found.loc["protocol", "inertial_100kpa"] == pytest.approx(
        0.005 / 10 * math.sqrt(2650 / 1e5), rel=1e-6)
    # the stiffness lever keeps the step ratio; the stop rule's row is the base's setting
    assert found.loc["k0p3", "dt_ratio"] == pytest.approx(found.loc["v15", "dt_ratio"], rel=1e-3)
    assert found.loc["v15 + stop rule"].equals(found.loc["v15"])


def test_a_setting_of_another_law_is_paired_against_that_law_s_own_base():
    hm_base = sweep.Variant("hm_v15", {"study.laws": ["hertz_mindlin"], "time.dt_s": 2e-7})
    hm_soft = sweep.Variant("hm_k0p3", {"study.laws": ["hertz_mindlin"], "time.dt_s": 3.65e-7,
                                        "contact.kn_n_per_m": 3e7})
    # the half step is Hertz/Mindlin's base, not a time-step lever
    assert levers.lever_of(hm_base, hm_base) == "base"
    assert levers.lever_of(hm_soft, hm_base) == "contact stiffness"
    spring = {"s1": 20.0, "s2": 21.0}
    settings = {"v15": ("base", _tests("v15", spring).assign(law="spring")),
                "hm_v15": ("base", _tests("hm_v15", {"s1": 22.0, "s2": 24.0}).assign(law="hertz_mindlin")),
                "hm_k0p3": ("contact stiffness",
                            _tests("hm_k0p3", {"s1": 22.5, "s2": 24.5}).assign(law="hertz_mindlin"))}
    table = levers.lever_table(settings).set_index("setting")
    assert table.loc["hm_k0p3", "base"] == "hm_v15"
    assert table.loc["hm_k0p3", "delta_phi_cv_deg"] == pytest.approx(0.5)
    assert table.loc["hm_v15", "verdict"] == "base"
    # the bases are not differences: the pooled SD has only hm_k0p3's pairs (SD 0)
    assert levers.pooled_paired_sd(table.reset_index()) == (pytest.approx(0.0), 1)


def _hm_rows():
    rows = []
    for setting, phis, core_s in (("hm_v15", {"s1": 22.0, "s2": 24.0}, 400.0),
                                  ("hm_k0p3", {"s1": 22.5, "s2": 24.0}, 300.0)):
        rows.append(_tests(setting, phis).assign(
            law="hertz_mindlin", velocity_mm_s=15.0, state=strength.CRITICAL_STATE, counts=True,
            stop_mm=math.nan, tau_cv_study_kpa=lambda t: t["tau_cv_kpa"], reason="",
            core_s=core_s, core_s_to_stop=core_s, atom_steps_to_stop=1e9))
    return pd.concat(rows, ignore_index=True)[levers.TEST_COLUMNS]


def test_the_page_is_made_again_from_the_tests_table_it_wrote(tmp_path):
    written = _hm_rows()
    written.to_csv(tmp_path / levers.TESTS_TABLE, index=False)
    settings, planned = levers.collect(tmp_path, levers.shipped_sweep(), laws=("hertz_mindlin",))
    # only the law asked for is planned, and the base's stop rule row is added
    assert {"hm_v15", "hm_k0p3", "hm_dt0p3", "hm_k0p1"} <= set(planned)
    assert "v15" not in planned and all(name.startswith("hm_") for name in planned)
    _, planned = levers.collect(tmp_path, levers.shipped_sweep(), only=("hm_v15", "hm_k0p3"))
    assert planned == ["hm_v15", "hm_k0p3"]
    with pytest.raises(ValueError, match="no setting named hm_v16"):
        levers.collect(tmp_path, levers.shipped_sweep(), only=("hm_v16",))
    assert set(settings) == {"hm_v15", "hm_k0p3", "hm_v15 + stop rule"}
    assert settings["hm_k0p3"][0] == "contact stiffness"
    again = levers.tests_table(settings)
    pd.testing.assert_frame_equal(again.reset_index(drop=True), written, check_dtype=False)
    table = levers.lever_table(settings).set_index("setting")
    # phi through the origin of exact tau = tan(phi) sigma: +0.5 on s1, 0 on s2
    assert table.loc["hm_k0p3", "delta_phi_cv_deg"] == pytest.approx(0.25)
    # the whole page stands on that law's own runs, the spring base absent
    page, _, text, tests = levers.page(tmp_path, levers.shipped_sweep(), None, "cmd",
                                       only=("hm_v15", "hm_k0p3"))
    assert list(page["setting"]) == ["hm_v15", "hm_k0p3", "hm_v15 + stop rule"]
    assert page.set_index("setting").loc["hm_k0p3", "delta_phi_cv_deg"] == pytest.approx(0.25)
    assert "rate law" not in text and "not run yet" not in text and len(tests) == len(written)
    # the shipped sweep plans specimens 1-4 for both; these rows have two
    assert "**Partial**: hm_v15 has 2 of its 4 specimens; hm_k0p3 has 2 of its 4" in text


def test_a_law_s_table_without_the_spring_base_costs_the_study_in_its_own_unit():
    table = pd.DataFrame({"setting": ["hm_v15", "hm_k0p3"], "law": ["hertz_mindlin"] * 2,
                          "base": ["hm_v15"] * 2, "core_s_per_test": [400.0, 300.0]})
    # the unit, a spring test, is Hertz/Mindlin's base over its twice as many steps: 200 s
    found = levers.study_core_hours(table, 10.0)
    assert list(found) == pytest.approx([200.0 * 10 / 3600, 0.75 * 200.0 * 10 / 3600])
    # with the spring base there, the unit is its measured test, whatever the other law's
    with_spring = pd.concat([table, pd.DataFrame({"setting": ["v15"], "law": ["spring"],
                                                  "base": ["v15"], "core_s_per_test": [150.0]})],
                            ignore_index=True)
    found = levers.study_core_hours(with_spring, 10.0)
    assert list(found) == pytest.approx([150.0 * 10 / 3600, 0.75 * 150.0 * 10 / 3600,
                                         150.0 * 10 / 3600])


def test_the_page_weighs_hertz_mindlin_at_its_measured_cost_beside_the_spring_base(tmp_path):
    spring = _hm_rows().assign(law="spring", setting=lambda t: t["setting"].map(
        {"hm_v15": "v15", "hm_k0p3": "k0p3"}), core_s=100.0, core_s_to_stop=100.0)
    rows = pd.concat([_hm_rows().assign(core_s=440.0, core_s_to_stop=440.0), spring],
                     ignore_index=True)
    rows.to_csv(tmp_path / levers.TESTS_TABLE, index=False)
    _, _, text, _ = levers.page(tmp_path, levers.shipped_sweep(), None, "cmd",
                                only=("v15", "k0p3", "hm_v15", "hm_k0p3"))
    # by hand: 440 / 100 = 4.4 times, 2.2 a step; the study's 1 + 1 + 2 units become
    # 1 + 1 + 4.4, 1.60 times as much
    assert "costs 4.4 times the spring base's (440 against 100 core s)" in text
    assert "2.2 times the cost of a step" in text and "costs 1.60 times the figures" in text


def test_a_ramped_test_is_charged_the_steps_its_box_needs_to_reach_15_mm():
    velocity, dt = 0.015, 4e-7
    step_m = velocity * dt
    ramp = round(2 * 0.001 / step_m)       # 1 mm of ramp: R steps
    # by hand: the box moves V dt k / R in its step k <= R, then V dt; count the steps to 15 mm
    travel, k = 0.0, 0
    while travel < 0.015 - 1e-12:
        k += 1
        travel += step_m * min(1.0, k / ramp)
    assert levers.steps_to_window_end(velocity, dt, ramp) == pytest.approx(k, abs=1.0)
    assert levers.steps_to_window_end(velocity, dt) == pytest.approx(0.015 / step_m)
    # the ramp is the steps of 1 mm at V longer: 1/15 of the steady shear
    assert k / (0.015 / step_m) == pytest.approx(16 / 15, rel=1e-4)


def test_a_combination_is_paired_against_the_protocol_and_costed_against_the_base():
    base = {"s1": 20.0, "s2": 21.0, "s3": 19.0, "s4": 20.5}
    protocol = {s: phi + 1.0 for s, phi in base.items()}
    shift = {"s1": 0.2, "s2": -0.4, "s3": 0.1, "s4": 0.5}
    combination = {s: protocol[s] + shift[s] for s in base}
    settings = {"v15": ("base", _tests("v15", base).assign(core_s=100.0)),
                "v5": ("shear velocity", _tests("v5", protocol).assign(core_s=300.0)),
                "v5_k0p3": ("combination", _tests("v5_k0p3", combination).assign(core_s=150.0))}
    table = levers.lever_table(settings)
    table["study_core_hours"] = levers.study_core_hours(table, factor=36.0)
    rows = table.set_index("setting")
    d = np.array(list(shift.values()))
    assert rows.loc["v5_k0p3", "base"] == "v5"
    assert rows.loc["v5_k0p3", "delta_phi_cv_deg"] == pytest.approx(d.mean(), abs=1e-9)
    assert rows.loc["v5", "delta_phi_cv_deg"] == pytest.approx(1.0, abs=1e-9)
    # cost in units of the base's test: 1.5 x 100 core s x 36 tests, not 0.5 x the protocol's
    assert rows.loc["v5_k0p3", "study_core_hours"] == pytest.approx(1.5 * 100 * 36 / 3600)
    # read against another reference, the combination is not a point of the levers' front
    assert "v5_k0p3" not in levers.pareto_front(table)
    # the equivalence test's 90 % interval, by hand
    half = stats.t.ppf(0.95, 3) * d.std(ddof=1) / 2
    text = levers.combination_markdown(settings, table)
    assert f"[{d.mean() - half:+.2f}, {d.mean() + half:+.2f}]" in text
    verdict = "the same" if abs(d.mean()) + half < 0.5 else "not resolved"
    assert verdict in text


def test_a_setting_short_of_its_planned_specimens_is_labelled_partial():
    settings = {"v15": ("base", _tests("v15", {"s1": 20.0, "s2": 21.0})),
                "x": ("damping ratio", _tests("x", {"s1": 20.5}))}
    table = levers.lever_table(settings)
    for column in ("stops_before_15_mm", "max_overlap_share", "stable", "inertial_100kpa",
                   "kappa_100kpa", "damping_number_100kpa", "dt_ratio"):
        table[column] = 0
    text = levers.markdown(table, "cmd", ["v15", "x"], {"v15": 2, "x": 2})
    assert "**Partial**: x has 1 of its 2 specimens" in text
    assert "v15 has" not in text
    assert "Partial" not in levers.markdown(table, "cmd", ["v15", "x"], {"v15": 2, "x": 1})


def test_a_stop_rule_that_stops_only_flagged_tests_reads_no_headline_difference(tmp_path):
    # three specimens of one base; the rule stops s3's 400 kPa test at 10 mm, where its
    # tau_cv is 5 kPa lower, and that test is flagged (the default rule does not count it)
    rows = _tests("hm_v15", {"s1": 22.0, "s2": 24.0, "s3": 23.0}).assign(
        law="hertz_mindlin", velocity_mm_s=15.0, state=strength.CRITICAL_STATE, counts=True,
        stop_mm=math.nan, tau_cv_study_kpa=lambda t: t["tau_cv_kpa"], reason="",
        core_s_to_stop=100.0, atom_steps_to_stop=1e9)
    stopped = (rows["specimen"] == "s3") & (rows["sigma_kpa"] == 400.0)
    rows.loc[stopped, ["stop_mm", "counts"]] = [10.0, False]
    rows.loc[stopped, "tau_cv_study_kpa"] -= 5.0
    rows[levers.TEST_COLUMNS].to_csv(tmp_path / levers.TESTS_TABLE, index=False)
    page, _, text, _ = levers.page(tmp_path, levers.shipped_sweep(), None, "cmd",
                                   only=("hm_v15",))
    rule = page.set_index("setting").loc["hm_v15 + stop rule"]
    # the headline pairs s1 and s2 only, whose tests ran to 15 mm: zero by construction
    assert rule["stops_before_15_mm"] == 1 and rule["n_specimens"] == 2
    assert rule["delta_phi_cv_deg"] == 0.0 and math.isnan(rule["ci_low_deg"])
    assert rule["verdict"] == "stops no test of a counted specimen before 15 mm"
    # flagged included, s3 enters: its phi through the origin of (100, 400 kPa) moves
    t = math.tan(math.radians(23.0))
    phi_s3 = math.degrees(math.atan((100 * 100 * t + 400 * (400 * t - 5.0)) / (100**2 + 400**2)))
    d = np.array([0.0, 0.0, phi_s3 - 23.0])
    half = stats.t.ppf(0.975, 2) * d.std(ddof=1) / math.sqrt(3)
    assert rule["delta_phi_cv_deg_all"] == pytest.approx(d.mean())
    assert rule["ci_low_deg_all"] == pytest.approx(d.mean() - half)
    assert rule["verdict_all"] == "not resolved"
    assert "stops no test of a counted specimen before 15 mm" in text


def test_the_protocol_in_the_calibration_box_is_read_from_its_window_table(tmp_path):
    # the calibration's table: s1, s2, s3 at three loads (the 200 kPa one is not used)
    windows = pd.DataFrame([
        {"specimen": s, "sigma_kpa": sigma, "tau_7.5_15_kpa": math.tan(math.radians(phi)) * sigma}
        for s, phi in (("s1", 21.0), ("s2", 22.5), ("s3", 30.0)) for sigma in (100.0, 200.0, 400.0)])
    windows.loc[windows["sigma_kpa"] == 200.0, "tau_7.5_15_kpa"] = 1e3
    path = tmp_path / "long_shears.csv"
    windows.to_csv(path, index=False)
    # the base: s1 and s2 only, one of its tests flagged (it still enters: flagged included)
    base = _tests("v15", {"s1": 20.0, "s2": 20.5}).assign(counts=True)
    base.loc[0, "counts"] = False
    diff = levers.calibration_box_difference(pd.read_csv(path), base)
    d = np.array([1.0, 2.0])
    assert diff.n == 2 and diff.mean == pytest.approx(1.5)
    assert diff.high - diff.mean == pytest.approx(stats.t.ppf(0.975, 1) * d.std(ddof=1) / math.sqrt(2))
    text = levers.calibration_box_markdown(path, {"v15": ("base", base)})
    assert "+1.50°" in text and "not resolved" in text and "flagged included" in text
    assert levers.calibration_box_markdown(tmp_path / "none.csv", {"v15": ("base", base)}) == ""


def test_the_chart_s_names_do_not_overlap_on_a_crowded_table():
    # twelve settings of one law at about the same cost and Delta phi: labels at the points
    # would bury each other; the column beside the panel must not
    count = 12
    table = pd.DataFrame({"law": ["spring"] * count, "setting": [f"s{i}" for i in range(count)],
                          "n_specimens": [2] * count, "n_specimens_all": [4] * count,
                          "study_core_hours": np.linspace(2.0, 2.2, count),
                          "delta_phi_cv_deg": np.linspace(0.0, 0.3, count),
                          "ci_low_deg": [-1.0] * count, "ci_high_deg": [1.5] * count,
                          "delta_phi_cv_deg_all": np.linspace(0.1, 0.4, count),
                          "ci_low_deg_all": [-0.9] * count, "ci_high_deg_all": [1.6] * count})
    figure = levers.chart_figure(table)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    renderer = FigureCanvasAgg(figure).get_renderer()
    names = [text for ax in figure.axes for text in ax.texts if "(n=" in text.get_text()]
    assert len(names) == count
    boxes = [text.get_window_extent(renderer) for text in names]
    for i, first in enumerate(boxes):
        for second in boxes[i + 1:]:
            assert not first.overlaps(second)


def test_the_direct_check_pairs_the_slowest_velocity_with_the_protocol_s():
    def at(setting, velocity, phis):
        return _tests(setting, phis).assign(velocity_mm_s=velocity, counts=True)

    # 2.5 mm/s against 5 mm/s on three specimens: differences 0.2, 0.5, 0.8 deg, by hand
    # mean 0.5, sd 0.3, t(0.975, 2) = 4.3027: 0.5 +- 4.3027 x 0.3 / sqrt(3) = [-0.245, +1.245]
    slow = at("v2p5", 2.5, {"s1": 20.2, "s2": 21.5, "s3": 19.8})
    # s3's 400 kPa test flagged: under the default rule two specimens pair, 0.2 and 0.5
    slow.loc[(slow["specimen"] == "s3") & (slow["sigma_kpa"] == 400.0), "counts"] = False
    settings = {"v15": ("base", at("v15", 15.0, {"s1": 19.0, "s2": 20.0, "s3": 18.0})),
                "v5": ("shear velocity", at("v5", 5.0, {"s1": 20.0, "s2": 21.0, "s3": 19.0})),
                "v2p5": ("shear velocity", slow),
                # the protocol's own box is another pairing: never the check's reference
                "protocol": ("shear velocity", at("protocol", 5.0, {"s1": 29.0}))}
    text = levers.slowest_check_markdown(settings)
    assert "v2p5 (2.5 mm/s) against v5" in text
    assert "flagged included: +0.50° [-0.25, +1.25] on 3 specimens, not resolved" in text
    # by hand: 0.35 +- 12.706 x 0.2121 / sqrt(2) = [-1.56, +2.26]
    assert "default rule: +0.35° [-1.56, +2.26] on 2 specimens, not resolved" in text
    # no slower velocity than the protocol's: no check
    assert levers.slowest_check_markdown({k: settings[k] for k in ("v15", "v5")}) == ""


def test_a_rate_law_on_one_specimen_reads_its_point_without_an_interval(recwarn):
    def at(setting, velocity, phis):
        return _tests(setting, phis).assign(velocity_mm_s=velocity, counts=True)

    # one specimen at two velocities: two values for an intercept and a slope, no residual
    settings = {"v15": ("base", at("v15", 15.0, {"s1": 21.0})),
                "v2p5": ("shear velocity", at("v2p5", 2.5, {"s1": 22.0}))}
    text = levers.rate_markdown(levers.rate_law(settings))
    # by hand: slope -1 / 12.5 deg per mm/s, so phi(5) - phi(1) = -4 / 12.5 = -0.32
    assert "| linear in V | 1 | 2 | -0.32 (no interval) | – |" in text
    assert "nan" not in text
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_a_variant_without_a_verdict_leaves_its_setting_s_stability_as_it_was(tmp_path):
    # k0p1_s34 queued (no verdict in the sweep's table, and no figures); v15_s34 ran and
    # failed, and hm_k0p3 lost atoms in its compaction before any shear step: both
    # settings are unstable
    sweep_file = levers.shipped_sweep()
    pd.DataFrame({"variant": ["v15", "v15_s34", "k0p1", "k0p1_s34", "hm_k0p3"],
                  "atom_steps": [5e9, 2e9, 2e9, 0, 0],
                  "max_overlap_share": [0.001, 0.002, 0.01, math.nan, math.nan],
                  "chatter_share": [0.0, 0.0, 0.0, math.nan, math.nan],
                  "energy_ratio": [1.1, 90.0, 1.3, math.nan, math.nan],
                  "stable": [True, False, True, None, False]}).to_csv(tmp_path / "sweep.csv",
                                                                      index=False)
    found = levers.stability_of(tmp_path, sweep_file).set_index("setting")
    assert found.loc["k0p1", "stable"] and found.loc["k0p1", "max_overlap_share"] == 0.01
    assert not found.loc["v15", "stable"] and found.loc["v15", "energy_ratio"] == 90.0
    assert not found.loc["hm_k0p3", "stable"]
