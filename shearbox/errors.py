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


__all__ = ["ShearboxError", "UserError", "MissingFileError"]
