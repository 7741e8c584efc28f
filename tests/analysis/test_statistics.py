"""shearbox.reduction.statistics against independent calculations: by hand, by scipy's own
functions on the same numbers, on synthetic sets whose answer is known."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as scipy_stats

from shearbox.reduction import statistics

SIGMA = (100.0, 200.0, 300.0, 400.0)


def test_phi_through_the_origin_of_an_exact_set():
    # tau = tan(25 deg) sigma exactly: phi = 25, no residual, SE 0
    tau = [s * math.tan(math.radians(25.0)) for s in SIGMA]
    fit = statistics.fit_through_origin(SIGMA, tau)
    assert fit.phi_deg == pytest.approx(25.0, abs=1e-12)
    assert fit.slope_se == pytest.approx(0.0, abs=1e-15)


def test_phi_through_the_origin_by_hand():
    # sigma 1, 2, 3; tau 1, 2.5, 2.5: b = (1 + 5 + 7.5) / 14 = 13.5 / 14
    sigma, tau = [1.0, 2.0, 3.0], [1.0, 2.5, 2.5]
    b = 13.5 / 14
    residual = np.array(tau) - b * np.array(sigma)
    se = math.sqrt(float(residual @ residual) / 2 / 14)
    fit = statistics.fit_through_origin(sigma, tau)
    assert (fit.slope, fit.slope_se) == pytest.approx((b, se))
    assert fit.phi_se_deg == pytest.approx(math.degrees(se / (1 + b * b)))


def test_free_intercept_against_scipy():
    rng = np.random.default_rng(3)
    sigma = np.repeat(SIGMA, 3)
    tau = 12.0 + 0.4 * sigma + rng.normal(0, 2, len(sigma))
    fit = statistics.fit_free_intercept(sigma, tau)
    ref = scipy_stats.linregress(sigma, tau)
    assert (fit.slope, fit.slope_se) == pytest.approx((ref.slope, ref.stderr))
    assert (fit.intercept, fit.intercept_se) == pytest.approx((ref.intercept, ref.intercept_stderr))


def test_mean_interval_by_hand():
    found = statistics.mean_interval([17.0, 18.0, 19.0, math.nan], 0.95)
    # mean 18, sd 1, t(0.975, 2) = 4.302653: half-width 4.302653 / sqrt(3)
    half = 4.302653 / math.sqrt(3)
    assert (found.n, found.mean, found.sd) == (3, 18.0, 1.0)
    assert (found.low, found.high) == pytest.approx((18 - half, 18 + half), abs=1e-5)
    one = statistics.mean_interval([22.0])
    assert one.mean == 22.0 and math.isnan(one.sd) and math.isnan(one.low)
    with pytest.raises(ValueError, match="confidence level"):
        statistics.mean_interval([1.0, 2.0], 1.5)


def test_paired_difference_by_hand():
    a = np.array([20.0, 21.5, 19.0, 22.0])
    b = np.array([19.0, 20.0, 18.5, 20.5])
    # d = 1.0, 1.5, 0.5, 1.5: mean 1.125, sd sqrt(0.229167), t(0.975, 3) = 3.182446
    d = a - b
    sd = math.sqrt(((d - 1.125) ** 2).sum() / 3)
    half = 3.182446 * sd / 2
    t = 1.125 / (sd / 2)
    p = 2 * (1 - scipy_stats.t.cdf(t, 3))
    found = statistics.paired_difference(a, b)
    assert (found.n, found.mean, found.sd) == pytest.approx((4, 1.125, sd))
    assert (found.low, found.high) == pytest.approx((1.125 - half, 1.125 + half), abs=1e-5)
    assert found.p == pytest.approx(p)
    # a NaN on either side drops that pair
    assert statistics.paired_difference([1.0, math.nan, 3.0], [0.0, 1.0, 1.0]).n == 2
    with pytest.raises(ValueError, match="equal lengths"):
        statistics.paired_difference([1.0], [1.0, 2.0])


def _results(rows):
    """results.csv rows: (seed, sigma, tau_f, state[, complete])."""
    out = []
    for seed, sigma, tau, state, *rest in rows:
        out.append({"law": "spring", "n_particles": 1500, "seed": seed, "sigma_kpa": sigma,
                    "tau_f_kpa": tau, "tau_cv_kpa": tau, "strength_state": state,
                    "complete": rest[0] if rest else state != "incomplete",
                    "velocity_mm_s": 5.0})
    return pd.DataFrame(out)


def test_usable_tests_under_each_admission():
    results = _results([(1, 100.0, 40.0, "critical_state"), (1, 200.0, 80.0, "unfinished"),
                        (1, 300.0, 100.0, "incomplete"),
                        (2, 400.0, math.nan, "no_steady_strength")])
    assert list(statistics.usable(results)) == [True, False, False, False]
    assert list(statistics.usable(results, "finished")) == [True, True, False, False]
    assert list(statistics.usable(results, "any")) == [True, True, True, False]
    with pytest.raises(ValueError, match="admit"):
        statistics.usable(results, "all")


def test_a_specimen_without_steady_strength_at_one_load_gives_no_test_to_a_fit():
    results = _results([(1, 100.0, 16.0, "unfinished"), (1, 200.0, -5.0, "no_steady_strength"),
                        (1, 400.0, 246.0, "critical_state"),     # would fit phi = 31.6 deg
                        (2, 100.0, 38.0, "critical_state"), (2, 400.0, 139.0, "critical_state")])
    other_law = results.iloc[[2]].assign(law="spring_builtin")   # same seed, another law
    both = pd.concat([results, other_law], ignore_index=True)
    assert list(statistics.usable(both, "any")) == [False, False, False, True, True, True]


def test_a_strengthless_test_removes_its_specimen_from_its_own_series_only():
    """Two pooled series of one specimen (5 and 15 mm/s): the specimen has no steady
    strength at 400 kPa at 15 mm/s only, so the 5 mm/s envelope keeps it."""
    slow = _results([(1, s, 0.4 * s, "critical_state") for s in SIGMA])
    fast = _results([(1, s, 0.38 * s, "critical_state") for s in SIGMA[:3]]
                    + [(1, 400.0, math.nan, "no_steady_strength")]).assign(velocity_mm_s=15.0)
    pooled = pd.concat([slow, fast], ignore_index=True)
    keep = statistics.usable(pooled, by=["velocity_mm_s"])
    assert list(keep) == [True] * 4 + [False] * 4
    phis, left_out = statistics.specimen_phis(pooled, by=("law", "n_particles", "velocity_mm_s"))
    assert list(phis["velocity_mm_s"]) == [5.0]
    assert phis["phi_deg"].iloc[0] == pytest.approx(math.degrees(math.atan(0.4)))
    assert len(left_out) == 1 and "velocity_mm_s=15.0" in left_out[0]


def test_a_specimen_counts_only_with_a_usable_test_at_every_load():
    slope1, slope2 = math.tan(math.radians(20)), math.tan(math.radians(22))
    rows = [(1, s, slope1 * s, "critical_state") for s in SIGMA]
    rows += [(2, s, slope2 * s, "critical_state") for s in SIGMA[:3]]
    rows += [(2, 400.0, slope2 * 400, "unfinished")]
    phis, left_out = statistics.specimen_phis(_results(rows))
    assert list(phis["specimen"]) == ["n1500-s1"]
    assert phis["phi_deg"].iloc[0] == pytest.approx(20.0)
    assert len(left_out) == 1 and "n1500-s2" in left_out[0] and "400" in left_out[0]
    # admitting finished tests brings specimen 2 in, with its own phi
    phis, left_out = statistics.specimen_phis(_results(rows), admit="finished")
    assert phis["phi_deg"].to_numpy() == pytest.approx([20.0, 22.0]) and not left_out
    # over the three lower loads only, both count
    phis, _ = statistics.specimen_phis(_results(rows), loads=[100, 200, 300])
    assert len(phis) == 2 and set(phis["n_loads"]) == {3}


def test_specimen_loads_can_be_taken_over_a_coarser_grouping():
    # specimen 1 at 5 mm/s has two loads, the study four: with loads_by (law, size) it is
    # short of loads at 5 mm/s; per velocity it would count
    t = math.tan(math.radians(20))
    frame = pd.concat([
        _results([(1, s, t * s, "critical_state") for s in SIGMA]).assign(velocity_mm_s=30.0),
        _results([(1, s, t * s, "critical_state") for s in (100.0, 400.0)])])
    by = ("law", "n_particles", "velocity_mm_s")
    per_velocity, _ = statistics.specimen_phis(frame, by=by)
    assert len(per_velocity) == 2
    coarse, left_out = statistics.specimen_phis(frame, by=by, loads_by=("law", "n_particles"))
    assert list(coarse["velocity_mm_s"]) == [30.0] and len(left_out) == 1


def test_two_tests_of_one_specimen_at_one_load_are_refused():
    rows = [(1, 100.0, 40.0, "critical_state"), (1, 100.0, 41.0, "critical_state")]
    with pytest.raises(ValueError, match="more than one test at one load"):
        statistics.specimen_phis(_results(rows))


def test_paired_specimens_and_interval():
    phis = pd.DataFrame([
        {"law": "spring", "n_particles": 1500, "specimen": f"n1500-s{s}", "seed": s,
         "velocity_mm_s": v, "phi_deg": p}
        for s, v, p in [(1, 5, 20.0), (1, 30, 19.0), (2, 5, 21.5), (2, 30, 20.0),
                        (3, 5, 19.0), (3, 30, 18.5), (4, 5, 22.0)]])
    pairs, table = statistics.paired_specimens(
        phis, "velocity_mm_s", 5, 30, by=("law", "n_particles"))
    assert list(pairs["dphi_deg"]) == pytest.approx([1.0, 1.5, 0.5])   # specimen 4 unpaired
    row = table.iloc[0]
    by_hand = statistics.paired_difference([20.0, 21.5, 19.0], [19.0, 20.0, 18.5])
    assert row["n"] == 3 and row["mean_deg"] == pytest.approx(by_hand.mean)
    assert (row["low_deg"], row["high_deg"]) == pytest.approx((by_hand.low, by_hand.high))


def test_specimen_intervals():
    phis = pd.DataFrame([{"law": "spring", "n_particles": 1500, "specimen": f"n1500-s{s}",
                          "seed": s, "phi_deg": p} for s, p in ((1, 17.0), (2, 18.0), (3, 19.0))])
    row = statistics.specimen_intervals(phis).iloc[0]
    assert (row["specimens"], row["mean_deg"], row["sd_deg"]) == (3, 18.0, 1.0)
    assert row["phi_per_specimen"] == "n1500-s1:17.00;n1500-s2:18.00;n1500-s3:19.00"


def _rate_phis(values):
    return pd.DataFrame([{"law": "spring", "n_particles": 1500, "specimen": f"s{s}", "seed": s,
                          "velocity_mm_s": v, "phi_deg": p} for s, v, p in values])


def test_rate_fit_recovers_an_exact_slope_and_its_threshold():
    values = [(s, v, 17.0 + s + 0.05 * v) for s in (1, 2, 3) for v in (5, 15, 30)]
    fits = statistics.rate_fits(_rate_phis(values), protocol=5.0, target=1.0).set_index("model")
    linear = fits.loc["linear in V"]
    assert linear["slope"] == pytest.approx(0.05)
    assert (linear["dphi"], linear["low"], linear["high"]) == pytest.approx((0.2, 0.2, 0.2), abs=1e-9)
    assert linear["v_quasi_static"] == pytest.approx(10.0)     # 0.5 deg / 0.05 deg per mm/s
    assert linear["v_within_target"] == pytest.approx(11.0)
    assert math.isnan(fits.loc["ln V", "v_quasi_static"])
    assert fits.loc["sqrt V", "lack_of_fit_p"] < 0.01


def test_rate_fit_slope_is_the_within_specimen_least_squares():
    noise = {(1, 5): 0.3, (1, 30): -0.2, (2, 5): -0.4, (2, 30): 0.1, (2, 15): 0.5}
    values = [(s, v, 18.0 + s - 0.04 * v + e) for (s, v), e in noise.items()]
    values.append((3, 15, 25.0))            # one rate only: no say on the slope
    frame = _rate_phis(values)
    linear = statistics.rate_fits(frame, 5.0, 1.0).set_index("model").loc["linear in V"]
    frame = frame[frame["seed"] != 3]
    x = frame["velocity_mm_s"] - frame.groupby("seed")["velocity_mm_s"].transform("mean")
    y = frame["phi_deg"] - frame.groupby("seed")["phi_deg"].transform("mean")
    b = float((x * y).sum() / (x * x).sum())
    se = math.sqrt(float(((y - b * x) ** 2).sum()) / 2 / float((x * x).sum()))
    assert linear["specimens"] == 2 and linear["df"] == 2
    assert (linear["slope"], linear["slope_se"]) == pytest.approx((b, se))
    half = 4.0 * se * 4.30265273
    assert (linear["low"], linear["high"]) == pytest.approx((4 * b - half, 4 * b + half))


def test_measured_rate_difference_of_exact_levels():
    values = [(s, v, 17.0 + s + {1: 0.0, 5: -0.3, 30: -1.0}[v]) for s in (1, 2) for v in (1, 5, 30)]
    found = statistics.measured_rate_difference(_rate_phis(values), 5.0, 1.0)
    assert found["dphi"] == pytest.approx(-0.3) and found["specimens_at_both"] == 2
    assert statistics.measured_rate_difference(_rate_phis(values), 5.0, 2.0) is None


def test_the_equivalence_test_is_the_ninety_percent_interval_inside_the_margin():
    """TOST at 5 % on each side passes exactly when the 90 % t-interval of the mean
    difference lies inside (-margin, +margin): checked against that interval computed here
    from the t quantile, on differences whose mean and spread are known."""
    for shift, spread, n in [(0.1, 0.3, 6), (0.4, 0.3, 6), (0.0, 1.2, 4), (0.9, 0.2, 8)]:
        d = shift + spread * np.array([(-1) ** i * (1 + i % 3) / 2 for i in range(n)])
        d = d - d.mean() + shift
        diff = statistics.paired_difference(d, np.zeros(n))
        half = scipy_stats.t.ppf(0.95, n - 1) * d.std(ddof=1) / math.sqrt(n)
        inside = (shift - half > -1.0) and (shift + half < 1.0)
        assert (statistics.equivalence_p(diff, 1.0) < 0.05) == inside
    # the three words
    same = statistics.paired_difference([0.1, -0.1, 0.05, -0.05, 0.0, 0.02], np.zeros(6))
    assert statistics.verdict(same, 1.0) == "the same"
    wide = statistics.paired_difference([3.0, -2.0, 1.0], np.zeros(3))
    assert statistics.verdict(wide, 1.0) == "not resolved"
    shifted = statistics.paired_difference([2.0, 2.2, 1.9, 2.1], np.zeros(4))
    assert statistics.verdict(shifted, 1.0) == "resolved"


def test_specimens_for_a_half_width_against_t_tables():
    # t(0.975, 5) / sqrt(6) = 2.571 / 2.449 = 1.050 > 1; t(0.975, 6) / sqrt(7) = 2.447 / 2.646
    # = 0.925 <= 1: seven specimens hold an SD of 0.5 degree to +-0.5 degree
    assert statistics.specimens_for(0.5, 0.5) == 7
    # an SD as large as the half-width over sqrt(2) needs fewer; a zero SD the least, 2
    assert statistics.specimens_for(0.5 / 2 ** 0.5, 0.5) < 7
    assert statistics.specimens_for(0.0, 0.5) == 2


def test_the_proportional_noise_factor_by_hand_and_by_simulation():
    # by hand: sqrt(1 + 256) / 17 for 100 and 400 kPa, sqrt(1 + 16 + 81 + 256) / 30 for four
    assert statistics.proportional_noise_factor([100, 400]) == pytest.approx(0.94301, abs=1e-5)
    assert statistics.proportional_noise_factor([1e5, 2e5, 3e5, 4e5]) == pytest.approx(
        0.62716, abs=1e-5)
    # independently: tau wandering by 3 % of itself at each load, fitted by lstsq
    rng = np.random.default_rng(7)
    ratios = []
    for loads in ([100.0, 400.0], [100.0, 200.0, 300.0, 400.0]):
        sigma = np.array(loads)
        tau = 0.36 * sigma * (1 + 0.03 * rng.standard_normal((20000, len(sigma))))
        slopes = np.linalg.lstsq(sigma[:, None], tau.T, rcond=None)[0][0]
        ratios.append(slopes.std() / (0.36 * 0.03))
    assert ratios[0] == pytest.approx(0.94301, rel=0.02)
    assert ratios[1] == pytest.approx(0.62716, rel=0.02)


def test_the_tost_power_is_the_share_of_simulated_checks_that_show_equivalence():
    """Simulated paired checks (normal differences, the 90 % interval inside the margin):
    the share that pass matches the noncentral-t power, and the size found is the least
    that reaches the power asked for."""
    rng = np.random.default_rng(7)
    n, true_difference, sd, margin = 20, 0.1, 0.6, 0.5
    d = rng.normal(true_difference, sd, size=(40_000, n))
    mean, se = d.mean(axis=1), d.std(axis=1, ddof=1) / np.sqrt(n)
    critical = scipy_stats.t.ppf(0.95, n - 1)
    passed = (mean - critical * se > -margin) & (mean + critical * se < margin)
    assert statistics.tost_power(n, true_difference, sd, margin) == pytest.approx(
        passed.mean(), abs=0.01)
    size = statistics.tost_specimens(true_difference, sd, margin, power=0.8)
    assert statistics.tost_power(size, true_difference, sd, margin) >= 0.8
    assert statistics.tost_power(size - 1, true_difference, sd, margin) < 0.8
    # a true difference at the margin can never be shown inside it
    assert statistics.tost_specimens(0.5, sd, margin) is None
