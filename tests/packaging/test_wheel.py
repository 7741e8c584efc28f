"""The installed package must carry its Jinja templates (they live at the repository's
top level, templates/, and are placed inside the wheel by pyproject.toml)."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_wheel_ships_every_template(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(REPO)],
        capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    (wheel,) = tmp_path.glob("shearbox-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    templates = sorted(p.name for p in (REPO / "templates").glob("*.j2"))
    assert templates, "no templates in the repository"
    for name in templates:
        assert f"shearbox/templates/{name}" in names


def test_templates_found_from_the_package():
    from shearbox.paths import templates_dir

    assert (templates_dir() / "base.lmp.j2").is_file()
