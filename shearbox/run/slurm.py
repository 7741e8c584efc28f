"""The SLURM executor: one batch job per stage, submitted with ``sbatch``.

Each specimen is packed by one job; each test's compaction waits for its specimen's
packing and its shear for its compaction (``--dependency=afterok``), and every job asks
``--kill-on-invalid-dep=yes``, so the dependents of a failed stage are cancelled instead
of pending for ever (whatever the site's DependencyParameters). A job runs ``shearbox
stage DIR ...`` with ``--ntasks=N`` and the stage's LAMMPS runs on those N ranks inside
the allocation (``mpirun``, which reads the allocation, or ``srun --mpi=pmix``).

Submitting returns at once. Submitting a folder again submits only the stages that are
neither done nor queued/running under a job recorded in ``DIR/slurm.json``
(shearbox.run.jobs); a stage already queued is depended on, not submitted twice.

Site settings (partition, account, time limits, set-up lines such as ``module load``,
further sbatch options) come from a settings file (TOML; ``--slurm-settings``,
``$SHEARBOX_SLURM_SETTINGS`` or ``~/.config/shearbox/slurm.toml``) and command-line
options, never from this code. ``docs/slurm.example.toml`` documents every key.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from shearbox import paths
from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.model.case import Case
from shearbox.errors import ShearboxError
from shearbox.run import jobs as jobfile
from shearbox.storage.runfolder import SPECIMENS_DIR, TESTS_DIR, specimen_folder, test_folder

SETTINGS_ENV = "SHEARBOX_SLURM_SETTINGS"
DEFAULT_SETTINGS = Path("~/.config/shearbox/slurm.toml")
#: SLURM states of a job that has not ended
ACTIVE_STATES = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "REQUEUED", "RESIZING",
                 "SUSPENDED", "REQUEUE_HOLD", "REQUEUE_FED", "SIGNALING", "STAGE_OUT"}
#: the environment variable shearbox.run.runner reads for the MPI launcher
MPIEXEC_ENV = "SHEARBOX_MPIEXEC"
LAUNCHERS = {"mpirun": None, "srun": "srun --mpi=pmix -n {np}"}


class SlurmError(ShearboxError, RuntimeError):
    """sbatch/squeue/scancel failed, or the settings are wrong (one line)."""


class StageTimes(BaseModel):
    model_config = ConfigDict(extra="forbid")
    pack: str | None = None
    compact: str | None = None
    shear: str | None = None


class Settings(BaseModel):
    """A site's SLURM settings (docs/slurm.example.toml)."""
    model_config = ConfigDict(extra="forbid")
    partition: str | None = None
    account: str | None = None
    qos: str | None = None
    time: str | None = Field(None, description="time limit of every job (sbatch --time)")
    stage_time: StageTimes = StageTimes()
    setup: list[str] = Field(default_factory=list,
                             description="shell lines run in each job before the stage")
    sbatch_args: list[str] = Field(default_factory=list)
    launcher: str = "mpirun"
    shearbox: list[str] | None = None
    job_name_prefix: str = "sb"
    kill_on_invalid_dep: bool = True

    def time_of(self, stage: str) -> str | None:
        return getattr(self.stage_time, stage) or self.time


def settings_path(explicit: Path | None) -> Path | None:
    if explicit is not None:
        return Path(explicit)
    if os.environ.get(SETTINGS_ENV):
        return Path(os.environ[SETTINGS_ENV])
    default = DEFAULT_SETTINGS.expanduser()
    return default if default.is_file() else None


def load_settings(path: Path | None = None, **overrides) -> Settings:
    """The settings file (see settings_path), then the options given (None: not given;
    lists are appended)."""
    raw: dict = {}
    source = settings_path(path)
    if source is not None:
        try:
            raw = tomllib.loads(paths.read_text(Path(source), "settings file"))
        except FileNotFoundError:
            raise SlurmError(f"SLURM settings file not found: {source}") from None
        except OSError as error:
            raise SlurmError(f"SLURM settings file {source} cannot be read: "
                             f"{error.strerror or error}") from None
        except tomllib.TOMLDecodeError as error:
            raise SlurmError(f"{source}: {error}") from None
    for key, value in overrides.items():
        if value is None or value == []:
            continue
        if isinstance(value, list):
            raw[key] = list(raw.get(key, [])) + list(value)
        else:
            raw[key] = value
    try:
        settings = Settings(**raw)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise SlurmError(f"{source or 'SLURM settings'}: {where}: {first['msg']}") from None
    if settings.launcher not in LAUNCHERS:
        raise SlurmError(f"launcher must be one of {sorted(LAUNCHERS)}, not {settings.launcher!r}")
    return settings


# --------------------------------------------------------------------------- SLURM calls
def _call(cmd: list[str], what: str) -> str:
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120,
                              stdin=subprocess.DEVNULL)
    except FileNotFoundError:
        raise SlurmError(f"{cmd[0]} not found: is SLURM installed here (a login node)?") from None
    except subprocess.TimeoutExpired:
        raise SlurmError(f"{what}: {cmd[0]} did not answer in 120 s") from None
    if done.returncode != 0:
        raise SlurmError(f"{what} failed ({shlex.join(cmd)}): "
                         f"{(done.stderr or done.stdout).strip().splitlines()[-1:] or ['exit ' + str(done.returncode)]}")
    return done.stdout


@dataclass
class JobInfo:
    job_id: str
    state: str           # PENDING, RUNNING, COMPLETED, FAILED, CANCELLED, TIMEOUT, ...
    reason: str          # squeue's %r (Dependency, Resources, DependencyNeverSatisfied, None)
    elapsed: str         # squeue's %M ([days-]hours:minutes:seconds)
    exit_code: str = ""

    @property
    def active(self) -> bool:
        return self.state in ACTIVE_STATES


def query(job_ids: list[str]) -> dict[str, JobInfo]:
    """What SLURM knows of these jobs (jobs it has forgotten, after MinJobAge, are absent)."""
    ids = sorted({str(j) for j in job_ids if j})
    if not ids:
        return {}
    out = _call(["squeue", "-h", "-t", "all", "-o", "%i|%T|%r|%M", "-j", ",".join(ids)],
                "squeue") if len(ids) > 1 else _query_one(ids[0])
    found = {}
    for line in out.splitlines():
        words = line.strip().split("|")
        if len(words) == 4 and words[0] in ids:
            found[words[0]] = JobInfo(words[0], words[1], words[2], words[3])
    return found


def _query_one(job_id: str) -> str:
    """squeue -j of a single job it has forgotten exits 1 ('Invalid job id')."""
    done = subprocess.run(["squeue", "-h", "-t", "all", "-o", "%i|%T|%r|%M", "-j", job_id],
                          capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    if done.returncode != 0 and "Invalid job id" not in done.stderr:
        raise SlurmError(f"squeue failed: {done.stderr.strip()}")
    return done.stdout if done.returncode == 0 else ""


def cancel_jobs(job_ids: list[str]) -> None:
    if job_ids:
        _call(["scancel", *job_ids], "scancel")


# --------------------------------------------------------------------------- submission
def stage_command(settings: Settings) -> list[str]:
    """How a job starts ``shearbox stage``: the settings' shearbox command, else this
    Python on the stage command's module (which, unlike ``shearbox.cli``, does not import
    every other command: a second or more of each job's start)."""
    if settings.shearbox:
        return list(settings.shearbox) + ["stage"]
    return [sys.executable, "-m", "shearbox.cli.stage"]


def job_script(settings: Settings, stage_args: list[str], np_ranks: int, title: str) -> str:
    lines = ["#!/bin/bash", f"# {title} (written by `shearbox run --executor slurm`)",
             "set -eo pipefail"]
    lines += settings.setup
    launcher = LAUNCHERS[settings.launcher]
    if launcher is not None:
        lines.append(f"export {MPIEXEC_ENV}={shlex.quote(launcher)}")
    lines.append("exec " + shlex.join(stage_command(settings) + stage_args
                                      + ["--np", str(np_ranks)]))
    return "\n".join(lines) + "\n"


def sbatch_command(settings: Settings, name: str, np_ranks: int, stage: str, output: Path,
                   chdir: Path, script: Path, depends_on: list[str]) -> list[str]:
    cmd = ["sbatch", "--parsable", f"--job-name={name}", f"--ntasks={np_ranks}",
           "--cpus-per-task=1", f"--output={output}", f"--chdir={chdir}"]
    if settings.kill_on_invalid_dep:
        cmd.append("--kill-on-invalid-dep=yes")
    if depends_on:
        cmd.append("--dependency=afterok:" + ":".join(depends_on))
    for option, value in (("partition", settings.partition), ("account", settings.account),
                          ("qos", settings.qos), ("time", settings.time_of(stage))):
        if value:
            cmd.append(f"--{option}={value}")
    return cmd + list(settings.sbatch_args) + [str(script)]


@dataclass
class Submitted:
    key: str             # slurm.json key: 'specimens/<id>/pack', 'tests/<id>/shear'
    job_id: str
    new: bool            # submitted now (False: already queued or running)
    depends_on: list[str]


def submit_study(case: Case, out_dir: Path, settings: Settings, np_ranks: int = 1,
                 patterns: list[str] | None = None, log=print) -> list[Submitted]:
    """Submit every stage of the (selected) study that is not done and not already queued
    or running; returns what each not-done stage now waits on."""
    out_dir = Path(out_dir).resolve()
    specimens, tests = study.select_tests(case, patterns)
    recorded = jobfile.read_jobs(out_dir)
    known = query([e["job_id"] for e in recorded["jobs"].values()])
    scripts = out_dir / "slurm"
    scripts.mkdir(exist_ok=True)
    result: list[Submitted] = []
    pack_np = case.model.packing.np_ranks   # part of the specimen, whatever --np says

    def stage_job(key: str, folder: Path, stage: str, done: bool, ident: str,
                  stage_args: list[str], ranks: int, depends_on: list[str]) -> str | None:
        if done:
            return None
        entry = recorded["jobs"].get(key)
        if entry is not None:
            info = known.get(entry["job_id"])
            if info is not None and info.active:
                result.append(Submitted(key, entry["job_id"], False, entry.get("depends_on", [])))
                return entry["job_id"]
        script = scripts / f"{stage}-{ident}.sh"
        paths_text = job_script(settings, stage_args, ranks, f"shearbox {stage} of {ident}")
        paths.write_atomically(script, paths_text)
        script.chmod(0o755)
        name = f"{settings.job_name_prefix}-{case.model.study.name}-{stage}-{ident}"
        cmd = sbatch_command(settings, name, ranks, stage, folder / f"slurm-{stage}-%j.out",
                             out_dir, script, depends_on)
        job_id = _call(cmd, f"sbatch of {key}").strip().split(";")[0]
        if not job_id:
            raise SlurmError(f"sbatch of {key} printed no job id")
        jobfile.record_job(out_dir, key, job_id, stage=stage, np=ranks, depends_on=depends_on,
                           script=str(script), output=str(folder / f"slurm-{stage}-{job_id}.out"),
                           command=shlex.join(cmd))
        result.append(Submitted(key, job_id, True, depends_on))
        log(f"submitted {key}: job {job_id}"
            + (f" (after {', '.join(depends_on)})" if depends_on else ""))
        return job_id

    pack_jobs: dict[str, str | None] = {}
    for spec in specimens:
        folder = specimen_folder(out_dir, spec.specimen_id)
        done = study.stage_done(folder, runfolder.read_status(folder, runfolder.SPECIMEN_STAGES), "pack")
        pack_jobs[spec.specimen_id] = stage_job(
            jobfile.stage_key(SPECIMENS_DIR, spec.specimen_id, "pack"), folder, "pack", done,
            spec.specimen_id, [str(out_dir), "--specimen", spec.specimen_id],
            pack_np, [])
    for test in tests:
        folder = test_folder(out_dir, test.test_id)
        status = runfolder.read_status(folder, runfolder.TEST_STAGES)
        previous = pack_jobs.get(test.specimen.specimen_id)
        for stage in runfolder.TEST_STAGES:
            previous = stage_job(
                jobfile.stage_key(TESTS_DIR, test.test_id, stage), folder, stage,
                study.stage_done(folder, status, stage), test.test_id,
                [str(out_dir), "--test", test.test_id, "--stage", stage],
                np_ranks, [previous] if previous else [])
    return result


def cancel_study(out_dir: Path, patterns: list[str] | None = None) -> list[str]:
    """Cancel every recorded job of the folder (of the tests matching ``patterns``, and
    their specimens' packing) that SLURM has not finished. Returns their ids."""
    import fnmatch

    recorded = jobfile.read_jobs(out_dir)
    entries = recorded["jobs"]
    if patterns:
        tests = [k.split("/")[1] for k in entries if k.startswith("tests/")]
        chosen = {t for t in tests if any(fnmatch.fnmatchcase(t, p) for p in patterns)}
        entries = {k: v for k, v in entries.items()
                   if k.startswith("tests/") and k.split("/")[1] in chosen}
    known = query([e["job_id"] for e in entries.values()])
    active = [e["job_id"] for e in entries.values()
              if e["job_id"] in known and known[e["job_id"]].active]
    cancel_jobs(active)
    if active:
        jobfile.record_cancelled(out_dir, active)
    return active
