"""The local executor: this machine's cores, ``jobs`` stages at a time (a thread pool,
as ``shearbox.study.run_study``), every stage under its folder's lock
(shearbox.executors.stages), so several processes may share one run folder."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from shearbox import runfolder, study
from shearbox.case import Case
from shearbox.executors import stages
from shearbox.runner import STOP


def cores() -> int:
    """The cores this process may use (its CPU affinity, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):   # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_jobs(np_ranks: int = 1) -> int:
    """Stages run at once when ``--jobs`` is not given: the cores divided by ``--np``."""
    return max(1, cores() // max(1, np_ranks))


def run_study(case: Case, out_dir: Path, jobs: int | None = None, np_ranks: int = 1,
              progress: bool | None = None, log=print, patterns: list[str] | None = None,
              pack_np: int | None = None) -> list[study.Outcome]:
    """Pack every specimen, then run every test, ``jobs`` at a time (default: cores //
    np_ranks). With fewer specimens to pack than job slots each packing run gets the spare
    cores, unless ``pack_np`` fixes its ranks. Returns one Outcome per specimen and test;
    never raises for a failed test."""
    out_dir = Path(out_dir)
    jobs = default_jobs(np_ranks) if jobs is None else max(1, jobs)
    outcomes: list[study.Outcome] = []
    specimens, tests = study.select_tests(case, patterns)
    pending = [s for s in specimens
               if not study.stage_done(stages.specimen_folder(out_dir, s.specimen_id),
                                       runfolder.read_status(stages.specimen_folder(out_dir, s.specimen_id),
                                                         study.SPECIMEN_STAGES), "pack")]
    if pack_np is None:
        pack_np = np_ranks * max(1, jobs // max(1, len(pending))) if pending else np_ranks
    STOP.clear()
    pool = ThreadPoolExecutor(max_workers=jobs)
    try:
        futures = [pool.submit(stages.pack, case, s, out_dir, pack_np, progress, i % jobs, log)
                   for i, s in enumerate(specimens)]
        for f in futures:
            o = study._result(f)
            outcomes.append(o)
            log(f"{'ok  ' if o.ok else 'FAIL'} specimen {o.name}: "
                f"{o.message.splitlines()[0] if o.message else ''}")
        if STOP.is_set():
            raise KeyboardInterrupt
        futures = [pool.submit(stages.run_test, case, t, out_dir, np_ranks, progress, i % jobs, log)
                   for i, t in enumerate(tests)]
        for f in futures:
            o = study._result(f)
            outcomes.append(o)
            first = o.message.splitlines()[0] if o.message else ""
            log(f"{'ok  ' if o.ok else 'FAIL'} test {o.name}: {first}")
    except KeyboardInterrupt:
        # stop every running LAMMPS, let each stage record what it had, then re-raise
        STOP.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return outcomes
