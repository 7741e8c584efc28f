"""The check's page (shearbox.studies.pages.express_check) against calculations by hand:
the pairing per specimen, the default rule's counting, the 90 % and 95 % intervals, and
that no verdict is read before every planned specimen is in."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from shearbox.studies.pages import express_check, levers


def _tests(setting: str, phis_deg: dict[str, float], flagged: set[str] = frozenset()):
    """Test rows on tau = tan(phi) sigma; the 400 kPa test of a specimen in ``flagged``
    does not count under the default rule."""
    rows = []
    for specimen, phi in phis_deg.items():
        for sigma in levers.LOADS_KPA:
            rows.append({"setting": setting, "specimen": specimen, "sigma_kpa": sigma,
                         "tau_cv_kpa": math.tan(math.radians(phi)) * sigma,
                         "tau_cv_valid": True, "core_s": 100.0, "atom_steps": 1e9,
                         "counts": not (specimen in flagged and sigma == 400.0)})
    return pd.DataFrame(rows)


PROTOCOL = {"n1500-s5": 20.0, "n1500-s6": 21.0, "n1500-s7": 19.5, "n1500-s10": 20.2}
SHIFT = {"n1500-s5": -0.2, "n1500-s6": 0.1, "n1500-s7": -0.4, "n1500-s10": 0.05}


def _table(flagged=frozenset()):
    combination = {s: PROTOCOL[s] + SHIFT[s] for s in PROTOCOL}
    return express_check.specimen_table(_tests("v5_k0p3", combination, flagged),
                                        _tests("v5", PROTOCOL))


def test_the_pairs_and_both_intervals_by_hand():
    table = _table()
    assert list(table["specimen"]) == ["n1500-s5", "n1500-s6", "n1500-s7", "n1500-s10"]
    found = express_check.figures(table, planned=4).set_index("reading")
    d = np.array([SHIFT[s] for s in table["specimen"]])
    sd = d.std(ddof=1)
    for level, low, high in ((0.90, "ci90_low_deg", "ci90_high_deg"),
                             (0.95, "ci_low_deg", "ci_high_deg")):
        half = stats.t.ppf(0.5 + level / 2, len(d) - 1) * sd / math.sqrt(len(d))
        assert found.at["default rule", low] == pytest.approx(d.mean() - half, abs=1e-9)
        assert found.at["default rule", high] == pytest.approx(d.mean() + half, abs=1e-9)
    # all four in: a verdict, read as every protocol difference is (by hand the 90 %
    # interval is -0.386 to +0.161, inside +-0.5, and the 95 % one, -0.482 to +0.257,
    # spans zero)
    assert found.at["default rule", "ci90_low_deg"] == pytest.approx(-0.3858, abs=1e-4)
    assert found.at["default rule", "verdict"] == "the same"


def test_a_flagged_test_drops_its_specimen_from_the_default_rule_only():
    found = express_check.figures(_table(flagged={"n1500-s6"}), planned=4).set_index("reading")
    assert found.at["default rule", "n_specimens"] == 3
    assert found.at["flagged included", "n_specimens"] == 4
    d = np.array([SHIFT[s] for s in ("n1500-s5", "n1500-s7", "n1500-s10")])
    assert found.at["default rule", "delta_phi_cv_deg"] == pytest.approx(d.mean(), abs=1e-9)


def test_no_verdict_before_every_planned_specimen_is_in():
    found = express_check.figures(_table(), planned=24).set_index("reading")
    assert found.at["default rule", "verdict"].startswith("partial: no verdict before 24")
    assert math.isfinite(found.at["default rule", "ci90_low_deg"])   # the running figures stay


def test_the_pair_must_be_one_combination_and_its_reference(tmp_path):
    assert express_check.the_pair(tmp_path / "x.toml", ["v5", "v5_k0p3"]) == ("v5_k0p3", "v5")
    with pytest.raises(ValueError, match="x.toml: a check needs one combination"):
        express_check.the_pair(tmp_path / "x.toml", ["v5"])


def test_each_tests_stability_is_read_from_its_variants_diagnostics(tmp_path):
    """with_stability finds a test's diagnostics.json in its setting's variant folder; a
    test without one reads as not stable, and saved rows keep what they had."""
    from shearbox.storage import runfolder
    from shearbox.paths import REPO_DIR
    sweep_file = REPO_DIR / "sweeps" / "express_check.toml"
    folder = runfolder.test_folder(tmp_path / "v5", "n1500-s5-spring-100kpa")
    folder.mkdir(parents=True)
    runfolder.write_diagnostics(folder, runfolder.Diagnostics(stable=True, max_overlap_share=0.0012))
    tests = _tests("v5", {"n1500-s5": 20.0})
    tests["law"] = "spring"
    found = express_check.with_stability(tmp_path, sweep_file, "v5", tests)
    by_load = found.set_index("sigma_kpa")
    assert by_load.at[100.0, "stable"] and by_load.at[100.0, "max_overlap_share"] == 0.0012
    assert not by_load.at[400.0, "stable"] and math.isnan(by_load.at[400.0, "max_overlap_share"])
    assert express_check.with_stability(tmp_path / "elsewhere", sweep_file, "v5", found) is found


def test_the_spread_across_specimens_and_the_correlation_by_hand():
    table = _table()
    row = express_check.spread(table).set_index("reading").loc["flagged included"]
    protocol = np.array([PROTOCOL[s] for s in table["specimen"]])
    combination = protocol + np.array([SHIFT[s] for s in table["specimen"]])
    # phi_cv comes back from tan(phi) sigma through the origin, so to rounding
    for side, x in (("protocol", protocol), ("combination", combination)):
        sd = x.std(ddof=1)
        assert row[f"sd_{side}_deg"] == pytest.approx(sd, abs=1e-9)
        # chi-squared with 3 degrees of freedom: 0.2158 and 9.3484 at 2.5 and 97.5 %
        assert row[f"sd_{side}_low_deg"] == pytest.approx(sd * math.sqrt(3 / 9.3484), rel=1e-4)
        assert row[f"sd_{side}_high_deg"] == pytest.approx(sd * math.sqrt(3 / 0.2158), rel=1e-3)
    r = stats.pearsonr(protocol, combination)[0]
    assert row["correlation"] == pytest.approx(r, abs=1e-9)
    half = 1.959964 / math.sqrt(4 - 3)
    assert row["correlation_low"] == pytest.approx(math.tanh(math.atanh(r) - half), abs=1e-6)
    assert row["sd_unpaired_deg"] == pytest.approx(
        math.hypot(protocol.std(ddof=1), combination.std(ddof=1)), abs=1e-9)
    # the protocol's SD, 0.6238 degree: t(0.975, n - 1) 0.6238 / sqrt(n) <= 0.5 first at
    # n = 9 (2.306 x 0.6238 / 3 = 0.480; at 8, 2.365 x 0.6238 / 2.828 = 0.522)
    assert protocol.std(ddof=1) == pytest.approx(0.6238, abs=1e-4)
    assert row["specimens_for_margin_protocol"] == 9


def test_the_check_size_is_where_the_simulated_tost_first_passes_four_in_five():
    """At a paired SD of 0.6 degree and a true difference of zero, the size the page gives
    is the least n at which simulated paired checks (90 % interval inside +-0.5 degree)
    pass at least 0.8 of the time, within the simulation's own scatter; a true difference
    beyond the margin has no size."""
    found = express_check.check_size(0.8, 0.6)
    assert math.isnan(found["specimens_for_check_if_mean"])
    n = int(found["specimens_for_check_if_zero"])
    rng = np.random.default_rng(11)

    def passes(size: int) -> float:
        d = rng.normal(0.0, 0.6, size=(40_000, size))
        mean, se = d.mean(axis=1), d.std(axis=1, ddof=1) / np.sqrt(size)
        half = stats.t.ppf(0.95, size - 1) * se
        return float(((mean - half > -0.5) & (mean + half < 0.5)).mean())

    assert passes(n) >= 0.8 - 0.01 and passes(n - 1) < 0.8 + 0.01
