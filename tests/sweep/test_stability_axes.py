"""The stability map along the stiffness and damping axes (shearbox.studies.pages.
stability_axes) runs what its docstring says: each law at its study step ratio (by hand),
the stiffness axis at a fixed ratio, and every variant on the one shared pour."""

import math

import pandas as pd
import pytest

from shearbox.run import study
from shearbox.studies import sweep
from shearbox.studies.pages import stability_axes, stability_map

#: the map's smallest disc by hand: 2 mm, 1 cm thick, 2650 kg/m^3
M_MIN = 2650.0 * math.pi * 0.002 ** 2 / 4 * 0.01
RATIO_OF_LAW = {"spring": 0.438, "hertz_mindlin": 0.219, "distance": 0.438}


@pytest.mark.parametrize("variant", stability_axes.variants(), ids=lambda v: v.name)
def test_each_run_keeps_its_law_step_ratio_and_the_shared_pour(variant, tmp_path):
    case = sweep.variant_case(stability_map.BASE, variant)
    c = case.model.contact
    ratio = case.model.time.dt_s / math.sqrt(M_MIN / c.kn_n_per_m)
    assert ratio == pytest.approx(RATIO_OF_LAW[case.model.study.laws[0]], rel=2e-3)
    # the pour sees k_n x packing.stiffness_scale: the study's 1e8 N/m on every variant
    assert c.kn_n_per_m * case.model.packing.stiffness_scale == pytest.approx(1.0e8)


def test_softened_and_study_variants_pour_the_same_specimen(tmp_path):
    chosen = {v.name: v for v in stability_axes.variants()}
    texts = {}
    for name in ("spring_k1", "spring_k0p003", "hertz_mindlin_h2", "distance_xi2_neighbor_k0p1"):
        case = sweep.variant_case(stability_map.BASE, chosen[name])
        study.build(case, tmp_path / name)
        spec = case.specimens()[0]
        text = (tmp_path / name / "specimens" / spec.specimen_id / "in.pack").read_text()
        texts[name] = [l for l in text.splitlines() if not l.lstrip().startswith("#")]
    first = texts.pop("spring_k1")
    for name, lines in texts.items():
        assert lines == first, name


def test_the_study_setting_stands_on_both_axes():
    table = pd.DataFrame({"variant": ["spring_k1", "spring_h2"], "stable": [True, False],
                          "complete": [True, False], "warnings": ["", "lost atoms"],
                          "law": ["spring", "spring"], "dt_ratio": [0.438, 0.438],
                          "dt_s": [4e-7, 4e-7], "chatter_share": [0.0, math.nan],
                          "max_overlap_share": [0.001, math.nan], "energy_ratio": [2.0, math.nan]})
    m = stability_axes.axes_table(table)
    assert list(zip(m["axis"], m["value"], m["stable"])) == [
        ("damping", 0.215, True), ("damping", 2.0, False), ("stiffness", 1.0, True)]


def test_a_run_without_a_verdict_is_no_point_of_the_map():
    # spring_h0p5 is queued (the sweep's table gives it no verdict): it is left off the
    # map rather than drawn stable
    table = pd.DataFrame({"variant": ["spring_k1", "spring_h0p5"], "stable": [True, None],
                          "complete": [True, False],
                          "warnings": ["", "n300-s1-spring-200kpa: status shear=pending"],
                          "law": ["spring", "spring"], "dt_ratio": [0.438, 0.438],
                          "dt_s": [4e-7, 4e-7], "chatter_share": [0.0, math.nan],
                          "max_overlap_share": [0.001, math.nan], "energy_ratio": [2.0, math.nan]})
    m = stability_axes.axes_table(table)
    assert list(zip(m["axis"], m["value"], m["stable"])) == [
        ("damping", 0.215, True), ("stiffness", 1.0, True)]
