"""Which code wrote a run folder: shearbox's version and the git revision of its checkout.

The version is the package's (pyproject.toml), bumped whenever a law's or a deck's numbers
change, so that two folders of one version ran the same computation. The git revision says
more where shearbox runs from a checkout (an editable install): the exact commit, and
whether the tree had uncommitted changes."""

from __future__ import annotations

import functools
import subprocess
from importlib import metadata
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def version() -> str:
    """The installed package's version (a source tree that is not installed: its
    pyproject.toml's)."""
    try:
        return metadata.version("shearbox")
    except metadata.PackageNotFoundError:
        import tomllib

        pyproject = PACKAGE_DIR.parent / "pyproject.toml"
        return str(tomllib.loads(pyproject.read_text())["project"]["version"])


@functools.lru_cache(maxsize=1)
def git_revision() -> tuple[str | None, bool | None]:
    """(commit, whether the tracked files differ from it) of the checkout shearbox is
    imported from; (None, None) where it is not one (a wheel) or git is missing."""
    repo = PACKAGE_DIR.parent
    if not (repo / ".git").exists():
        return None, None
    try:
        commit = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        changes = subprocess.run(["git", "-C", str(repo), "status", "--porcelain",
                                  "--untracked-files=no"], capture_output=True, text=True,
                                 timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None, None
    return commit or None, bool(changes)
