"""The one record per contact law (shearbox.physics.laws.LAWS): every law has one, it is
consistent with itself and its templates, and the case validation, the option refusals,
the engines' refusals, the time-step warning and the paper's columns all read it (checked
by changing a record and seeing them follow)."""

from __future__ import annotations

import dataclasses
import typing
import warnings
from types import MappingProxyType

import pytest

from shearbox.model import case as case_module
from shearbox.physics import laws, paper
from shearbox.engines import liggghts
from shearbox.model.case import CaseError, TimeStepWarning, parse_case
from shearbox.physics.laws import LAWS, ContactSpec, pair_commands
from shearbox.paths import templates_dir

KN, KS, MU = 1e8, 2.5e7, 0.51
HERTZ = {"hertz_working_force_n": 10.0, "hertz_reference_radius_m": 1.5e-3}


def spec(law, **kw):
    extra = HERTZ if laws.law(law).takes("hertz_working_force_n") else {}
    return ContactSpec(law, KN, KS, MU, 0.215, 0.215, 0.004, **{**extra, **kw})


def quiet(raw, source="r.toml"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, source)


def replaced(monkeypatch, name, **changes):
    """The registry with one law's record changed (for the duration of a test)."""
    table = dict(LAWS)
    table[name] = dataclasses.replace(table[name], **changes)
    monkeypatch.setattr(laws, "LAWS", MappingProxyType(table))


def test_every_law_name_of_a_case_file_has_a_record():
    assert set(typing.get_args(case_module.LawName)) == set(LAWS) == set(laws.LAW_ORDER)
    for name, record in LAWS.items():
        assert record.name == name and laws.law(name) is record
    with pytest.raises(ValueError, match="unknown contact law 'frictionless'"):
        laws.law("frictionless")


@pytest.mark.parametrize("name", list(LAWS))
def test_each_record_is_consistent_and_has_its_templates(name):
    r = LAWS[name]
    assert r.note and r.stable_dt_ratio > 0
    assert (templates_dir() / "laws" / r.template).is_file()
    assert r.gran_distance == (r.tangential is not None)
    assert not r.pair_output or r.gran_distance        # compute pair gran/distance
    assert not r.static_friction or r.history          # holding a load needs a spring
    assert r.paper_method in (*paper.METHODS, None)
    assert r.options <= set(laws.OPTION_ROLES)
    assert set(r.normal_readings) <= set(laws.NORMAL_READINGS) and "linear" in r.normal_readings
    assert (r.linear_only_because is None) == ("power15" in r.normal_readings)
    assert r.runs_on(laws.LAMMPS)
    for engine in r.engines:
        if engine != laws.LAMMPS:
            assert (templates_dir() / engine / "laws" / f"{name}.lmp.j2").is_file()
    style = next(line for line in pair_commands(spec(name)) if line.startswith("pair_style"))
    assert style.split()[1] == r.style
    if r.tangential:
        words = style.split()
        assert words[words.index("tangential") + 1] == r.tangential


def test_contact_spec_refusals_follow_the_record(monkeypatch):
    with pytest.raises(ValueError, match="xi = 1.0 has no effect under law 'spring'.*used by distance only"):
        spec("spring", xi=1.0)
    replaced(monkeypatch, "spring", options=LAWS["spring"].options | {"xi"})
    assert spec("spring", xi=1.0).xi == 1.0


def test_case_keys_without_effect_are_refused_naming_field_value_and_file():
    only_spring = {"study": {"laws": ["spring"]}}
    for key, value in (("xi", 1.0), ("mass", "reduced"), ("hertz_working_force_n", 5.0),
                       ("hertz_reference_radius_m", 0.001)):
        with pytest.raises(CaseError) as error:
            quiet({**only_spring, "contact": {key: value}}, "mine.toml")
        text = str(error.value)
        assert text.startswith("mine.toml: ") and f"contact.{key} = {value!r}" in text
        assert "no effect" in text
    with pytest.raises(CaseError, match=r"contact.cohesion_n = 0.5.*hertz_mindlin"):
        quiet({"study": {"laws": ["hertz_mindlin"]}, "packing": {"law": "hertz_mindlin"},
               "contact": {"cohesion_n": 0.5}})
    # a key one law of the study (or its packing law) uses is accepted; C = 0 always is
    assert quiet({"study": {"laws": ["spring", "distance"]}, "contact": {"xi": 1.0}}).model.contact.xi == 1.0
    assert quiet({**only_spring, "packing": {"law": "distance"}, "contact": {"mass": "reduced"}})
    assert quiet({"study": {"laws": ["hertz_mindlin"]}, "contact": {"cohesion_n": 0.0,
                                                                    "hertz_working_force_n": 5.0}})


def test_case_validation_reads_the_records(monkeypatch):
    raw = {"study": {"laws": ["spring"]}, "time": {"dt_s": 4e-7}, "packing": {"dt_s": 2e-7}}
    assert not quiet(raw).warnings                 # 0.438 < spring's 0.75
    replaced(monkeypatch, "spring", stable_dt_ratio=0.3)
    assert "spring (0.3)" in " ".join(quiet(raw).warnings)
    # smooth side walls and the power15 reading: by the record's options and readings
    replaced(monkeypatch, "spring", options=LAWS["spring"].options - {"smooth_group"},
             normal_readings=("linear",), linear_only_because="a test says so")
    with pytest.raises(CaseError, match="box.side_walls"):
        quiet({**raw, "box": {"side_walls": "smooth"}})
    with pytest.raises(CaseError, match="a test says so"):
        quiet({**raw, "contact": {"normal_reading": "power15"}})


def test_engine_refusals_read_the_records(monkeypatch):
    assert liggghts.law_refusal("spring") is None and liggghts.law_refusal("hertz_mindlin") is None
    assert "gran/distance" in liggghts.law_refusal("distance")
    assert "LAMMPS pair granular" in liggghts.law_refusal("spring_builtin")
    assert set(laws.laws_on("liggghts")) == {"spring", "hertz_mindlin"}
    with pytest.raises(CaseError, match="not available on engine 'liggghts'"):
        quiet({"engine": {"name": "liggghts"}, "study": {"laws": ["distance"]}})
    engines = dict(LAWS["distance"].engines, liggghts="a test engine entry")
    replaced(monkeypatch, "distance", engines=engines)
    assert liggghts.law_refusal("distance") is None


def test_paper_columns_read_the_records(monkeypatch):
    assert paper.method_of("spring_literal") == "spring" and paper.method_of("hertz_mindlin") is None
    assert paper.paper_tau_peak("distance", 1500, 100) == 47.0
    replaced(monkeypatch, "hertz_mindlin", paper_method="spring")
    assert paper.paper_tau_peak("hertz_mindlin", 1500, 100) == 46.2


def test_a_resolved_case_loads_again_whatever_its_laws():
    """case.json (Case.to_dict) writes every contact key, defaults included: rebuilding a
    run folder's case from it refuses nothing the case file did not set."""
    from shearbox.model.case import case_from_dict
    for names in (["spring"], ["hertz_mindlin"], ["spring_builtin", "spring_literal"]):
        case = quiet({"study": {"laws": names}, "packing": {"law": names[0]}})
        again = case_from_dict(case.to_dict())
        assert again.digest() == case.digest()
