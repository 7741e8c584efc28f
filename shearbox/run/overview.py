"""The state of every stage of a run folder, whatever ran it (``shearbox status``).

A stage's state is one of pending / queued / running / done / failed, from, in order:
its folder's status.json (done, failed and the diagnosis), its folder's lock (held: a
process is running it, here or in a job), and the SLURM job recorded for it in
``DIR/slurm.json`` (queued while the job waits, failed when the job ended without the
stage done: cancelled, time limit, node failure, or an earlier stage's failure).
"""

from __future__ import annotations

import datetime as _dt
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.run import jobs as jobfile
from shearbox.run import slurm
from shearbox.storage import locks
from shearbox.storage.runfolder import SPECIMENS_DIR, TESTS_DIR, specimen_folder, test_folder

STATES = ("pending", "queued", "running", "done", "failed")


@dataclass
class StageRow:
    kind: str            # "specimen" | "test"
    ident: str
    stage: str
    state: str           # one of STATES
    job: str             # SLURM job id, "pid N@host" for a local run, or ""
    elapsed_s: float | None
    diagnosis: str

    def to_dict(self) -> dict:
        return asdict(self)


def _slurm_seconds(text: str) -> float | None:
    """squeue's %M: [days-][hours:]minutes:seconds."""
    try:
        days, _, rest = text.rpartition("-")
        parts = [int(p) for p in rest.split(":")]
    except ValueError:
        return None
    seconds = 0
    for p in parts:
        seconds = seconds * 60 + p
    return seconds + (int(days) * 86400 if days else 0)


def _first_lines(text: str, n: int = 1) -> str:
    lines = [line for line in (text or "").splitlines() if line.strip()]
    return " | ".join(lines[:n])


def _tail(path: str | None, n: int = 3) -> str:
    if not path:
        return ""
    try:
        lines = [line for line in Path(path).read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    return " | ".join(lines[-n:])


def shear_progress(folder: Path, status: runfolder.Status, running: bool) -> str:
    """How far a shear has got, for a run that lasts hours: a running shear's displacement
    at its last stop check and what the rule still misses; a finished one's length and
    whether it stopped on the rule or at the hard limit. "" where the records say nothing
    (no check yet, a folder from before the stop rule)."""
    try:
        record = runfolder.read_test(folder)
        mm_per_step = float(record.dt_s) * float(record.velocity_m_s) * 1e3
        limit_mm = float(record.shear_distance_m) * 1e3
    except (FileNotFoundError, runfolder.RunFolderError, TypeError, ValueError):
        return ""
    if running:
        check = runfolder.read_stop_check(folder)
        if check is None or check.step is None:
            return ""
        at = f"at {check.step * mm_per_step:.1f} of {limit_mm:g} mm"
        if record.shear_stop != "critical_state":
            return at
        return f"{at}; stop rule {'met' if check.met else 'not yet: ' + check.reason}"
    steps = status.steps.get("shear")
    if steps is None:
        return ""
    at = f"{int(steps) * mm_per_step:.1f} mm"
    stop = status.shear_stop
    if record.shear_stop != "critical_state" or stop is None:
        return f"sheared {at}"
    return (f"stopped at {at}: stop rule met" if stop.met
            else f"{at}: the hard limit, stop rule not met")


def _running_stage(folder: Path, holder: dict | None, status: runfolder.Status, stages) -> str | None:
    """The stage the holder of the folder's lock is running (None: the lock is free)."""
    if holder is None:
        return None
    if holder.get("stage") in stages:
        return holder["stage"]
    for stage in stages:             # "compact+shear" (a local run) or an unreadable record
        if status.state(stage) == runfolder.StageState.running:
            return stage
    return next((s for s in stages if not study.stage_done(folder, status, s)), None)


def stage_rows(out_dir: Path, use_slurm: bool | None = None, full: bool = False) -> list[StageRow]:
    """One row per stage of every specimen and test in the folder's study. ``use_slurm``:
    ask SLURM about recorded jobs (default: when DIR/slurm.json exists)."""
    out_dir = Path(out_dir)
    record = runfolder.read_study(out_dir)
    recorded = jobfile.read_jobs(out_dir)
    if use_slurm is None:
        use_slurm = bool(recorded["jobs"])
    known, asked = {}, False
    if use_slurm and recorded["jobs"]:
        try:
            known, asked = slurm.query([e["job_id"] for e in recorded["jobs"].values()]), True
        except slurm.SlurmError:
            known = {}
    now = time.time()
    rows = []
    items = [("specimen", SPECIMENS_DIR, s, specimen_folder(out_dir, s), runfolder.SPECIMEN_STAGES)
             for s in record.specimens]
    items += [("test", TESTS_DIR, t.test_id, test_folder(out_dir, t.test_id), runfolder.TEST_STAGES)
              for t in record.tests]
    for kind, plural, ident, folder, stages in items:
        status = runfolder.read_status(folder, stages)
        holder = locks.is_held(folder)
        running = _running_stage(folder, holder, status, stages)
        for stage in stages:
            entry = recorded["jobs"].get(jobfile.stage_key(plural, ident, stage))
            job = entry["job_id"] if entry else ""
            info = known.get(job) if job else None
            written = status.state(stage)
            error = status.stage_error(stage)
            elapsed = status.wall_s.get(stage)
            diagnosis = ""
            if study.stage_done(folder, status, stage):
                state = "done"
                if stage == "shear":
                    diagnosis = shear_progress(folder, status, running=False)
            elif stage == running:
                state = "running"
                if stage == "shear":
                    diagnosis = shear_progress(folder, status, running=True)
                if holder.get("slurm_job_id"):
                    job = str(holder["slurm_job_id"])
                elif holder.get("pid"):
                    job = f"pid {holder.get('pid')}@{holder.get('host')}"
                if holder.get("since_epoch"):
                    elapsed = now - float(holder["since_epoch"])
            elif info is not None and info.active:
                state = "queued" if info.state == "PENDING" else "running"
                elapsed = _slurm_seconds(info.elapsed) if state == "running" else None
                if state == "queued" and info.reason not in ("", "None"):
                    diagnosis = f"waiting: {info.reason}"
            elif written == "failed":
                state = "failed"
                diagnosis = error if full else _first_lines(error)
            elif info is not None:     # the job ended and the stage is not done
                state = "failed"
                if info.state == "CANCELLED" and job in recorded["cancelled"]:
                    diagnosis = "job cancelled (shearbox cancel)"
                elif info.reason == "DependencyNeverSatisfied":
                    diagnosis = (f"job {info.state.lower()}: an earlier stage failed "
                                 "(DependencyNeverSatisfied)")
                else:
                    diagnosis = f"job {info.state}" + (f" ({info.reason})" if info.reason not in ("", "None") else "")
                    tail = error or _tail(entry.get("output"))
                    if tail:
                        diagnosis += ": " + (tail if full else _first_lines(tail, 3))
            elif entry is not None and use_slurm and entry["job_id"] in recorded["cancelled"]:
                state, diagnosis = "failed", f"job {job} cancelled (shearbox cancel)"
            elif written == "running":
                state = "failed"
                diagnosis = "interrupted: marked running but no process holds its folder's lock"
            elif entry is not None and asked:   # SLURM has forgotten the job (MinJobAge)
                state = "failed"
                diagnosis = (f"job {job} ended without the stage done (no longer in SLURM's "
                             f"queue; its output: {entry.get('output')})")
            else:
                state = "pending"
                if error:
                    diagnosis = error if full else _first_lines(error)
            rows.append(StageRow(kind, ident, stage, state, job,
                                 None if elapsed is None else float(elapsed), diagnosis))
    return rows


def _clock(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def format_table(rows: list[StageRow], width: int = 100) -> str:
    head = ("", "id", "stage", "state", "job", "elapsed", "diagnosis")
    body = [(r.kind, r.ident, r.stage, r.state, r.job or "-", _clock(r.elapsed_s),
             r.diagnosis if len(r.diagnosis) <= width else r.diagnosis[:width - 1] + "…")
            for r in rows]
    widths = [max(len(str(x[i])) for x in [head] + body) for i in range(len(head))]
    lines = ["  ".join(str(v).ljust(w) for v, w in zip(x, widths)).rstrip() for x in [head] + body]
    counts = {s: sum(r.state == s for r in rows) for s in STATES}
    stamp = _dt.datetime.now().strftime("%H:%M:%S")
    lines.append(f"{len(rows)} stages: " + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
                 + f"  ({stamp})")
    return "\n".join(lines)


def finished(rows: list[StageRow]) -> bool:
    """Nothing left that could still change by itself (no stage queued or running)."""
    return not any(r.state in ("queued", "running") for r in rows)
