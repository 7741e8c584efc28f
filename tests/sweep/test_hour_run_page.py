"""The page of the paper's study in one run (shearbox.studies.pages.hour_run), checked by
hand on a made-up run: φ_cv through the origin of τ_cv over both loads, under the default
rule and with the flagged tests included, beside the protocol's on the same specimen."""

import math

import pandas as pd
import pytest

from shearbox.studies.pages import hour_run


def _tests(law, taus, states, seed=1, n=1500):
    return pd.DataFrame({
        "test_id": [f"n{n}-s{seed}-{law}-{s}kpa" for s in (100, 400)], "law": law,
        "n_particles": n, "seed": seed, "sigma_kpa": [100.0, 400.0], "tau_cv_kpa": taus,
        "tau_f_kpa": taus, "strength_state": states, "complete": True})


def test_each_law_and_size_reads_its_cost_and_phi_cv_beside_the_protocols():
    run = pd.concat([_tests("spring", [40.0, 160.0], ["critical_state"] * 2),
                     # the 400 kPa test reached the hard limit first: flagged
                     _tests("distance", [30.0, 120.0], ["critical_state", "unfinished"])],
                    ignore_index=True)
    run.loc[run["test_id"] == "n1500-s1-distance-400kpa", "complete"] = True
    costs = pd.DataFrame({"test_id": run["test_id"], "compact_wall_s": 10.0,
                          "shear_wall_s": [90.0, 110.0, 40.0, 60.0], "atom_steps": 1e9})
    protocol = pd.concat([_tests("spring", [38.0, 152.0], ["critical_state"] * 2),
                          _tests("spring", [50.0, 200.0], ["critical_state"] * 2, seed=2)],
                         ignore_index=True)
    table = hour_run.summary(run, costs, protocol).set_index("law")
    spring, distance = table.loc["spring"], table.loc["distance"]
    assert spring["core_s_per_test"] == 110.0 and distance["core_s_per_test"] == 60.0
    assert spring["core_s_all"] == 220.0
    assert spring["phi_cv_critical_state_deg"] == pytest.approx(math.degrees(math.atan(0.4)))
    assert spring["phi_cv_finished_deg"] == pytest.approx(math.degrees(math.atan(0.4)))
    # the protocol on the same specimen (seed 1), not its seed 2
    assert spring["protocol_phi_cv_critical_state_deg"] == pytest.approx(
        math.degrees(math.atan(0.38)))
    # no default-rule figure without both loads; flagged included, through both
    assert math.isnan(distance["phi_cv_critical_state_deg"])
    assert distance["phi_cv_finished_deg"] == pytest.approx(math.degrees(math.atan(0.3)))
    assert math.isnan(distance["protocol_phi_cv_finished_deg"])
    text = hour_run.markdown(table.reset_index(), pours_s=30.0, command="cmd")
    assert "Partial" not in text and "| distance | 1500 | 2 of 2 | 60 |" in text
    assert "340 for the tests and 30 for the pours" in text
