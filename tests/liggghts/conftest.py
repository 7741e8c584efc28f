"""Fixtures of the LIGGGHTS engine tests: Debian's ``liggghts`` binary, which
the set-up installs (Makefile DEBIAN_PACKAGES); skipped with the reason where it is absent."""

from __future__ import annotations

import pytest

from shearbox.engines import liggghts


@pytest.fixture(scope="session")
def liggghts_exe():
    try:
        path = liggghts.LIGGGHTS.executable()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))
    if not path.exists():
        pytest.skip(f"LIGGGHTS {path} does not exist (apt-get install liggghts)")
    return path
