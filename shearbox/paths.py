"""Where shearbox finds its own files (the Jinja templates; an engine's binary, with the
lookup and the check each engine of shearbox.engines uses), and how it replaces a file so
that no reader ever sees half of one."""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
from pathlib import Path

from shearbox.errors import MissingFileError, OutputError, TextFileError, os_error_line
from shearbox.untrusted import shown

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent


def templates_dir() -> Path:
    """The decks' templates: inside the package when installed from a wheel, else the
    repository's top-level templates/ (an editable install)."""
    for candidate in (PACKAGE_DIR / "templates", REPO_DIR / "templates"):
        if candidate.is_dir():
            return candidate
    raise MissingFileError("shearbox templates not found next to the package or in the repository")


def find_executable(env_var: str, name: str) -> Path | None:
    """$env_var if set, else ``name`` on PATH, else None."""
    override = os.environ.get(env_var)
    if override:
        return Path(override)
    found = shutil.which(name)
    return Path(found) if found else None


def read_text(path: Path, what: str = "file") -> str:
    """The text of a UTF-8 file; a byte that is not UTF-8 (a Latin-1 "é" in a comment, a
    damaged file) is a TextFileError naming the file, the byte and its line and column.
    Other failures (missing, a folder, no permission) are left to the caller as OSError."""
    data = Path(path).read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        column = error.start - (data.rfind(b"\n", 0, error.start) + 1) + 1
        raise TextFileError(f"{shown(str(path))}: not UTF-8 text: byte 0x{data[error.start]:02x} "
                            f"on line {line}, column {column} (save the {what} as UTF-8)") from None


def check_executable(path: Path, what: str, fix: str) -> Path:
    """``path`` if it is a file this process may execute; else MissingFileError in one
    line naming ``what`` and the path, why it cannot be run and the ``fix``. A folder or a
    file without the execute bit is said to be one, not left to fail as a killed run."""
    path = Path(path)
    if not path.exists():
        raise MissingFileError(f"{what} not found: {path} ({fix})")
    if path.is_dir():
        raise MissingFileError(f"{what} {path} is a folder, not an executable ({fix})")
    if not os.access(path, os.X_OK) or not path.stat().st_mode & 0o111:
        raise MissingFileError(f"{what} {path} is not an executable file (no execute "
                               f"permission; {fix})")
    try:
        with path.open("rb") as handle:
            head = handle.read(4)
    except OSError as error:
        raise MissingFileError(f"{what} {path} cannot be read: {error.strerror} ({fix})") from None
    if not (head.startswith(b"#!") or head == b"\x7fELF"):
        # a data file with its execute bit set: an MPI launcher would only report that it
        # could not start it, which reads like a crashed run
        raise MissingFileError(f"{what} {path} is not a program (neither a binary nor a "
                               f"#! script; {fix})")
    return path


def check_writable(folder: Path) -> None:
    """Refuse (OutputError, one line naming the folder and what to do) a folder that cannot
    be created or written: the nearest existing folder of its path gets a file created and
    removed at once, the one test that the file system, not its permission bits, answers
    (a read-only mount, /proc, a folder only root may write, an ACL). Nothing is left."""
    existing = Path(folder)
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        return     # a file on the path: the caller says what stands there
    try:
        handle, probe = tempfile.mkstemp(prefix=".shearbox-write-check-", dir=existing)
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        # the probe's own name would send the user to a file that is not there
        raise OutputError(os_error_line(OSError(error.errno, error.strerror), existing,
                                        "cannot write in")) from None


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file renamed over it. The temporary
    name carries the process and thread, because several ``shearbox run`` processes may
    share one run folder (``--tests``) and write its case.json and study.json at once."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}-{threading.get_ident()}.tmp")
    try:
        tmp.write_text(text)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)   # a full disk leaves no half-written temporary behind
        raise
