"""Where shearbox finds its own files (the Jinja templates and the engine binary), and how
it replaces a file so that no reader ever sees half of one."""

from __future__ import annotations

import os
import shutil
import threading
from pathlib import Path

from shearbox.errors import MissingFileError

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent


def templates_dir() -> Path:
    """The decks' templates: inside the package when installed from a wheel, else the
    repository's top-level templates/ (an editable install)."""
    for candidate in (PACKAGE_DIR / "templates", REPO_DIR / "templates"):
        if candidate.is_dir():
            return candidate
    raise MissingFileError("shearbox templates not found next to the package or in the repository")


ENGINE_ENV = "SHEARBOX_LMP"
ENGINE_NAME = "lmp_shearbox"


def find_executable(env_var: str, name: str) -> Path | None:
    """$env_var if set, else ``name`` on PATH, else None."""
    override = os.environ.get(env_var)
    if override:
        return Path(override)
    found = shutil.which(name)
    return Path(found) if found else None


def engine_path() -> Path:
    """The LAMMPS executable with shearbox's pair styles: $SHEARBOX_LMP, else
    lmp_shearbox on PATH, else the repository's build folder."""
    found = find_executable(ENGINE_ENV, ENGINE_NAME)
    if found is not None:
        return found
    built = REPO_DIR / "build" / "custom_pair" / ENGINE_NAME
    if built.exists():
        return built
    raise MissingFileError(
        f"{ENGINE_NAME} not found: run `make setup` (or set ${ENGINE_ENV} to the binary)"
    )


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file renamed over it. The temporary
    name carries the process and thread, because several ``shearbox run`` processes may
    share one run folder (``--tests``) and write its case.json and study.json at once."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}-{threading.get_ident()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
