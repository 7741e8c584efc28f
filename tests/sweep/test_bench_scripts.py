"""The rules of the bench scripts that compare protocols, on hand-made tables (no LAMMPS)."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _bench(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def protocol_check():
    return _bench("protocol_check")


@pytest.fixture(scope="module")
def velocity_pairs():
    return _bench("velocity_pairs")


def _row(variant, law, phi, tau100, tau400, atom_steps, complete=True):
    return {"variant": variant, "law": law, "dt_s": 4e-7, "dt_ratio": 0.44,
            "velocity_m_s": 0.015, "wall_s": atom_steps / 1e6, "atom_steps": atom_steps,
            "phi_origin_deg": phi, "phi_residual_deg": phi - 2.0,
            "tau_peak_100kpa": tau100, "tau_peak_400kpa": tau400,
            "inertial_number_max": 2.4e-4, "stable": True, "complete": complete}


def test_deviations_are_taken_within_one_law(protocol_check):
    table = pd.DataFrame([
        _row("reference_044", "spring", 18.0, 40.0, 130.0, 8e9),
        _row("study", "spring", 17.5, 30.0, 128.0, 1e9),
        _row("hertz_study", "hertz_mindlin", 19.0, 35.0, 140.0, 2e9),
    ])
    rows = protocol_check.compare(table).set_index("protocol")
    assert rows.loc["study", "dphi_vs_reference_044_deg"] == pytest.approx(-0.5)
    assert rows.loc["study", "dtau_100kpa_vs_reference_044_pct"] == pytest.approx(-25.0)
    assert rows.loc["study", "speedup_atom_steps_vs_reference_044"] == pytest.approx(8.0)
    # the spring reference says nothing about another law's error
    assert math.isnan(rows.loc["hertz_study"].get("dphi_vs_reference_044_deg", math.nan))
    assert "–" in protocol_check.markdown(protocol_check.compare(table)).splitlines()[-1]


def test_a_protocol_missing_a_load_has_no_phi(protocol_check):
    table = pd.DataFrame([
        _row("reference_044", "spring", 18.0, 40.0, math.nan, 4e9),
        _row("study", "spring", 17.5, 30.0, 128.0, 1e9),
    ])
    rows = protocol_check.compare(table).set_index("protocol")
    assert math.isnan(rows.loc["reference_044", "phi_deg"])
    assert math.isnan(rows.loc["study", "dphi_vs_reference_044_deg"])


def _test(seed, sigma, velocity, tau, dt_ratio=0.44, run="a"):
    return {"test_id": f"n1500-s{seed}-spring-{sigma:g}kpa", "run": run, "law": "spring",
            "n_particles": 1500, "seed": seed, "sigma_kpa": sigma, "velocity_mm_s": velocity,
            "dt_ratio": dt_ratio, "shear_distance_mm": 3.0, "complete": True,
            "tau_peak_kpa": tau, "tau_residual_kpa": 0.9 * tau, "inertial_number": 1e-4}


def test_velocity_pairs_refuses_another_step(velocity_pairs):
    results = pd.DataFrame([_test(1, 100, 5, 30.0), _test(1, 100, 15, 28.0, dt_ratio=0.75)])
    assert "dt_ratio" in velocity_pairs.check_protocols(results)
    twice = pd.DataFrame([_test(1, 100, 15, 30.0), _test(1, 100, 15, 30.0, run="b")])
    assert "twice" in velocity_pairs.check_protocols(twice)


def test_velocity_pairs_pairs_by_specimen_and_load(velocity_pairs):
    # seed 1 strengths tan(20 deg) * sigma at 5 mm/s and tan(18 deg) * sigma at 15 mm/s
    slow, fast = math.tan(math.radians(20)), math.tan(math.radians(18))
    rows = [_test(1, s, 5, slow * s) for s in (100, 400)]
    rows += [_test(1, s, 15, fast * s) for s in (100, 400)] + [_test(2, 100, 15, 30.0)]
    pairs = velocity_pairs.paired(pd.DataFrame(rows), 5.0, 15.0)
    assert len(pairs) == 2          # seed 2 has no partner at 5 mm/s
    spec = velocity_pairs.per_specimen(pairs).iloc[0]
    assert spec["dphi"] == pytest.approx(2.0, abs=1e-9)
    # a specimen paired at fewer loads than the study has is left out
    assert not len(velocity_pairs.per_specimen(pairs[pairs["sigma_kpa"] == 100],
                                               {("spring", 1500): {100, 400}}))


def test_velocity_pairs_interval_by_hand(velocity_pairs):
    d = velocity_pairs.difference(np.array([1.0, 2.0, 3.0]))
    # mean 2, SD 1, t(0.975, 2) = 4.302653 -> half-width 4.302653 / sqrt(3) = 2.484139
    assert (d["mean"], d["sd"]) == pytest.approx((2.0, 1.0))
    assert (d["low"], d["high"]) == pytest.approx((2.0 - 2.484139, 2.0 + 2.484139), abs=1e-5)
    # t = 2 / (1 / sqrt 3) = 3.4641 on 2 degrees of freedom: p = 0.07418
    assert d["p"] == pytest.approx(0.07418, abs=1e-4)


@pytest.fixture(scope="module")
def velocity_slope():
    return _bench("velocity_slope")


def _phis(values):
    """(seed, velocity, phi) triples as specimen_phis returns them."""
    return pd.DataFrame([{"law": "spring", "n_particles": 1500, "seed": s, "velocity_mm_s": v,
                          "phi_deg": p, "inertial_number": 1e-5 * v} for s, v, p in values])


def test_velocity_slope_recovers_an_exact_slope(velocity_slope):
    # phi = specimen + 0.05 deg per mm/s, nothing else: phi(5) - phi(1) = 0.2 deg exactly
    values = [(s, v, 17.0 + s + 0.05 * v) for s in (1, 2, 3) for v in (5, 15, 30)]
    fits = velocity_slope.fit_models(_phis(values), protocol=5.0, target=1.0).set_index("model")
    linear = fits.loc["linear in V"]
    assert linear["slope"] == pytest.approx(0.05)
    assert (linear["dphi"], linear["low"], linear["high"]) == pytest.approx((0.2, 0.2, 0.2), abs=1e-9)
    assert linear["within"]
    # sqrt V cannot fit a straight line exactly: residuals, and a lack of fit it detects
    assert fits.loc["sqrt V", "residual_sd"] > 0.01
    assert fits.loc["sqrt V", "lack_of_fit_p"] < 0.01


def test_velocity_slope_interval_by_hand(velocity_slope):
    noise = {(1, 5): 0.3, (1, 30): -0.2, (2, 5): -0.4, (2, 30): 0.1, (2, 15): 0.5}
    values = [(s, v, 18.0 + s - 0.04 * v + e) for (s, v), e in noise.items()]
    values.append((3, 15, 25.0))       # one velocity only: no say on the slope
    fits = velocity_slope.fit_models(_phis(values), 5.0, 1.0).set_index("model")
    linear = fits.loc["linear in V"]
    # within-specimen least squares by hand
    frame = _phis(values)
    frame = frame[frame["seed"] != 3]
    x = frame["velocity_mm_s"] - frame.groupby("seed")["velocity_mm_s"].transform("mean")
    y = frame["phi_deg"] - frame.groupby("seed")["phi_deg"].transform("mean")
    b = float((x * y).sum() / (x * x).sum())
    df = len(frame) - 2 - 1
    se = math.sqrt(float(((y - b * x) ** 2).sum()) / df / float((x * x).sum()))
    assert linear["specimens"] == 2 and linear["df"] == df == 2
    assert linear["slope"] == pytest.approx(b)
    assert linear["slope_se"] == pytest.approx(se)
    half = 4.0 * se * 4.30265273       # lever g(5) - g(1) = 4, t(0.975, 2)
    assert (linear["low"], linear["high"]) == pytest.approx((4 * b - half, 4 * b + half))


def test_velocity_slope_leaves_out_a_specimen_short_of_loads(velocity_slope):
    rows = [_test(1, s, v, math.tan(math.radians(19 - 0.01 * v)) * s)
            for v in (5, 30) for s in (100, 400)]
    rows.append(_test(2, 100, 5, 35.0))
    phis = velocity_slope.specimen_phis(pd.DataFrame(rows))
    assert list(phis["seed"]) == [1, 1]
    assert phis["phi_deg"].to_numpy() == pytest.approx([18.95, 18.7])
    # with --loads 100 the second specimen joins
    assert len(velocity_slope.specimen_phis(pd.DataFrame(rows), {100.0})) == 3


def test_velocity_slope_quasi_static_threshold(velocity_slope):
    # an exact slope of 0.05 deg per mm/s: phi leaves 0.5 deg of its V -> 0 limit at 10 mm/s
    values = [(s, v, 17.0 + s + 0.05 * v) for s in (1, 2) for v in (5, 30)]
    fits = velocity_slope.fit_models(_phis(values), 5.0, 1.0).set_index("model")
    assert fits.loc["linear in V", "v_quasi_static"] == pytest.approx(10.0)
    assert fits.loc["linear in V", "v_within_target"] == pytest.approx(11.0)   # 1 + 10
    assert math.isnan(fits.loc["ln V", "v_quasi_static"])
    # phi = specimen + 0.5 sqrt(V): within 0.5 deg of 1 mm/s up to (1 + 1)^2 = 4 mm/s,
    # of V -> 0 up to 1 mm/s
    values = [(s, v, 17.0 + s + 0.5 * math.sqrt(v)) for s in (1, 2) for v in (5, 30)]
    root = velocity_slope.fit_models(_phis(values), 5.0, 1.0).set_index("model").loc["sqrt V"]
    assert (root["v_within_target"], root["v_quasi_static"]) == pytest.approx((4.0, 1.0))


def test_velocity_slope_figure(velocity_slope, tmp_path):
    values = [(s, v, 17.0 + s - 0.05 * v + 0.1 * (-1) ** s) for s in (1, 2, 3) for v in (5, 15, 30)]
    path = tmp_path / "slope.png"
    fits = velocity_slope.fit_models(_phis(values), 5.0, 1.0)
    velocity_slope.slope_figure(_phis(values), fits, path, "test", {"target 1 mm/s": 1.0})
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_spring_pairs_pair_by_specimen_and_load_and_give_a_t_interval():
    pairs = _bench("spring_pairs")
    rows = []
    for specimen, shift in (("n300-s1", 1.0), ("n300-s2", 3.0), ("n300-s3", 2.0)):
        for sigma in (100.0, 200.0):
            for law, extra in (("spring", shift), ("spring_builtin", 0.0)):
                rows.append({"specimen_id": specimen, "sigma_kpa": sigma, "law": law,
                             "tau_peak_kpa": 0.5 * sigma + extra, "complete": True})
    rows.append({"specimen_id": "n300-s4", "sigma_kpa": 100.0, "law": "spring",   # no partner
                 "tau_peak_kpa": 99.0, "complete": True})
    wide = pairs.paired(pd.DataFrame(rows), "tau_peak_kpa")
    assert len(wide) == 6
    diff = (wide["spring"] - wide["spring_builtin"]).to_numpy()
    assert sorted(diff) == [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]
    # mean 2, sd sqrt(0.8), t(0.975, 5) = 2.5706: half-width 2.5706 sqrt(0.8 / 6)
    half = 2.5706 * math.sqrt(0.8 / 6)
    text = pairs.interval(diff)
    assert text.startswith("+2.00") and f"{2 - half:+.2f} to {2 + half:+.2f}" in text
