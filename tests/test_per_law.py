"""A law's own settings ([per_law.<law>]): one study of every law, each at its own time
step, writes for each law's tests what that law's own case file writes, and refuses what a
law cannot set for itself with one line naming the field."""

from __future__ import annotations

import json
import tomllib
import warnings

import pytest

from shearbox import paths
from shearbox.model import cost
from shearbox.model.case import (CaseError, TimeStepWarning, case_from_dict, load_case,
                                 parse_case)
from shearbox.run import study

CASES = paths.REPO_DIR / "cases"


def _raw(name: str) -> dict:
    return tomllib.loads((CASES / name).read_text())


def _all_laws(**per_law) -> dict:
    """maru2019_cs with Hertz/Mindlin added at its own step (the step of
    maru2019_cs_hertz.toml), one specimen: the paper's three laws in one study."""
    raw = _raw("maru2019_cs.toml")
    raw["study"]["laws"] = ["spring", "distance", "hertz_mindlin"]
    raw["study"]["seeds"] = [1]
    raw["per_law"] = per_law or {"hertz_mindlin": {"time.dt_s": 2.0e-7}}
    return raw


def _quiet(raw, source="all.toml"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, source)


def _deck_lines(path):
    # comments name the case file and the study: the commands are what runs
    return [line for line in path.read_text().splitlines() if not line.lstrip().startswith("#")]


def _test_files(folder, test_id):
    test = folder / "tests" / test_id
    record = json.loads((test / "test.json").read_text())
    return _deck_lines(test / "in.compact"), _deck_lines(test / "in.shear"), record


@pytest.mark.parametrize("law, own_case", [("hertz_mindlin", "maru2019_cs_hertz.toml"),
                                           ("spring", "maru2019_cs.toml"),
                                           ("distance", "maru2019_cs.toml")])
def test_each_law_writes_what_its_own_case_file_writes(law, own_case, tmp_path):
    together = study.build(_quiet(_all_laws()), tmp_path / "together")
    own_raw = _raw(own_case)
    own_raw["study"]["seeds"] = [1]
    alone = study.build(_quiet(own_raw, str(CASES / own_case)), tmp_path / "alone")
    for sigma in (100, 400):
        test_id = f"n1500-s1-{law}-{sigma}kpa"
        compact, shear, record = _test_files(together, test_id)
        compact_alone, shear_alone, record_alone = _test_files(alone, test_id)
        assert compact == compact_alone and shear == shear_alone
        assert record == record_alone
    # the pour is the study's, one for every law
    pour = _deck_lines(together / "specimens" / "n1500-s1" / "in.pack")
    assert pour == _deck_lines(alone / "specimens" / "n1500-s1" / "in.pack")


def test_hertz_mindlin_at_its_own_step_is_no_time_step_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parse_case(_all_laws(), "all.toml")
    assert not [w for w in caught if issubclass(w.category, TimeStepWarning)]
    # at the spring law's step it is beyond its map, and said so
    raw = _all_laws()
    del raw["per_law"]
    with pytest.warns(TimeStepWarning, match="hertz_mindlin"):
        parse_case(raw, "all.toml")
    # its own step too large: the warning names its own key
    with pytest.warns(TimeStepWarning, match=r"per_law\.hertz_mindlin\.time\.dt_s"):
        parse_case(_all_laws(hertz_mindlin={"time": {"dt_s": 4.0e-7}}), "all.toml")


def test_the_resolved_case_keeps_each_laws_keys_and_a_case_without_them_its_digest(tmp_path):
    case = _quiet(_all_laws(hertz_mindlin={"time.dt_s": "0.2 us"}))
    data = case.to_dict()
    assert data["per_law"] == {"hertz_mindlin": {"time.dt_s": 2.0e-7}}
    again = case_from_dict(json.loads(json.dumps(data)))
    assert again.digest() == case.digest()
    assert again.for_law("hertz_mindlin").model.time.dt_s == 2.0e-7
    assert again.for_law("spring").model.time.dt_s == 4.0e-7
    # no [per_law]: the resolved case has no such key, so every earlier digest stands
    plain = load_case(CASES / "maru2019_cs.toml")
    assert "per_law" not in plain.to_dict() and plain.for_law("spring") is plain


def test_the_cost_counts_each_law_at_its_own_step():
    together = _quiet(_all_laws())
    two = _raw("maru2019_cs.toml")
    two["study"]["seeds"] = [1]
    hertz = _raw("maru2019_cs_hertz.toml")
    expected = (cost.study_atom_steps(_quiet(two)) + cost.study_atom_steps(_quiet(hertz)))
    assert cost.study_atom_steps(together) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("per_law, field, reason", [
    ({"hertz_mindlin": {"packing.dt_s": 1e-7}}, "per_law.hertz_mindlin.packing.dt_s",
     "the specimen, the loads and the compaction are the study's"),
    ({"hertz_mindlin": {"study.seeds": [2]}}, "per_law.hertz_mindlin.study.seeds", "for itself"),
    ({"hertz": {"time.dt_s": 2e-7}}, "per_law.hertz", "names no law of the study"),
    ({"hertz_mindlin": {"time.dt_s": -2e-7}}, "per_law.hertz_mindlin.time.dt_s", ""),
    ({"hertz_mindlin": {"time.dt_s": 2e-5}}, "per_law.hertz_mindlin.time.dt_s", "hard limit"),
    ({"hertz_mindlin": {"shear.velocity_m_s": "5 kg"}}, "per_law.hertz_mindlin.shear.velocity_m_s", ""),
    ({"hertz_mindlin": {}}, "per_law.hertz_mindlin", "keys this law sets"),
    ({"hertz_mindlin": {"contact.xi": 3.0}}, "per_law.hertz_mindlin.contact.xi",
     "has no effect under hertz_mindlin"),
])
def test_what_a_law_cannot_set_for_itself_is_refused_naming_the_field(per_law, field, reason):
    with pytest.raises(CaseError) as info:
        _quiet(_all_laws(**per_law), "bad.toml")
    message = str(info.value)
    assert message.startswith("bad.toml: ") and "\n" not in message
    assert field in message and reason in message, message
