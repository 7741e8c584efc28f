"""Fixtures for the engine tests: real, tiny lmp_shearbox runs."""

from __future__ import annotations

import pytest

from shearbox.engines.lammps import LAMMPS


@pytest.fixture(scope="session")
def engine():
    """The lmp_shearbox binary; these tests skip only when none is built."""
    try:
        path = LAMMPS.executable()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))
    if not path.exists():
        pytest.skip(f"engine {path} does not exist (run `make engine`)")
    return path
