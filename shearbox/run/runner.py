"""Run one LAMMPS deck with lmp_shearbox (serial or MPI), follow its step counter, and
turn a failure into a plain diagnosis with the log's tail.

A run fails when LAMMPS exits non-zero, prints an ERROR line (lost atoms among them),
prints NaN/inf in its thermo output (a blow-up), or stops before "Total wall time".
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from shearbox import engines
from shearbox.errors import MissingFileError
from shearbox.paths import check_executable

if TYPE_CHECKING:   # the annotation only: a case is read before anything runs
    from shearbox.model.case import Case

LOG_TAIL_LINES = 30
_THERMO = re.compile(r"^\s*(\d+)(\s+[-+]?(\d+\.?\d*([eE][-+]?\d+)?|\.\d+([eE][-+]?\d+)?|nan|inf|-nan|-inf))+\s*$",
                     re.IGNORECASE)
_NONFINITE = re.compile(r"(?<![A-Za-z_])([-+]?nan|[-+]?inf)(?![A-Za-z_])", re.IGNORECASE)
_HALT = re.compile(r"Fix halt condition for fix-id (\S+) met on step (\d+)")
#: LIGGGHTS has no fix halt: its decks print this where a criterion stopped the stage
#: (templates/liggghts/criterion.lmp.j2)
_HALT_PRINTED = re.compile(r"^shearbox: criterion (\S+) met on step (\d+)", re.MULTILINE)
#: what the log of a finished run holds when no engine is named: the default engine's
#: (each engine has its own, Engine.end_marker)
END_MARKER = engines.default().end_marker
#: how messages name the engine that ran (Engine.title)
ENGINE_TITLE = engines.default().title
#: the variables that name each engine's binary, for a binary the runner was given
#: without its engine ("$SHEARBOX_LMP, $SHEARBOX_LIGGGHTS")
_ENGINE_VARIABLES = ", ".join(f"${engines.get(name).env_var}" for name in engines.names())


#: set to stop every running deck (Ctrl-C, SIGTERM): each run terminates its LAMMPS
#: process and raises RunInterrupted
STOP = threading.Event()


class RunInterrupted(Exception):
    """The run was stopped from outside (STOP was set); its LAMMPS process is gone."""


class RunError(RuntimeError):
    """A LAMMPS run that failed: ``diagnosis`` in plain words and the log's tail."""

    def __init__(self, diagnosis: str, log_tail: str, log_path: Path | None = None,
                 kind: str = "engine_error"):
        self.diagnosis, self.log_tail, self.log_path = diagnosis, log_tail, log_path
        #: the failure's kind (shearbox.storage.runfolder.ErrorKind's values), recorded in the
        #: status so that no other module has to read the diagnosis text
        self.kind = kind
        where = f" (log: {log_path})" if log_path else ""
        super().__init__(f"{diagnosis}{where}\n--- last lines of the log ---\n{log_tail}")


@dataclass
class RunResult:
    wall_s: float
    last_step: int
    halted_at: int | None        # step at which a fix halt criterion was met, if any
    log_path: Path


def log_tail(path: Path, lines: int = LOG_TAIL_LINES) -> str:
    try:
        text = Path(path).read_text(errors="replace").splitlines()
    except FileNotFoundError:
        return "(no log file)"
    return "\n".join(text[-lines:])


def diagnose(log_text: str, returncode: int | None, end_marker: str = END_MARKER,
             engine_title: str = ENGINE_TITLE) -> str | None:
    """Why a run failed, in plain words; None if the log shows a clean finish."""
    found = failure(log_text, returncode, end_marker, engine_title)
    return None if found is None else found[1]


def failure(log_text: str, returncode: int | None, end_marker: str = END_MARKER,
            engine_title: str = ENGINE_TITLE) -> tuple[str, str] | None:
    """(kind, diagnosis) of a failed run (kinds: shearbox.storage.runfolder.ErrorKind's values),
    the engine called by ``engine_title``; None if the log shows a clean finish."""
    for line in log_text.splitlines():
        if "ERROR" in line and "Lost atoms" in line:
            numbers = re.findall(r"original (\d+) current (\d+)", line)
            # Debian's LIGGGHTS 3.8 prints its two counts in a wrong format (equal numbers
            # that are neither count): quote them only when they can be counts
            detail = (f" ({numbers[0][0]} -> {numbers[0][1]} atoms)"
                      if numbers and numbers[0][0] != numbers[0][1] else "")
            return "lost_atoms", (f"lost atoms{detail}: grains left the simulation box "
                                  "(escaped the shear box, or the run blew up): " + line.strip())
    for line in log_text.splitlines():
        if line.startswith("ERROR") or " ERROR:" in line or line.startswith("ERROR on proc"):
            return "engine_error", f"{engine_title} error: " + line.strip()
    for line in log_text.splitlines():
        if _THERMO.match(line) and _NONFINITE.search(line):
            return "blow_up", ("blow-up: NaN/inf in the thermo output (the time step is too "
                               "large for the contacts, or a contact law diverged): " + line.strip())
    if returncode not in (0, None):
        return "engine_exit", (f"{engine_title} exited with code {returncode} and no ERROR line "
                               "(killed, out of memory, or an MPI failure)")
    if end_marker not in log_text:
        return "engine_incomplete", (f"{engine_title} stopped before the end of its input (no "
                                     f"{end_marker!r} in the log)")
    return None


def command(deck: str, log: str, np: int = 1, engine: Path | None = None,
            variables: dict | None = None) -> list[str]:
    exe = str(engine or engines.default().executable())
    base = [exe, "-in", deck, "-log", log, "-nocite"]
    for name, value in (variables or {}).items():
        values = [str(v) for v in value] if isinstance(value, (list, tuple)) else [str(value)]
        base += ["-var", name, *values]
    if np <= 1:
        return base
    launcher = os.environ.get("SHEARBOX_MPIEXEC")   # e.g. "srun --mpi=pmix -n {np}" (SLURM jobs)
    if launcher:
        return shlex.split(launcher.format(np=np)) + base
    mpi = ["mpirun"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        mpi.append("--allow-run-as-root")
    return mpi + ["-np", str(np)] + base


def _progress_bar(total: int | None, label: str, position: int, enabled: bool | None):
    try:
        from tqdm import tqdm
    except ImportError:   # pragma: no cover - tqdm is a dependency
        return None
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    return tqdm(total=total, desc=label, unit="step", position=position, leave=False,
                dynamic_ncols=True, mininterval=0.5)


def engine_arguments(case: Case) -> dict:
    """run_deck's engine and end marker: the case engine's binary, checked here so that a
    missing or wrong one is said in the engine's own words (Engine.checked_executable),
    and the line its finished log holds."""
    engine = case.engine
    return {"engine": engine.checked_executable(), "end_marker": engine.end_marker,
            "engine_title": engine.title}


def run_deck(folder: Path, deck: str, log: str, np: int = 1, total_steps: int | None = None,
             label: str = "", position: int = 0, progress: bool | None = None,
             engine: Path | None = None, variables: dict | None = None,
             end_marker: str = END_MARKER, engine_title: str = ENGINE_TITLE) -> RunResult:
    """Run ``folder/deck`` with the engine (cwd = folder), writing ``folder/log``;
    ``variables`` are given to LAMMPS as ``-var NAME VALUE...`` (a list: several values);
    ``engine``/``end_marker``/``engine_title``: the binary of the case's engine, the line
    its finished log holds and its name in messages (:func:`engine_arguments`; without
    them, the default engine's).

    Raises RunError with a diagnosis and the log tail on failure; MissingFileError (a
    FileNotFoundError) when no engine is found."""
    folder = Path(folder)
    if engine is None:
        # MissingFileError: missing, a folder, not executable
        engine = engines.default().checked_executable()
    else:
        check_executable(engine, f"engine {Path(engine).name}",
                         f"check the engine's path ({_ENGINE_VARIABLES})")
    cmd = command(deck, log, np, engine, variables)
    bar = _progress_bar(total_steps, label, position, progress)
    start = time.monotonic()
    last_step = 0
    env = dict(os.environ, OMP_NUM_THREADS="1")
    # its own process group, so that stopping it stops every process it started (mpirun's
    # ranks, or a wrapper script's child) and a terminal's Ctrl-C reaches only shearbox,
    # which then stops it through STOP
    try:
        proc = subprocess.Popen(cmd, cwd=folder, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, errors="replace", env=env,
                                start_new_session=True)
    except OSError as error:     # not a program (no #! line, another machine's binary)
        if bar is not None:
            bar.close()
        raise MissingFileError(f"{cmd[0]} cannot be started: {error.strerror or error} "
                               f"(is it the engine's binary? check {_ENGINE_VARIABLES}, "
                               "or mpirun for --np)") from None

    def terminate() -> None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass

    def watch() -> None:   # terminate LAMMPS when asked to stop
        while proc.poll() is None:
            if STOP.wait(0.5):
                if proc.poll() is None:
                    terminate()
                return

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            match = _THERMO.match(line)
            if match:
                step = int(match.group(1))
                if bar is not None and step > last_step:
                    bar.update(step - last_step)
                last_step = max(last_step, step)
        returncode = proc.wait()
    except BaseException:
        if proc.poll() is None:
            terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
        raise
    finally:
        if bar is not None:
            bar.close()
        if proc.stdout is not None:
            proc.stdout.close()
    if STOP.is_set():
        raise RunInterrupted(f"{deck} stopped at step {last_step} (interrupted)")
    wall = time.monotonic() - start
    log_path = folder / log
    text = log_path.read_text(errors="replace") if log_path.exists() else ""
    found = failure(text, returncode, end_marker, engine_title)
    if found is not None:
        raise RunError(found[1], log_tail(log_path), log_path, kind=found[0])
    halted = _HALT.search(text) or _HALT_PRINTED.search(text)
    return RunResult(wall_s=wall, last_step=last_step,
                     halted_at=int(halted.group(2)) if halted else None, log_path=log_path)


def engine_version(engine: Path | None = None) -> str | None:
    """The engine's LAMMPS version line (from ``-h``), or None when it cannot be run.
    ``-log none``: LIGGGHTS opens its log (log.liggghts) even for ``-h``, in the caller's
    working directory."""
    try:
        exe = str(engine or engines.default().executable())
        out = subprocess.run([exe, "-h", "-log", "none"], capture_output=True, text=True, timeout=30,
                             stdin=subprocess.DEVNULL).stdout
    except (OSError, subprocess.SubprocessError, FileNotFoundError):
        return None
    for line in out.splitlines():
        if ("Large-scale Atomic/Molecular Massively Parallel Simulator" in line
                or line.startswith("LIGGGHTS (Version")):
            return line.strip()
    return out.splitlines()[1].strip() if len(out.splitlines()) > 1 else None

