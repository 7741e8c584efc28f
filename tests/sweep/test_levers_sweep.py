"""The levers' sweep (sweeps/levers_cs.toml) does what its comments say: each variant's step
ratio is the one it names, and each variant pours the calibration specimens, so that every
lever is paired on the same packed specimens."""

import math
from pathlib import Path

import pytest

from shearbox.run import study
from shearbox.studies import sweep

REPO = Path(__file__).resolve().parents[2]
SWEEP = REPO / "sweeps" / "levers_cs.toml"
CALIBRATION = REPO / "cases" / "calibration_long.toml"

#: the step ratio dt / sqrt(m_min / k_n) each variant is meant to have (the protocol: 0.438)
PROTOCOL_RATIO = 4.0e-7 / math.sqrt(2650.0 * math.pi * 0.002 ** 2 / 4 * 0.01 / 1.0e8)
INTENDED_RATIO = {"dt0p2": 0.2, "dt0p65": 0.65, "dt0p65_s34": 0.65,
                  # Hertz/Mindlin at half the protocol's step, where it is stable
                  "hm_v15": PROTOCOL_RATIO / 2, "hm_k0p3": PROTOCOL_RATIO / 2,
                  "hm_k0p1": PROTOCOL_RATIO / 2, "hm_dt0p3": 0.3, "hm_v15_s34": PROTOCOL_RATIO / 2,
                  "hm_k0p3_s34": PROTOCOL_RATIO / 2, "hm_h0p5": PROTOCOL_RATIO / 2,
                  "hm_v5": PROTOCOL_RATIO / 2, "hm_h0p05": PROTOCOL_RATIO / 2,
                  "hm_v5_s34": PROTOCOL_RATIO / 2,
                  "hm_dt0p3_s34": 0.3, "hm_h0p05_s34": PROTOCOL_RATIO / 2,
                  "hm_h0p5_s34": PROTOCOL_RATIO / 2,
                  "dt0p2_s34": 0.2, "hm_k0p1_s34": PROTOCOL_RATIO / 2,
                  # 4e-7 s against the tangent stiffness 3.43e6 N/m: 4e-7 / sqrt(8.33e-5 / 3.43e6)
                  "p15": 0.08124, "p15_s34": 0.08124}


def step_ratio(case) -> float:
    """By hand: the smallest disc (2 mm, 1 cm thick, 2650 kg/m^3) against the linear k_n,
    or under power15 against its tangent stiffness 1.5 k_n^(2/3) F^(1/3) at the largest
    working force F = 400 kPa x d50 (3 mm) x 1 cm."""
    p, c = case.model.particles, case.model.contact
    m_min = p.density_kg_m3 * math.pi * p.d_min_m ** 2 / 4 * p.thickness_m
    k = c.kn_n_per_m
    if c.normal_reading == "power15":
        k = 1.5 * c.kn_n_per_m ** (2 / 3) * (400e3 * 0.003 * 0.01) ** (1 / 3)
    return case.model.time.dt_s / math.sqrt(m_min / k)


def pour_lines(folder: Path, specimen: str) -> list[str]:
    text = (folder / "specimens" / specimen / "in.pack").read_text()
    return [line for line in text.splitlines() if not line.lstrip().startswith("#")]


def test_the_protocol_ratio_is_the_one_the_sweep_names():
    assert PROTOCOL_RATIO == pytest.approx(0.438, abs=5e-4)


@pytest.mark.parametrize("variant", sweep.load_sweep(SWEEP).variants, ids=lambda v: v.name)
def test_each_variant_has_its_step_ratio_and_the_calibration_pour(variant, tmp_path):
    case = sweep.variant_case(SWEEP.parent / "../cases/levers_cs.toml", variant)
    intended = INTENDED_RATIO.get(variant.name, PROTOCOL_RATIO)
    assert step_ratio(case) == pytest.approx(intended, rel=2e-4)
    # the calibration's pour for the variant's own seeds (its specimens 1-4, or the
    # check's fresh ones that the later variants take over)
    reference = sweep.variant_case(CALIBRATION, sweep.Variant(
        "ref", {"study.seeds": list(case.model.study.seeds)}))
    study.build(reference, tmp_path / "calibration")
    study.build(case, tmp_path / variant.name)
    for spec in case.specimens():
        assert pour_lines(tmp_path / variant.name, spec.specimen_id) == pour_lines(
            tmp_path / "calibration", spec.specimen_id), variant.name


CHECK = REPO / "sweeps" / "express_check.toml"


def test_the_check_shears_the_pilots_two_settings_on_fresh_specimens_of_the_calibration_pour(tmp_path):
    """The check's variants are the pilot's v5 and v5_k0p3 (the same overrides, the seeds
    aside), on specimens the pilot never saw, as many as the pilot's paired SD of 0.59
    degree asks for a half-width of 0.25 degree (by hand: t(0.975, 23) = 2.0687, and
    2.0687 x 0.59 / sqrt(24) = 0.249, while 23 gives 2.0739 x 0.59 / sqrt(23) = 0.255);
    and each pours what calibration_long would pour for the same seed."""
    pilot = {v.name: v for v in sweep.load_sweep(SWEEP).variants}
    check = sweep.load_sweep(CHECK).variants
    assert [v.name for v in check] == ["v5", "v5_k0p3"]
    seeds = set()
    for variant in check:
        own = {k: v for k, v in variant.overrides.items() if k != "study.seeds"}
        theirs = {k: v for k, v in pilot[variant.name].overrides.items() if k != "study.seeds"}
        assert own == theirs, variant.name
        seeds |= set(variant.overrides["study.seeds"])
    assert len(seeds) == 24 and min(seeds) == 5     # the pilot's are 1-4
    assert 2.0687 * 0.59 / math.sqrt(24) <= 0.25 < 2.0739 * 0.59 / math.sqrt(23)
    first, last = 5, 28
    for variant in check:
        case = sweep.variant_case(CHECK.parent / "../cases/levers_cs.toml",
                                  sweep.Variant(variant.name, {**variant.overrides,
                                                               "study.seeds": [first, last]}))
        study.build(case, tmp_path / variant.name)
    reference = sweep.variant_case(CALIBRATION, sweep.Variant("ref", {"study.seeds": [first, last]}))
    study.build(reference, tmp_path / "calibration")
    for spec in reference.specimens():
        for variant in check:
            assert pour_lines(tmp_path / variant.name, spec.specimen_id) == pour_lines(
                tmp_path / "calibration", spec.specimen_id), (variant.name, spec.specimen_id)


SOFT = REPO / "sweeps" / "rate_soft.toml"


def test_the_soft_rate_check_is_the_levers_k0p03_at_four_velocities_on_the_calibration_pour(tmp_path):
    """The direct check at 1 mm/s: every variant is the levers' k x 0.03 (the same overrides,
    seeds and velocity aside) at its step ratio, its v15 that setting itself (so that its
    rows on specimens 1 to 4 are the levers' k0p03's), at 15, 5, 2.5 and 1 mm/s (the base
    case's 15 mm/s by hand), and each pours what calibration_long pours for the same seed."""
    soft = sweep.load_sweep(SOFT).variants
    levers_k0p03 = {v.name: v for v in sweep.load_sweep(SWEEP).variants}["k0p03"].overrides
    theirs = {k: v for k, v in levers_k0p03.items() if k != "study.seeds"}
    velocities = {}
    for variant in soft:
        own = {k: v for k, v in variant.overrides.items()
               if k not in ("study.seeds", "shear.velocity_m_s")}
        assert own == theirs, variant.name
        case = sweep.variant_case(SOFT.parent / "../cases/levers_cs.toml", variant)
        assert step_ratio(case) == pytest.approx(PROTOCOL_RATIO, rel=2e-4)
        assert list(case.model.study.seeds) == list(range(1, 9))
        velocities[variant.name] = case.model.shear.velocity_m_s
    assert velocities == {"v15": 0.015, "v5": 0.005, "v2p5": 0.0025, "v1": 0.001}
    assert "shear.velocity_m_s" not in sweep.load_sweep(SOFT).variants[0].overrides
    first = sweep.Variant("v1", {**soft[-1].overrides, "study.seeds": [1, 8]})
    case = sweep.variant_case(SOFT.parent / "../cases/levers_cs.toml", first)
    study.build(case, tmp_path / "soft")
    reference = sweep.variant_case(CALIBRATION, sweep.Variant("ref", {"study.seeds": [1, 8]}))
    study.build(reference, tmp_path / "calibration")
    for spec in reference.specimens():
        assert pour_lines(tmp_path / "soft", spec.specimen_id) == pour_lines(
            tmp_path / "calibration", spec.specimen_id), spec.specimen_id


CHECK_N3000 = REPO / "sweeps" / "express_check_n3000.toml"
COUNT_SERIES = REPO / "cases" / "maru2019_cs_n3000.toml"


def test_the_3000_disc_check_is_the_combination_against_the_protocol_on_fresh_count_series_pours(tmp_path):
    """The check on 3000 discs shears the 1500-disc check's two settings (the same
    stiffnesses, steps and velocity) at the count series' step ratio, on specimens the count
    series never saw (its seeds are 1 to 3), at 100 and 400 kPa; both settings pour what
    the count series pours for the same seed, so that each pair is sheared on one packed
    specimen (the combination scales the pour's stiffness back to the count series' own,
    1e8 N/m x 0.0625, by hand)."""
    check = sweep.load_sweep(CHECK_N3000)
    small = {v.name: v.overrides for v in sweep.load_sweep(CHECK).variants}
    assert [v.name for v in check.variants] == ["v5", "v5_k0p3"]
    count_series = sweep.variant_case(COUNT_SERIES, sweep.Variant("ref", {}))
    assert set(count_series.model.study.seeds) == {1, 2, 3}
    cases = {}
    for variant in check.variants:
        for key in ("shear.velocity_m_s", "contact.kn_n_per_m", "contact.ks_n_per_m", "time.dt_s"):
            assert variant.overrides.get(key) == small[variant.name].get(key), (variant.name, key)
        # a variant's overrides hold the sweep's [common] ones already
        case = sweep.variant_case(check.base, variant)
        assert step_ratio(case) == pytest.approx(PROTOCOL_RATIO, rel=2e-4)
        assert set(case.model.study.seeds) == {4, 5, 6}
        assert [s / 1e3 for s in case.model.study.normal_stresses_pa] == [100.0, 400.0]
        assert case.model.contact.kn_n_per_m * case.model.packing.stiffness_scale == \
            pytest.approx(1.0e8 * 0.0625, rel=1e-12)
        study.build(case, tmp_path / variant.name)
        cases[variant.name] = case
    reference = sweep.variant_case(COUNT_SERIES, sweep.Variant("ref", {"study.seeds": [4, 5, 6]}))
    study.build(reference, tmp_path / "count_series")
    for spec in reference.specimens():
        for name in cases:
            assert pour_lines(tmp_path / name, spec.specimen_id) == pour_lines(
                tmp_path / "count_series", spec.specimen_id), (name, spec.specimen_id)
