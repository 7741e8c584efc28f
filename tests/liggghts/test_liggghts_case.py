"""The [engine] table and the LIGGGHTS decks (no binary needed): the default engine
leaves every LAMMPS study as it was, LIGGGHTS refuses the custom style's laws in one line,
and its decks are written in LIGGGHTS's syntax from its own templates."""

from __future__ import annotations

import warnings

import pytest

from shearbox import engines
from shearbox.physics import laws
from shearbox.run import deck
from shearbox.engines import liggghts
from shearbox.model.case import CaseError, TimeStepWarning, parse_case

SMALL = {"study": {"sizes": [300], "normal_stresses_pa": [1e5], "laws": ["spring"]},
         "box": {"width_m": 0.06, "height_m": 0.06}, "time": {"dt_s": 4e-7},
         "packing": {"dt_s": 2e-7}}


def case_of(**tables):
    raw = {**SMALL, **tables}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, "case.toml")


def test_default_engine_leaves_lammps_studies_unchanged():
    plain, named = case_of(), case_of(engine={"name": "lammps"})
    assert plain.model.engine.name == "lammps"
    assert "engine" not in plain.to_dict()
    assert plain.digest() == named.digest()
    lig = case_of(engine={"name": "liggghts"})
    assert lig.to_dict()["engine"] == {"name": "liggghts"}
    assert lig.digest() != plain.digest()


def test_unknown_engine_is_refused():
    with pytest.raises(CaseError, match="engine.name"):
        case_of(engine={"name": "yade"})


@pytest.mark.parametrize("law", ["distance", "spring_literal", "spring_builtin"])
def test_custom_laws_refused_on_liggghts(law):
    study = {**SMALL["study"], "laws": ["spring", law]}
    with pytest.raises(CaseError) as info:
        case_of(engine={"name": "liggghts"}, study=study)
    text = str(info.value)
    assert "\n" not in text and law in text and "liggghts" in text
    assert "hooke/stiffness tangential history" in text and "hertz" in text


def test_power15_refused_on_liggghts():
    with pytest.raises(CaseError, match="power15.*liggghts"):
        case_of(engine={"name": "liggghts"}, contact={"normal_reading": "power15"})


@pytest.mark.parametrize("tables", [{"contact": {"cohesion_n": 1.0}},
                                    {"output": {"visual_tests": ["*"]}}])
def test_gran_distance_options_refused_on_liggghts(tables):
    with pytest.raises(CaseError, match="liggghts"):
        case_of(engine={"name": "liggghts"}, **tables)


def test_liggghts_decks(tmp_path):
    case = case_of(engine={"name": "liggghts"},
                   study={**SMALL["study"], "laws": ["spring", "hertz_mindlin"]})
    (spec,) = case.specimens()
    deck.write_pack_deck(case, spec, tmp_path / "pack")
    text = (tmp_path / "pack" / "in.pack").read_text()
    assert "atom_style      granular" in text
    assert not [line for line in text.splitlines() if line.split()[:1] == ["fix"]
                and line.split()[2:3] == ["halt"]], "LIGGGHTS has no fix halt"
    assert "density/disc" not in text and "gran/distance" not in text
    assert "shearbox: criterion settled met" in text and liggghts.END_MARKER in text
    for test in case.tests():
        folder = tmp_path / test.test_id
        deck.write_test_decks(case, test, folder)
        shear = (folder / "in.shear").read_text()
        assert "comm_modify" not in shear and "communicate     single vel yes" in shear
        assert "read_restart    ${restart_in}" in shear and "write_restart   ${restart_out}" in shear
        if test.law == "hertz_mindlin":
            hm = laws.hertz_material(deck.test_contact_spec(case, test))
            assert "pair_style      gran model hertz tangential history" in shear
            assert f"youngsModulus peratomtype {hm['E']!r}" in shear
        else:
            assert "pair_style      gran model hooke/stiffness tangential history" in shear


def test_restitution_matches_the_lammps_tsuji_input():
    # the e LAMMPS's hertz_mindlin hands damping tsuji for h = 0.215
    assert liggghts.restitution(0.215) == pytest.approx(laws.tsuji_input_for_alpha(0.43))
    with pytest.raises(ValueError, match="restitution"):
        liggghts.restitution(1.0)


def test_runner_reads_liggghts_markers():
    from shearbox.run import runner

    done = f"run 1000\n{liggghts.END_MARKER}\n"
    assert runner.diagnose(done, 0, liggghts.END_MARKER) is None
    assert "stopped before the end" in runner.diagnose("run 1000\n", 0, liggghts.END_MARKER)
    assert runner.diagnose(done, 0) is not None          # LAMMPS's marker is another
    # a failed LIGGGHTS run is said to be LIGGGHTS's, as engine_arguments passes its title
    title = engines.get(liggghts.NAME).title
    assert runner.diagnose("ERROR: Illegal fix command\n", 1, liggghts.END_MARKER, title) \
        == "LIGGGHTS error: ERROR: Illegal fix command"
    assert runner.diagnose("run 1000\n", 0, liggghts.END_MARKER, title).startswith(
        "LIGGGHTS stopped before the end")
    halted = "print 'shearbox: criterion settled met on step $(step)'\n" \
             "shearbox: criterion settled met on step 673000\n"
    assert runner._HALT_PRINTED.search(halted).group(2) == "673000"
