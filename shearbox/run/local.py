"""The local executor: this machine's cores, ``jobs`` stages at a time (a thread pool),
every stage under its folder's lock
(shearbox.run.stages), so several processes may share one run folder."""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.model.case import Case
from shearbox.storage import locks
from shearbox.run import stages
from shearbox.run.runner import STOP


def cores() -> int:
    """The cores this process may use (its CPU affinity, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):   # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_jobs(np_ranks: int = 1) -> int:
    """Stages run at once when ``--jobs`` is not given: the cores divided by ``--np``."""
    return max(1, cores() // max(1, np_ranks))


class WorkList:
    """The stages still to take, free ones first. Each worker takes the first item whose
    folder nobody holds, so that processes sharing a run folder spread over its tests
    instead of queueing behind each other's locks; when every item left is held
    elsewhere it takes the first one and waits for its lock (then finds it done, or runs
    what the other left). Thread-safe; ``take`` gives (index, item) or None when empty."""

    def __init__(self, items, folder_of):
        self._left = list(enumerate(items))
        self._folder_of = folder_of
        self._lock = threading.Lock()

    def take(self):
        with self._lock:
            if not self._left:
                return None
            for position, (_, item) in enumerate(self._left):
                if locks.is_held(self._folder_of(item)) is None:
                    return self._left.pop(position)
            return self._left.pop(0)


def _run_all(pool: ThreadPoolExecutor, jobs: int, items, folder_of, run, report) -> list:
    """Run ``run(item, slot)`` for every item on ``jobs`` workers that take from one
    WorkList; ``report(outcome)`` as each ends. Returns the outcomes in the items' order."""
    work = WorkList(items, folder_of)
    outcomes: list = [None] * len(items)

    def worker(slot: int) -> None:
        while not STOP.is_set() and (taken := work.take()) is not None:
            index, item = taken
            outcomes[index] = run(item, slot)
            report(outcomes[index])

    for future in [pool.submit(worker, slot) for slot in range(jobs)]:
        study._result(future)
    return [o for o in outcomes if o is not None]


def run_study(case: Case, out_dir: Path, jobs: int | None = None, np_ranks: int = 1,
              progress: bool | None = None, log=print,
              patterns: list[str] | None = None) -> list[study.Outcome]:
    """Pack every specimen (each on the case's packing.np_ranks, whatever cores are free),
    then run every test, ``jobs`` at a time (default: cores // np_ranks). Returns one
    Outcome per specimen and test; never raises for a failed test."""
    out_dir = Path(out_dir)
    jobs = default_jobs(np_ranks) if jobs is None else max(1, jobs)
    outcomes: list[study.Outcome] = []
    specimens, tests = study.select_tests(case, patterns)
    STOP.clear()
    pool = ThreadPoolExecutor(max_workers=jobs)

    def said(kind: str):
        def report(o: study.Outcome) -> None:
            log(f"{'ok  ' if o.ok else 'FAIL'} {kind} {o.name}: "
                f"{o.message.splitlines()[0] if o.message else ''}")
        return report

    try:
        outcomes += _run_all(
            pool, jobs, specimens, lambda s: runfolder.specimen_folder(out_dir, s.specimen_id),
            lambda s, slot: stages.pack(case, s, out_dir, progress, slot, log),
            said("specimen"))
        if STOP.is_set():
            raise KeyboardInterrupt
        outcomes += _run_all(
            pool, jobs, tests, lambda t: runfolder.test_folder(out_dir, t.test_id),
            lambda t, slot: stages.run_test(case, t, out_dir, np_ranks, progress, slot, log),
            said("test"))
    except KeyboardInterrupt:
        # stop every running LAMMPS, let each stage record what it had, then re-raise
        STOP.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return outcomes
