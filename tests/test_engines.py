"""The engines' registry and interface (shearbox.engines): every engine answers the whole
interface, the case schema lists exactly the registered names, the law entries name
registered engines, and a missing binary is refused in one line naming its engine."""

from __future__ import annotations

import typing

import pytest

from shearbox import engines
from shearbox.model.case import EngineTable
from shearbox.engines.base import Engine
from shearbox.errors import MissingFileError
from shearbox.physics.laws import LAWS
from shearbox.paths import templates_dir

#: what every engine sets (template_dir too, "" for templates/ itself)
ATTRIBUTES = ("name", "title", "executable_name", "env_var", "fix", "end_marker")
STAGE_TEMPLATES = ("pack.lmp.j2", "compact.lmp.j2", "shear.lmp.j2")


@pytest.fixture(params=engines.names())
def engine(request) -> Engine:
    return engines.get(request.param)


def test_the_schema_lists_the_registered_engines_and_their_default():
    field = EngineTable.model_fields["name"]
    assert typing.get_args(field.annotation) == engines.names()
    assert field.default == engines.default().name == engines.names()[0]


def test_an_unknown_name_is_refused_naming_the_engines():
    with pytest.raises(engines.UnknownEngineError, match="lammps"):
        engines.get("yade")


def test_every_engine_answers_the_interface(engine):
    assert isinstance(engine, Engine) and engines.get(engine.name) is engine
    for attribute in ATTRIBUTES:
        assert isinstance(getattr(engine, attribute), str) and getattr(engine, attribute), attribute
    assert isinstance(engine.template_dir, str) and engine.atom_steps_per_core_s > 0
    assert engine.env_var in engine.fix
    for template in STAGE_TEMPLATES:
        assert (templates_dir() / engine.template(template)).is_file(), template


def test_the_law_entries_name_registered_engines(engine):
    for law in LAWS.values():
        assert set(law.engines) <= set(engines.names()), law.name
        assert set(law.stable_dt_ratio_on) <= set(law.engines), law.name
    assert any(law.runs_on(engine.name) for law in LAWS.values())
    assert all(law.runs_on(engines.default().name) for law in LAWS.values())


def test_a_missing_binary_is_one_line_naming_its_engine(engine, tmp_path, monkeypatch):
    missing = tmp_path / "gone"
    monkeypatch.setenv(engine.env_var, str(missing))
    with pytest.raises(MissingFileError) as info:
        engine.checked_executable()
    text = str(info.value)
    assert len(text.splitlines()) == 1
    assert text.startswith(f"{engine.title} engine ({engine.executable_name}) not found: {missing}")
    assert f"${engine.env_var}" in text
    others = [e for e in map(engines.get, engines.names()) if e is not engine]
    assert not any(f"${other.env_var}" in text for other in others)


def test_liggghts_not_on_path_is_named_with_its_variable(tmp_path, monkeypatch):
    monkeypatch.delenv("SHEARBOX_LIGGGHTS", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(MissingFileError) as info:
        engines.get("liggghts").checked_executable()
    text = str(info.value)
    assert text.startswith("LIGGGHTS engine (liggghts) not found on PATH")
    assert "$SHEARBOX_LIGGGHTS" in text and "LAMMPS" not in text


def test_the_manifest_records_the_binary_given_to_lammps(monkeypatch):
    lammps = engines.default()
    monkeypatch.delenv(lammps.env_var, raising=False)
    assert lammps.manifest_name() == lammps.executable_name
    monkeypatch.setenv(lammps.env_var, "/opt/lmp")
    assert lammps.manifest_name() == "/opt/lmp"
    assert engines.get("liggghts").manifest_name() == "liggghts"
