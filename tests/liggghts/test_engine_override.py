"""`--engine` on the command line: a case file runs on the other engine without editing it,
into a folder of its own; a run folder keeps the engine it was built for."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from shearbox.run import study
from shearbox.model.case import CaseError, load_case

CASE_TEXT = """
[study]
name = "small"
sizes = [300]
normal_stresses_pa = [100000.0]
laws = ["spring"]
[box]
width_m = 0.06
height_m = 0.06
[time]
dt_s = 4e-7
[packing]
dt_s = 2e-7
"""


@pytest.fixture
def case_file(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(CASE_TEXT)
    return path


def test_override_replaces_the_engine_table(case_file):
    assert load_case(case_file).model.engine.name == "lammps"
    assert load_case(case_file, engine="liggghts").model.engine.name == "liggghts"
    assert load_case(case_file, engine="lammps").digest() == load_case(case_file).digest()


def test_override_is_checked_like_the_file(tmp_path):
    path = tmp_path / "mixed.toml"
    path.write_text(CASE_TEXT.replace('laws = ["spring"]', 'laws = ["spring", "distance"]'))
    with pytest.raises(CaseError) as info:
        load_case(path, engine="liggghts")
    assert "distance" in str(info.value) and "liggghts" in str(info.value)


def test_default_folder_names_the_other_engine(case_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    case, out = study.resolve(case_file, None, engine="liggghts")
    assert out == Path("runs") / "small-liggghts"
    assert json.loads((out / "case.json").read_text())["engine"] == {"name": "liggghts"}
    _, same = study.resolve(case_file, None, engine="lammps")
    assert same == Path("runs") / "small"


def test_run_folder_keeps_its_engine(case_file, tmp_path):
    out = tmp_path / "run"
    study.resolve(case_file, out)
    with pytest.raises(study.StudyError, match="built for lammps"):
        study.resolve(out, None, engine="liggghts")


def test_build_command_takes_the_option(case_file, tmp_path):
    out = tmp_path / "built"
    done = subprocess.run([sys.executable, "-m", "shearbox.cli", "build", str(case_file),
                           "-o", str(out), "--engine", "liggghts"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (out / "specimens" / "n300-s1" / "in.pack").exists()
    resolved = json.loads((out / "case.json").read_text())
    assert resolved["engine"]["name"] == "liggghts"
    assert tomllib.loads(case_file.read_text()).get("engine") is None   # the file is untouched
