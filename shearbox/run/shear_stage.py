"""The shear stage of one compacted test, top to bottom, going down the layers once per
segment: the engine runs the segment (shearbox.run.runner), its raw output is appended to the
test's files and the ledger records it (shearbox.storage.runfolder), the series is read from the raw
records, the stop rule is checked on it (shearbox.run.stop_check, shearbox.reduction.strength), and what
was found is written; once the shear ends, its diagnostics are computed from what the stage
reads (shearbox.storage.readers, shearbox.reduction.diagnostics) and written with the status.

This module is the only one of the stage that reads or writes the test's folder: the rule
and the diagnostics are handed the records and series it holds, so nothing below goes back
to the folder for them (tests/packaging/test_shear_flow.py traces the flow). It is called
through shearbox.run.study.run_shear, which skips a shear that is done or not yet compacted.

A resumed shear (after a kill or a failure) starts again at the last finished segment, with
the test's files cut back to what that segment left: the same computation as one never
interrupted, on the same rank count.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

from shearbox.io import rawfiles
from shearbox.storage import readers, runfolder
from shearbox.reduction import diagnostics
from shearbox.run import deck, stop_check
from shearbox.model.case import Case, TestSpec
from shearbox.storage.runfolder import ErrorKind, ShearStop, Status
from shearbox.run.runner import RunError, RunInterrupted, engine_arguments, run_deck

#: what a shear leaves in its folder while it runs (removed when it starts afresh)
_SHEAR_FILES = (rawfiles.RAW_FILES["shear"], rawfiles.SERIES_FILES["shear"],
                rawfiles.part(rawfiles.SHEARED_DATA), rawfiles.DIAG_FILE,
                runfolder.STOP_CHECK_FILE, runfolder.SEGMENTS_FILE,
                rawfiles.CONTACT_DUMPS["shear"], *rawfiles.SEGMENT_FILES.values(),
                rawfiles.SEGMENT_RESTART)


def _restart_files(folder: Path) -> list[tuple[int, Path]]:
    """The segment restarts (shear.restart.STEP) of a test folder, by step."""
    found = []
    for path in Path(folder).glob(rawfiles.shear_restart("*")):
        suffix = path.name.rsplit(".", 1)[-1]
        if suffix.isdigit():
            found.append((int(suffix), path))
    return sorted(found)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _last_raw_step(raw: Path) -> int | None:
    """The step of the last whole row of a raw series (None: no row)."""
    if not raw.exists():
        return None
    for line in reversed(raw.read_text(errors="replace").splitlines()):
        words = line.split()
        if words and not line.startswith("#") and len(words) == len(rawfiles.RAW_COLUMNS):
            return int(float(words[0]))
    return None


def _rows_after(segment_raw: Path, step: int | None) -> str:
    """The rows of a segment's raw series after ``step``: a segment's first record (at its
    set-up) repeats the step the segment before ended on, and the title line is already in
    the test's file."""
    kept = []
    for line in segment_raw.read_text(errors="replace").splitlines():
        words = line.split()
        if not words or line.startswith("#"):
            continue
        if step is None or int(float(words[0])) > step:
            kept.append(line + "\n")
    return "".join(kept)


def append_segment_outputs(folder: Path) -> dict[str, int]:
    """Append what a finished segment wrote afresh (rawfiles.SEGMENT_FILES) to the test's files;
    returns their sizes after it, which the ledger keeps so that a resume can cut them back."""
    sizes = {}
    for target_name, segment_name in rawfiles.SEGMENT_FILES.items():
        target, segment = folder / target_name, folder / segment_name
        if segment.exists():
            if target_name == rawfiles.RAW_FILES["shear"]:
                text = _rows_after(segment, _last_raw_step(target))
                if not target.exists():   # the title line, once
                    title = next((line for line in segment.read_text(errors="replace").splitlines()
                                  if line.startswith("#")), "")
                    text = (title + "\n" if title else "") + text
                with open(target, "a") as out:
                    out.write(text)
            else:
                with open(target, "ab") as out, open(segment, "rb") as part:
                    out.write(part.read())
            segment.unlink()
        if target.exists():
            sizes[target_name] = target.stat().st_size
    return sizes


def _cut_back(folder: Path, sizes: dict[str, int]) -> None:
    """The test's appended files as they were when the last recorded segment had been
    appended: what a killed segment (or a kill during the appending) added goes."""
    for target_name in rawfiles.SEGMENT_FILES:
        target = folder / target_name
        if target_name not in sizes:
            target.unlink(missing_ok=True)
        elif target.exists() and target.stat().st_size > sizes[target_name]:
            with open(target, "r+b") as handle:
                handle.truncate(sizes[target_name])
    for segment_name in (*rawfiles.SEGMENT_FILES.values(), rawfiles.SEGMENT_RESTART):
        (folder / segment_name).unlink(missing_ok=True)


def _intact_ledger(folder: Path, ledger: runfolder.SegmentLedger) -> tuple[runfolder.SegmentLedger, list[str]]:
    """The ledger less its trailing segments whose restart is missing or damaged (its
    checksum differs): the shear resumes from the last intact one. Returns what was
    dropped, in words."""
    notes = []
    while ledger.segments:
        last = ledger.segments[-1]
        restart = folder / last.restart
        if restart.is_file() and _sha256(restart) == last.restart_sha256:
            break
        why = "missing" if not restart.is_file() else "damaged (its checksum differs)"
        notes.append(f"{last.restart} is {why}: the shear resumes from the segment before")
        restart.unlink(missing_ok=True)
        ledger.segments.pop()
    return ledger, notes


def segment_variables(ledger: runfolder.SegmentLedger, end: int) -> dict:
    """The -var set of the segment that ends at step ``end`` after the finished segments of
    ``ledger`` (templates/shear.lmp.j2): the state it starts from (the last segment's
    restart, else the compacted state), whether it is the first (its step counter reset),
    its last step and the restart it ends with. With an empty ledger, the first segment's:
    what a benchmark that runs the shear deck by hand (bench/) passes too."""
    last = ledger.segments[-1] if ledger.segments else None
    return {"restart_in": last.restart if last else rawfiles.COMPACTED_RESTART,
            "first": 0 if last else 1, "segment_end": end, "restart_out": rawfiles.SEGMENT_RESTART}


def _write_shear_series(folder: Path, record: runfolder.TestRecord) -> list:
    """shear.csv from shear.raw and the rows of a segment that stopped before its end (a
    failed or interrupted one: they show what went wrong, and a resume reruns them)."""
    raw = folder / rawfiles.RAW_FILES["shear"]
    partial = folder / rawfiles.SEGMENT_FILES[raw.name]
    source = raw
    if partial.exists():
        source = raw.with_name(raw.name + ".with_partial")
        text = raw.read_text(errors="replace") if raw.exists() else ""
        source.write_text(text + _rows_after(partial, _last_raw_step(raw)))
    try:
        rows, _ = runfolder.raw_to_series(source, record,
                                          runfolder.sliding_source(folder, record, "shear"))
        runfolder.write_series(rows, runfolder.series_path(folder, "shear"))
    finally:
        if source != raw:
            source.unlink(missing_ok=True)
    return rows


def started_afresh(folder: Path, np_ranks: int) -> runfolder.SegmentLedger:
    """The test's folder as the compacted state left it: every file a shear writes there
    removed (the segments' outputs and restarts, the appended records, the series, the
    ledger); an empty ledger for ``np_ranks``."""
    for stale in _SHEAR_FILES:
        (folder / stale).unlink(missing_ok=True)
    for _, path in _restart_files(folder):
        path.unlink()
    return runfolder.SegmentLedger(np_ranks=np_ranks)


def _last_end(ledger: runfolder.SegmentLedger) -> int:
    return ledger.segments[-1].end_step if ledger.segments else 0


def _added_seconds(status: Status, seconds: float) -> None:
    status.wall_s["shear"] = round(status.wall_s.get("shear", 0.0) + seconds, 2)


def _resume_point(folder: Path, ledger: runfolder.SegmentLedger | None, status: Status,
                  np_ranks: int) -> runfolder.SegmentLedger:
    """Where the shear starts: the last intact finished segment, with the test's files cut
    back to what it left, or the compacted state (the shear's files removed)."""
    if ledger is not None and ledger.segments:
        ledger, notes = _intact_ledger(folder, ledger)
        status.warnings += notes
    if ledger is None or not ledger.segments:
        ledger = started_afresh(folder, np_ranks)
        status.wall_s["shear"] = 0.0
    else:
        _cut_back(folder, ledger.segments[-1].sizes)
        status.warnings.append(f"shear resumed from {ledger.segments[-1].restart} "
                               f"(step {ledger.segments[-1].end_step})")
    return ledger


def _record_segment(folder: Path, ledger: runfolder.SegmentLedger, status: Status, end: int,
                    wall_s: float) -> None:
    """A finished segment: its restart, then its outputs appended, then the ledger (a kill
    in between leaves the ledger at the segment before, whose sizes cut back), then the
    status with its time and step."""
    restart = folder / rawfiles.shear_restart(end)
    (folder / rawfiles.SEGMENT_RESTART).replace(restart)
    sizes = append_segment_outputs(folder)
    ledger.segments.append(runfolder.Segment(
        end_step=end, restart=restart.name, restart_sha256=_sha256(restart), sizes=sizes,
        wall_s=round(wall_s, 2)))
    runfolder.write_segments(folder, ledger)
    for older in ledger.segments[:-2]:   # the one before the last stays: the fallback
        (folder / older.restart).unlink(missing_ok=True)
    _added_seconds(status, wall_s)
    status.steps["shear"] = end
    runfolder.write_status(folder, status)


def _checked_stop(folder: Path, record: runfolder.TestRecord, end: int) -> runfolder.StopCheck:
    """The series so far (shear.raw -> shear.csv) and the stop rule on it, recorded in
    stop_check.json; a failed check never stops the run."""
    try:
        rows = _write_shear_series(folder, record)
        found = runfolder.StopCheck.model_validate(stop_check.check(rows, record.as_dict()))
    except (OSError, ValueError, KeyError) as error:
        found = runfolder.StopCheck(step=end, met=False, reason=f"stop check failed: {error}")
    runfolder.write_stop_check(folder, found)
    return found


def _diagnose(folder: Path, record: runfolder.TestRecord, status: Status) -> list[str]:
    """diagnostics.json of the shear, from the records the stage holds and the files the
    readers read (shearbox.reduction.diagnostics computes, this writes); its warnings, each prefixed
    'UNSTABLE' so that the run's log shows them."""
    try:
        found = diagnostics.diagnose(
            record.as_dict(), status, runfolder.compaction_criteria(folder),
            runfolder.engine_of_test(folder),
            readers.read_stability_files(folder, status))
        # the shear is done or failed here: its diagnostics are always written
        runfolder.write_diagnostics(folder, found)
    except (OSError, ValueError, KeyError) as error:
        return [f"diagnostics failed: {error}"]
    return [f"UNSTABLE: {w}" for w in found["warnings"]]


def _failed(folder: Path, status: Status, kind: ErrorKind, text: str) -> str:
    status.mark_failed("shear", kind, text)
    runfolder.write_status(folder, status)
    return text


def shear(case: Case, test: TestSpec, folder: Path, status: Status, np_ranks: int = 1,
          progress: bool | None = None, position: int = 0) -> tuple[bool, str]:
    """Shear one compacted test in its folder, from its status as read; (finished, what to
    report). Its segments run one engine process each (templates/shear.lmp.j2), each from
    the restart the one before wrote, the stop rule checked between them."""
    record = runfolder.read_test(folder)
    case = case.for_law(test.law)     # the law's own [per_law] keys, where it has them
    plan = deck.shear_plan(case)
    ledger = runfolder.read_segments(folder)
    if ledger is not None and ledger.segments and ledger.np_ranks != np_ranks:
        return False, (f"{folder}: its shear ran on {ledger.np_ranks} MPI rank(s) and resumes "
                       f"exactly only on those: rerun with --np {ledger.np_ranks}")
    ledger = _resume_point(folder, ledger, status, np_ranks)
    status.mark_running("shear")
    runfolder.write_status(folder, status)

    found = runfolder.StopCheck(met=False, reason="the stop rule was never checked")
    ends = plan.segment_ends(after=_last_end(ledger))
    fell_back = False
    while ends:
        end = ends[0]
        started = time.monotonic()
        try:
            result = run_deck(folder, rawfiles.DECKS["shear"], rawfiles.LOGS["shear"], np=np_ranks,
                              total_steps=plan.max_steps, label=f"shear {test.test_id}",
                              position=position, progress=progress,
                              variables=segment_variables(ledger, end), **engine_arguments(case))
        except (KeyboardInterrupt, RunInterrupted):
            # the finished segments are kept (they resume), and so is the time spent
            _added_seconds(status, time.monotonic() - started)
            rows = _write_shear_series(folder, record)
            _failed(folder, status, ErrorKind.interrupted,
                    f"interrupted (shear.csv holds the {len(rows)} rows recorded so far; "
                    "rerun to resume from the last finished segment)")
            return False, "interrupted"
        except (RunError, FileNotFoundError) as error:
            _added_seconds(status, time.monotonic() - started)
            if (isinstance(error, RunError) and ledger.segments and not fell_back
                    and "restart file" in str(error.log_tail)):
                # the last restart was written whole by the checksum, but the engine cannot
                # read it (written to a full disk): once, the segment before it
                dropped = ledger.segments.pop()
                (folder / dropped.restart).unlink(missing_ok=True)
                _cut_back(folder, ledger.segments[-1].sizes if ledger.segments else {})
                runfolder.write_segments(folder, ledger)
                status.warnings.append(f"{dropped.restart} cannot be read: the shear resumed "
                                       "from the segment before")
                fell_back = True
                ends = plan.segment_ends(after=_last_end(ledger))
                continue
            rows = _write_shear_series(folder, record)
            kind = ErrorKind(error.kind) if isinstance(error, RunError) else ErrorKind.engine_missing
            text = _failed(folder, status, kind, f"{error}\n(shear.csv holds the "
                           f"{len(rows)} rows recorded before the failure)")
            _diagnose(folder, record, status)
            return False, text
        _record_segment(folder, ledger, status, end, result.wall_s)
        found = _checked_stop(folder, record, end)
        if found.met and record.shear_stop == "critical_state":
            break
        ends = ends[1:]
    return True, _finished(folder, record, status, found)


def _finished(folder: Path, record: runfolder.TestRecord, status: Status,
              found: runfolder.StopCheck) -> str:
    """The shear's end: what the stop rule found, the final state in place, the restarts
    gone, the status done, then the diagnostics; the notes to report."""
    status.shear_stop = ShearStop(rule=record.shear_stop or "distance", met=bool(found.met),
                                  reason=found.reason)
    notes = []
    if record.shear_stop == "critical_state" and not found.met:
        text = ("hard limit shear.distance_m reached before the stop rule was met: "
                + str(found.reason))
        status.warnings.append(text)
        notes.append(text)
    if (folder / rawfiles.part(rawfiles.SHEARED_DATA)).exists():
        (folder / rawfiles.part(rawfiles.SHEARED_DATA)).replace(folder / rawfiles.SHEARED_DATA)
    for _, path in _restart_files(folder):
        path.unlink()
    status.mark_done("shear")
    runfolder.write_status(folder, status)
    notes += _diagnose(folder, record, status)
    return "; ".join(notes) or "done"
