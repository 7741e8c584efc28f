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
