"""The headline of a run (shearbox.output.report.headline): φ_cv with its interval over
specimens, and every other law against the spring law on the same specimens in the one
wording of statistics.verdict, or "no steady strength"."""

from __future__ import annotations

import math

import pandas as pd
from scipy import stats

from shearbox.reduction import analysis
from shearbox.output import report


def results(laws: dict[str, list[tuple[float, str]]], sigma_kpa: float = 100.0) -> pd.DataFrame:
    """results.csv rows: per law, (tau_cv, strength state) for seeds 1, 2, ... at one load."""
    rows = []
    for law, tests in laws.items():
        for seed, (tau, state) in enumerate(tests, start=1):
            rows.append({"test_id": f"n200-s{seed}-{law}", "law": law, "n_particles": 200,
                         "seed": seed, "sigma_kpa": sigma_kpa, "strength_state": state,
                         "complete": True, "tau_cv_kpa": tau, "tau_f_kpa": tau})
    return pd.DataFrame(rows)


def phi(tau: float, sigma: float = 100.0) -> float:
    return math.degrees(math.atan(tau / sigma))


CS, NSS, UNF = "critical_state", "no_steady_strength", "unfinished"


def test_the_spring_law_gets_its_interval_over_the_specimens():
    taus = [50.0, 55.0, 60.0]
    (line,) = report.headline(results({"spring": [(t, CS) for t in taus]}))
    phis = [phi(t) for t in taus]
    mean = sum(phis) / 3
    half = stats.t.ppf(0.975, 2) * pd.Series(phis).std() / math.sqrt(3)
    assert line == (f"spring, 200 discs: φ_cv = {mean:.1f}° (95 % interval "
                    f"{mean - half:.1f} to {mean + half:.1f}°, 3 specimens)")


def test_a_law_without_steady_strength_says_so_in_words():
    lines = report.headline(results({"spring": [(50.0, CS), (55.0, CS), (60.0, CS)],
                                     "distance": [(5.0, NSS), (4.0, NSS), (30.0, UNF)]}))
    assert lines[0].startswith("spring, 200 discs: φ_cv = ")
    assert lines[1] == ("distance, 200 discs: no steady strength (2 of 3 test(s) without one, "
                        "no specimen with a φ_cv)")


def test_another_law_is_set_against_spring_on_the_same_specimens():
    spring = [50.0, 55.0, 60.0, 52.0]
    distance = [40.0, 44.0, 47.0, 41.0]       # about 6 degrees below on every specimen
    lines = report.headline(results({"spring": [(t, CS) for t in spring],
                                     "distance": [(t, CS) for t in distance]}))
    line = lines[1]
    assert line.startswith("distance, 200 discs: φ_cv = ")
    diffs = [phi(d) - phi(s) for d, s in zip(distance, spring)]
    assert f"minus spring on the same 4 specimens: {sum(diffs) / 4:+.1f}°" in line
    assert line.endswith(": resolved (equivalence margin ±1°)")


def test_a_specimen_kept_out_is_counted_and_one_pair_is_not_resolved():
    lines = report.headline(results({"spring": [(50.0, CS), (55.0, CS), (60.0, CS)],
                                     "distance": [(40.0, CS), (4.0, NSS), (30.0, UNF)]}))
    line = lines[1]
    assert "from 1 specimen (no interval)" in line
    assert "2 of 3 specimens kept out (1 without steady strength, 1 unfinished)" in line
    assert line.endswith("against spring: not resolved (fewer than 2 specimens with both)")


def test_the_headline_admits_what_phi_csv_admits():
    """Unfinished tests enter neither by default; with include_incomplete both say so."""
    frame = results({"spring": [(50.0, CS), (55.0, UNF), (60.0, CS)]})
    (line,) = report.headline(frame)
    assert "2 specimens" in line and line.endswith("1 of 3 specimens kept out (1 unfinished)")
    (line,) = report.headline(frame, analysis.Settings(include_incomplete=True))
    assert "(unfinished and incomplete tests included)" in line and "3 specimens" in line


def test_no_tests_no_headline():
    assert report.headline(pd.DataFrame()) == []
