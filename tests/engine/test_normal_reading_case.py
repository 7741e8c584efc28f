"""contact.normal_reading in a case file: defaults, refusals, and the time-step checks on
the tangent stiffness (no engine needed).

Independent figures: the paper's discs, 2-4 mm, 1 cm thick quartz: m_min = 2650 x 0.01 x
pi (1 mm)^2 = 8.325e-5 kg. Linear reading of 1e9 N/m: dt / sqrt(m_min / k) = 3.47 at
1 us, beyond the hard limit 2. Power15 reading of 1e9 N/m^1.5 at the largest working force
F = 400 kPa x 3 mm x 1 cm = 12 N: delta = (F/k)^(2/3), k_tan = 1.5 k delta^(1/2) =
3.43e6 N/m, ratio 0.20.
"""

from __future__ import annotations

import math
import warnings

import pytest

from shearbox.reduction import diagnostics
from shearbox.run import deck
from shearbox.model.case import CaseError, TimeStepWarning, dt_stiffness, parse_case
from shearbox.physics.laws import pair_commands

M_MIN = 2650 * 0.01 * math.pi * 1e-3**2
PAPER_DT = {"time": {"dt_s": 1e-6}}


def parse(raw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TimeStepWarning)
        case = parse_case(raw, "t.toml")
    return case, [w for w in caught if issubclass(w.category, TimeStepWarning)]


def k_tan_paper():
    force = 4e5 * 3e-3 * 1e-2
    delta = (force / 1e9) ** (2 / 3)
    return 1.5 * 1e9 * math.sqrt(delta)


def test_linear_1e9_is_refused_at_the_paper_step():
    with pytest.raises(CaseError, match=r"dt/sqrt\(m_min/kn\) = 3.47"):
        parse({**PAPER_DT, "contact": {"kn_n_per_m": 1e9}})


def test_power15_paper_step_uses_the_tangent_stiffness():
    case, caught = parse({**PAPER_DT, "contact": {"normal_reading": "power15"},
                          "study": {"laws": ["spring", "distance"]}})
    c = case.model.contact
    assert (c.kn_n_per_m, c.ks_n_per_m) == (1e9, 2.5e8)       # the paper's, in N/m^1.5
    assert dt_stiffness(case) == pytest.approx(k_tan_paper(), rel=1e-12)
    ratio = 1e-6 / math.sqrt(M_MIN / k_tan_paper())
    assert ratio == pytest.approx(0.203, abs=1e-3)
    # beyond the distance law's power15 map limit (0.2, docs/stability.md), not the spring's
    text = " ".join(str(w.message) for w in caught)
    assert len(caught) == 1 and "distance (0.2)" in text and "spring (" not in text
    spring_only, caught = parse({**PAPER_DT, "contact": {"normal_reading": "power15"},
                                 "study": {"laws": ["spring"]}})
    assert caught == []                                        # below the spring's 0.65
    # a step beyond the map under power15 says which stiffness it used
    _, caught = parse({"time": {"dt_s": 4.5e-6}, "contact": {"normal_reading": "power15"},
                       "study": {"laws": ["spring"]}})
    assert caught and "tangent stiffness" in str(caught[0].message)


def test_power15_refusals():
    with pytest.raises(CaseError, match="N/m\\^1.5 and must be a plain number"):
        parse({"contact": {"normal_reading": "power15", "kn_n_per_m": "1e6 N/cm"}})
    with pytest.raises(CaseError, match="hertz_mindlin"):
        parse({"contact": {"normal_reading": "power15"},
               "study": {"laws": ["spring", "hertz_mindlin"]}})
    with pytest.raises(CaseError, match="packing.law has spring_builtin"):
        parse({"contact": {"normal_reading": "power15"}, "study": {"laws": ["spring"]},
               "packing": {"law": "spring_builtin"}})


def test_power15_reaches_the_decks_and_the_run_checks():
    case, _ = parse({"time": {"dt_s": 4e-7}, "contact": {"normal_reading": "power15"},
                     "study": {"laws": ["spring", "distance", "spring_literal"],
                               "sizes": [300], "normal_stresses_pa": [1e5]},
                     "box": {"width_m": 0.06, "height_m": 0.06}})
    for test in case.tests():
        spec = deck.test_contact_spec(case, test)
        style = pair_commands(spec)[1]
        assert " normal power15" in style and f" tangential {test.law}" in style
        assert (" walls walls" in style) == (test.law == "distance")
    spec = deck.packing_contact_spec(case, 300)
    assert spec.law == "spring" and " normal power15" in pair_commands(spec)[1]
    meta = {"grain_density_kg_m3": 2650.0, "thickness_m": 0.01, "d_min_m": 2e-3,
            "d50_m": 3e-3, "sigma_pa": 1e5, "dt_s": 4e-7, "kn_n_per_m": 1e9,
            "contact": {"normal_reading": "power15"}}
    force = 1e5 * 3e-3 * 1e-2
    k_tan = 1.5 * 1e9 ** (2 / 3) * force ** (1 / 3)
    assert diagnostics.dt_ratio(meta) == pytest.approx(4e-7 / math.sqrt(M_MIN / k_tan), rel=1e-12)
    meta["contact"] = {"normal_reading": "linear"}
    assert diagnostics.dt_ratio(meta) == pytest.approx(4e-7 / math.sqrt(M_MIN / 1e9), rel=1e-12)


POUR_LINEAR = {"normal_reading": "linear", "kn_n_per_m": 1e8, "ks_n_per_m": 2.5e7}


def test_a_power15_study_may_pour_with_the_linear_reading_of_another_study():
    power15, _ = parse({"contact": {"normal_reading": "power15"}, "packing": POUR_LINEAR})
    linear, _ = parse({})
    poured = deck.packing_contact_spec(power15, 1500)
    assert (poured.normal_reading, poured.kn_n_per_m, poured.ks_n_per_m) == ("linear", 1e8, 2.5e7)
    assert pair_commands(poured) == pair_commands(deck.packing_contact_spec(linear, 1500))
    # the pour's step is checked against its own (linear) stiffness, the test's against
    # the tangent stiffness of power15
    assert dt_stiffness(power15, pour=True) == pytest.approx(1e8)
    assert dt_stiffness(power15) == pytest.approx(k_tan_paper(), rel=1e-12)
    # the test itself keeps power15
    test = power15.tests()[0]
    assert deck.test_contact_spec(power15, test).normal_reading == "power15"


def test_a_pour_under_another_reading_needs_its_own_stiffness():
    with pytest.raises(CaseError, match=r"packing\.kn_n_per_m.*own stiffness"):
        parse({"contact": {"normal_reading": "power15"},
               "packing": {"normal_reading": "linear"}})
    with pytest.raises(CaseError, match=r"ks_n_per_m.*plain number"):
        parse({"packing": {"normal_reading": "power15", "kn_n_per_m": 1e9,
                           "ks_n_per_m": "2.5e5 N/cm"}})


def test_the_pour_s_own_reading_stays_out_of_case_json_while_unset():
    case, _ = parse({})
    assert not {"normal_reading", "kn_n_per_m", "ks_n_per_m"} & set(case.to_dict()["packing"])
    set_, _ = parse({"contact": {"normal_reading": "power15"}, "packing": POUR_LINEAR})
    assert set_.to_dict()["packing"]["normal_reading"] == "linear"


def test_liggghts_refuses_a_pour_under_power15():
    with pytest.raises(CaseError, match=r"packing\.normal_reading.*liggghts"):
        parse({"engine": {"name": "liggghts"}, "study": {"laws": ["spring"]},
               "packing": {"normal_reading": "power15", "kn_n_per_m": 1e9, "ks_n_per_m": 2.5e8}})
