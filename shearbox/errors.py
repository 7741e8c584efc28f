"""The project's own error types: the ones the command line prints as one line.

shearbox.cli turns a ShearboxError into ``shearbox <command>: error: <message>`` (exit 2)
and lets every other exception through with its stack, so that a programming bug (a
ValueError deep inside pandas or numpy, say) is never passed off as the user's mistake.
Each error class of the package derives from ShearboxError and keeps its built-in base
(CaseError is still a ValueError, NoFramesError still a FileNotFoundError), so callers
that catch the built-in type keep working."""

from __future__ import annotations


class ShearboxError(Exception):
    """A mistake the user can fix (a bad case file, option or folder) or a failure stated
    in plain words (sbatch refused a job, ffmpeg failed): the CLI prints its message as one
    line, without a stack."""


class UserError(ShearboxError):
    """Bad use of the command line: an option out of range or options that do not go
    together."""


class MissingFileError(ShearboxError, FileNotFoundError):
    """An input the user named or must install is missing: a case file, a run folder or
    one of its records, an engine binary. Still a FileNotFoundError for the callers that
    treat a missing file as a state (a stage not run yet, LIGGGHTS not installed)."""


class TextFileError(ShearboxError, ValueError):
    """An input file that is not UTF-8 text (a stray byte of another encoding, even in a
    comment): one line naming the file, the byte and where it is."""


class OutputError(ShearboxError, OSError):
    """What shearbox was asked to write cannot be written there (a read-only or full disk,
    a file where a folder must go, /proc): one line naming the path and what to do."""


import errno as _errno

from shearbox.untrusted import shown

#: what to do, by the errno of a failed write
_HINTS = {
    _errno.ENOSPC: "the disk is full: free some space (or choose another folder) and run "
                   "the command again",
    _errno.EDQUOT: "the disk quota is used up: free some space (or choose another folder) "
                   "and run the command again",
    _errno.EROFS: "the file system is read-only: choose a folder on a writable disk",
    _errno.EACCES: "permission denied: check its permissions, or choose a folder you may write",
    _errno.EPERM: "not permitted there: choose a folder on an ordinary disk",
    _errno.ENOENT: "nothing can be created there (a pseudo file system such as /proc or "
                   "/sys?): choose a folder on an ordinary disk",
    _errno.ENOTDIR: "a file stands where a folder must be: move it away or choose another folder",
    _errno.EISDIR: "a folder stands where a file must be: move it away or choose another folder",
    _errno.EEXIST: "a file stands where a folder must be: move it away or choose another folder",
    _errno.ENAMETOOLONG: "the name is too long: choose a shorter path",
    _errno.EIO: "the disk reported an input/output error: check it, or choose another folder",
}

#: the errnos of a failed file operation that are the machine's state, not a bug of
#: shearbox: shearbox.cli prints them as one line
ENVIRONMENT_ERRNOS = frozenset(_HINTS) - {_errno.ENOENT}


def os_error_line(error: OSError, path: object = None, doing: str = "") -> str:
    """One line for a failed file operation: what was done (``doing``, e.g. "cannot
    write"), the path (the error's own, else ``path``), the system's reason and what to do."""
    where = error.filename if error.filename is not None else path
    reason = error.strerror or str(error)
    hint = _HINTS.get(error.errno, "choose another folder")
    named = shown(str(where)) if where is not None else "a file"
    return f"{doing + ' ' if doing else ''}{named}: {reason}; {hint}"


__all__ = ["ShearboxError", "UserError", "MissingFileError", "TextFileError", "OutputError",
           "ENVIRONMENT_ERRNOS", "os_error_line"]
