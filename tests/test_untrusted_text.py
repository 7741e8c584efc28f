"""Nothing from outside reaches a deck unchecked.

A case file named ``a<newline>shell touch x<newline>#.toml`` used to put ``shell touch x``
on a line of its own in every deck written from it, so LAMMPS would have run it. Now the
case's path, the study name and every string of a template context are checked for line
breaks and other control characters (shearbox.untrusted), and refused with one line.
"""

from __future__ import annotations

import dataclasses
import tomllib
import warnings
from pathlib import Path

import pytest

from shearbox.run import deck, study
from shearbox.model.case import CaseError, TimeStepWarning, load_case, parse_case
from shearbox.cli import main as cli_main
from shearbox.untrusted import control_characters, shown

INJECTED = "shell touch x"
EVIL_NAME = f"a\n{INJECTED}\n#.toml"

# a small study that is valid as it stands (only decks are written, nothing is run)
CASE_TOML = """\
[study]
name = "tiny"
sizes = [120]
normal_stresses_pa = [1e5]
laws = ["spring"]

[box]
width_m = 0.04
height_m = 0.05

[time]
dt_s = 4e-7

[packing]
dt_s = 2e-7

[shear]
velocity_m_s = 0.01
distance_m = 0.005
"""


def files_holding_the_injected_line(root: Path) -> list[Path]:
    """Every file under root with a line that is (after blanks) the injected command."""
    hits = []
    for path in root.rglob("*"):
        if path.is_file():
            lines = path.read_text(errors="replace").splitlines()
            if any(line.strip() == INJECTED for line in lines):
                hits.append(path)
    return hits


def valid_case():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(tomllib.loads(CASE_TOML), "tiny.toml")


# ------------------------------------------------------------------ the reported attack
def test_build_refuses_a_case_file_whose_name_holds_a_newline(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    monkeypatch.chdir(tmp_path)   # so that the default output folder would land here too
    bad = tmp_path / EVIL_NAME
    bad.write_text(CASE_TOML)
    out = tmp_path / "out"
    code = cli_main(["build", str(bad), "-o", str(out)])
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    # it names the value (escaped, so still one line) and where it came from
    assert repr(str(bad)) in err and "path" in err and "line feed (U+000A)" in err
    assert not out.exists()
    # no file (the case file included: the name is the injection, not the content) holds
    # the injected command as a line of its own
    assert files_holding_the_injected_line(tmp_path) == []
    assert not (tmp_path / "x").exists()
    # without -o the study would go to runs/tiny: nothing there either
    assert cli_main(["build", str(bad)]) == 2
    assert not (tmp_path / "runs").exists()


def test_a_clean_name_builds(tmp_path, monkeypatch):
    """The same file under a plain name builds (so the refusal above is the name's)."""
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    good = tmp_path / "tiny.toml"
    good.write_text(CASE_TOML)
    assert cli_main(["build", str(good), "-o", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "tests" / "n120-s1-spring-100kpa" / "in.shear").exists()


def test_load_case_refuses_any_control_character_in_the_path(tmp_path):
    for ch in ("\n", "\r", "\t", "\x1b", "\u2028"):  # a file name cannot hold NUL
        path = tmp_path / f"case{ch}x.toml"
        path.write_text(CASE_TOML)
        with pytest.raises(CaseError) as info:
            load_case(path)
        assert len(str(info.value).splitlines()) == 1
        assert f"U+{ord(ch):04X}" in str(info.value)


def test_the_deck_check_catches_what_slips_past_the_case(tmp_path, monkeypatch):
    """A Case whose source was changed after validation: render() still refuses, and
    build writes no deck holding the injected line."""
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    case = dataclasses.replace(valid_case(), source=EVIL_NAME)
    with pytest.raises(deck.DeckError) as info:
        study.build(case, tmp_path / "out")
    message = str(info.value)
    assert len(message.splitlines()) == 1
    assert "source (the case file's path)" in message and repr(EVIL_NAME) in message
    assert isinstance(info.value, CaseError)   # the CLI prints it as one line
    assert list((tmp_path / "out").rglob("in.*")) == []
    assert files_holding_the_injected_line(tmp_path) == []


# ------------------------------------------------------------------ the context check
def test_check_context_passes_clean_contexts():
    deck.check_context("t.lmp.j2", {"a": "plain text", "n": 3, "x": 1.5, "none": None,
                                    "lines": ["one line", "another"], "pairs": [("a", "2 3")],
                                    "path": Path("dir/file.data"), "nested": {"k": ["v"]}})


@pytest.mark.parametrize("value, where", [
    ("x\nshell touch y", "title"),
    (["fine", "bad\rline"], "pair_lines[1]"),
    ([("walls", "2 3\n")], "wall_groups[0][1]"),
    ({"k": "tab\there"}, "nested['k']"),
    (Path("a\nb"), "data_in"),
    ("line\u2028separator", "title"),
    ("escape \x1b[31m", "title"),
])
def test_check_context_refuses_control_characters_at_any_depth(value, where):
    key = where.split("[")[0]
    context = {"source": "cases/tiny.toml", key: value}
    with pytest.raises(deck.DeckError) as info:
        deck.check_context("shear.lmp.j2", context)
    message = str(info.value)
    assert len(message.splitlines()) == 1, message
    assert message.startswith("cases/tiny.toml: shear.lmp.j2: " + where)
    assert "U+00" in message or "U+2028" in message


def test_check_context_names_the_origin_of_outside_text():
    with pytest.raises(deck.DeckError, match=r"source \(the case file's path\)"):
        deck.check_context("pack.lmp.j2", {"source": "a\nb.toml"})
    with pytest.raises(deck.DeckError, match=r"\(the test or specimen id\)"):
        deck.check_context("pack.lmp.j2", {"source": "s.toml", "title": "id\n"})


def test_render_checks_before_writing_anything():
    case = valid_case()
    test = case.tests()[0]
    ctx = deck.shear_context(case, test)
    deck.render("shear.lmp.j2", ctx)   # the real context passes
    ctx["title"] = f"test\n{INJECTED}"
    with pytest.raises(deck.DeckError):
        deck.render("shear.lmp.j2", ctx)


def test_every_shipped_context_is_clean():
    """No string the decks are built from holds a control character (lines are lists)."""
    case = valid_case()
    deck.check_context("pack.lmp.j2", deck.pack_context(case, case.specimens()[0]))
    for test in case.tests():
        deck.check_context("compact.lmp.j2", deck.compact_context(case, test))
        deck.check_context("shear.lmp.j2", deck.shear_context(case, test))


# ------------------------------------------------------------------ the study name
@pytest.mark.parametrize("name", ["a\nb", "tab\tname", "../escape", "a/b", "a\\b", "..", ".", " "])
def test_study_name_must_be_one_printable_folder_name(name):
    raw = tomllib.loads(CASE_TOML)
    raw["study"]["name"] = name
    with pytest.raises(CaseError) as info:
        parse_case(raw, "tiny.toml")
    message = str(info.value)
    assert len(message.splitlines()) == 1 and "study.name" in message and repr(name) in message


def test_plain_study_names_pass():
    raw = tomllib.loads(CASE_TOML)
    for name in ("quick", "maru2019_cs_hertz_s23", "run-2.5+x"):
        raw["study"]["name"] = name
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            assert parse_case(raw, "tiny.toml").model.study.name == name


def test_control_characters_and_shown():
    assert control_characters("plain: ok, é, ü, 中") == []
    assert control_characters("a\nb\nc\t") == ["a line feed (U+000A)", "a tab (U+0009)"]
    assert shown("clean") == "clean"
    assert shown("a\nb") == "'a\\nb'"
