"""Sweep files (shearbox.studies.sweep.load_sweep, `shearbox sweep`): the format, its errors, and
the shipped sweep files."""

import textwrap
import warnings
from pathlib import Path

import pytest

from shearbox import cli
from shearbox.studies import sweep

ROOT = Path(__file__).resolve().parents[2]
QUICK = ROOT / "cases" / "quick.toml"


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).replace("QUICK", str(QUICK)))
    return path


def test_variants_with_common_overrides_in_both_key_spellings(tmp_path):
    path = _write(tmp_path, """
        [sweep]
        base = "QUICK"
        description = "two velocities"

        [common]
        study.laws = ["spring"]          # bare dotted key: a nested table
        "time.dt_s" = 5e-7               # quoted: one key holding a dot

        [variants.v5]
        note = "5 mm/s"
        shear.velocity_m_s = 0.005

        [variants."v2.5"]
        "shear.velocity_m_s" = 0.0025
        "time.dt_s" = 4e-7               # a variant's own key wins over [common]
    """)
    found = sweep.load_sweep(path)
    assert found.base == QUICK and found.description == "two velocities" and found.share_packing
    assert found.common == {"study.laws": ["spring"], "time.dt_s": 5e-7}
    v5, v25 = found.variants
    assert (v5.name, v5.note) == ("v5", "5 mm/s")
    assert v5.overrides == {"study.laws": ["spring"], "time.dt_s": 5e-7,
                            "shear.velocity_m_s": 0.005}
    assert v25.name == "v2.5" and v25.overrides["time.dt_s"] == 4e-7
    case = sweep.variant_case(found.base, v25)
    assert case.model.shear.velocity_m_s == 0.0025 and case.model.study.laws == ["spring"]


def test_the_base_is_found_relative_to_the_sweep_file(tmp_path):
    folder = tmp_path / "sweeps"
    folder.mkdir()
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "q.toml").write_text(QUICK.read_text())
    path = _write(folder, """
        [sweep]
        base = "../cases/q.toml"
        [variants.a]
    """)
    assert sweep.load_sweep(path).base == (tmp_path / "cases" / "q.toml").resolve()


@pytest.mark.parametrize("text, field, words", [
    ("[variants.a]\n", "sweep", "missing"),
    ('[sweep]\nbase = "QUICK"\n', "variants", "missing"),
    ('[sweep]\nbase = "QUICK"\n[variants]\n', "variants", "no variant"),
    ('[sweep]\nbase = "nowhere.toml"\n[variants.a]\n', "sweep.base", "no such case file"),
    ('[sweep]\nbase = 3\n[variants.a]\n', "sweep.base", "must name the base case file"),
    ('[sweep]\nbase = "QUICK"\nshare = true\n[variants.a]\n', "sweep.share", "unknown key"),
    ('[sweep]\nbase = "QUICK"\nshare_packing = "yes"\n[variants.a]\n',
     "sweep.share_packing", "true or false"),
    ('[sweep]\nbase = "QUICK"\n[variant.a]\n', "variant", "unknown table"),
    ('[sweep]\nbase = "QUICK"\n[variants.a]\nnote = 3\n', "variants.a.note", "must be a string"),
    ('[sweep]\nbase = "QUICK"\n[variants._a]\n', "variants._a", "not start with '_'"),
    ('[sweep]\nbase = "QUICK"\n[variants."a b"]\n', "variants.a b", "no '/'"),
    ('[sweep]\nbase = "QUICK"\n[variants.a]\nshaer.velocity_m_s = 1e-3\n',
     "variants.a.shaer.velocity_m_s", "not a key of a case table"),
    ('[sweep]\nbase = "QUICK"\n[variants.v0.5]\n"shear.velocity_m_s" = 1e-3\n',
     "variants.v0.5.shear.velocity_m_s", 'must be quoted, [variants."v0.5"]'),
])
def test_errors_name_the_file_the_field_and_the_value(tmp_path, text, field, words):
    path = _write(tmp_path, text)
    with pytest.raises(sweep.SweepError) as caught:
        sweep.load_sweep(path)
    message = str(caught.value)
    assert message.startswith(str(path)) and caught.value.field == field
    assert f"{field} = " in message and words in message


def test_a_variant_whose_case_is_refused_is_named_with_its_field_and_value(tmp_path):
    path = _write(tmp_path, """
        [sweep]
        base = "QUICK"
        [variants.ok]
        [variants.bad]
        shear.velocity_mm_s = 5
    """)
    with pytest.raises(sweep.SweepError) as caught:
        sweep.load_sweep(path)
    message = str(caught.value)
    assert f"{path} [variants.bad]" in message
    assert "shear.velocity_mm_s = 5: unknown key" in message
    # a value of the wrong type is refused as in a case file, with the value
    path = _write(tmp_path, '[sweep]\nbase = "QUICK"\n[variants.a]\n"time.dt_s" = -1.0\n')
    with pytest.raises(sweep.SweepError, match=r"\[variants.a\].*time.dt_s = -1.0"):
        sweep.load_sweep(path)


def test_not_toml_and_no_file(tmp_path):
    path = _write(tmp_path, "[sweep\n")
    with pytest.raises(sweep.SweepError, match="not valid TOML"):
        sweep.load_sweep(path)
    with pytest.raises(sweep.SweepError, match="no such file"):
        sweep.load_sweep(tmp_path / "none.toml")


def test_a_sweep_file_name_with_a_line_break_is_refused(tmp_path):
    path = tmp_path / "a\nshell touch x\n#.toml"
    path.write_text(f'[sweep]\nbase = "{QUICK}"\n[variants.a]\n')
    with pytest.raises(sweep.SweepError, match="rename the file"):
        sweep.load_sweep(path)


@pytest.mark.parametrize("path", sorted((ROOT / "sweeps").glob("*.toml")), ids=lambda p: p.stem)
def test_the_shipped_sweep_files_load_and_every_variant_is_a_valid_case(path):
    found = sweep.load_sweep(path)
    assert found.base.is_file() and found.base.parent == (ROOT / "cases").resolve()
    assert found.variants
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for variant in found.variants:
            sweep.variant_case(found.base, variant)


def test_the_sweep_command_checks_and_lists(tmp_path, capsys):
    path = _write(tmp_path, """
        [sweep]
        base = "QUICK"
        [variants.v5]
        note = "5 mm/s"
        shear.velocity_m_s = 0.005
    """)
    assert cli.main(["sweep", str(path), "--check"]) == 0
    out = capsys.readouterr().out
    assert "1 variant(s)" in out and "v5: shear.velocity_m_s = 0.005  # 5 mm/s" in out
    assert cli.main(["sweep", str(path), "--only", "v6", "--check"]) == 2
    assert "--only = ['v6']: no such variant" in capsys.readouterr().err


def test_the_sweep_command_tabulates_what_is_on_disk(tmp_path, capsys):
    path = _write(tmp_path, '[sweep]\nbase = "QUICK"\n[variants.v5]\n')
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "-o", str(out), "--report"]) == 0
    assert (out / "sweep.csv").exists() and "0 row(s)" in capsys.readouterr().out


def test_a_variant_narrowing_the_laws_leaves_out_the_base_keys_only_the_others_used(tmp_path):
    base = tmp_path / "base.toml"
    base.write_text(QUICK.read_text().replace("[contact]", "[contact]\nxi = 1.5", 1)
                    if "[contact]" in QUICK.read_text()
                    else QUICK.read_text() + "\n[contact]\nxi = 1.5\n")
    path = _write(tmp_path, f"""
        [sweep]
        base = "{base}"
        [variants.spring_only]
        study.laws = ["spring"]
    """)
    (variant,) = sweep.load_sweep(path).variants
    case = sweep.variant_case(base, variant)        # xi (the distance law's) left out
    assert case.model.study.laws == ["spring"] and "xi" not in case.model.contact.model_fields_set
    own = _write(tmp_path, f"""
        [sweep]
        base = "{base}"
        [variants.spring_xi]
        study.laws = ["spring"]
        contact.xi = 1.0
    """, name="own.toml")
    with pytest.raises(sweep.SweepError, match="contact.xi"):   # set by the variant: refused
        sweep.load_sweep(own)


@pytest.mark.parametrize("path", sorted((ROOT / "sweeps").glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_sweep_file_and_its_variants_load(path):
    """What `shearbox sweep FILE --check` does for a user: the file and every variant's
    case are valid (a variant that the case checks refuse would fail only when its turn
    comes, hours into a sweep)."""
    import warnings as _warnings

    from shearbox.model.case import TimeStepWarning

    found = sweep.load_sweep(path)
    assert found.variants
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", TimeStepWarning)
        for variant in found.variants:
            case = sweep.variant_case(found.base, variant)
            assert case.tests(), variant.name
