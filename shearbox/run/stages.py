"""The library's stage functions (shearbox.run.study), each run under its folder's lock.

This is the only place an executor starts a stage: ``pack`` (one specimen), ``compact``
and ``shear`` (one test), and ``run_test`` (both, as ``study.run_test``). The stage functions
skip a stage that is done, so whoever waited for the lock finds the work finished and
returns at once; nothing here changes what a stage does.
"""

from __future__ import annotations

from pathlib import Path

from shearbox.run import study
from shearbox.model.case import Case, SpecimenSpec, TestSpec
from shearbox.storage.locks import LockWaitStopped, stage_lock
from shearbox.storage.runfolder import specimen_folder, test_folder
from shearbox.run.runner import STOP


def _locked(folder: Path, stage: str, name: str, call, log=None) -> study.Outcome:
    def waiting(holder):
        if log is not None:
            who = (f"pid {holder.get('pid')} on {holder.get('host')}" if holder else "another process")
            log(f"wait {stage} {name}: its folder is locked by {who}")
    try:
        with stage_lock(folder, stage, stop=STOP, on_wait=waiting):
            return call()
    except LockWaitStopped:
        return study.Outcome(name, False, "interrupted (while waiting for the folder's lock)")


def pack(case: Case, spec: SpecimenSpec, out_dir: Path,
         progress: bool | None = None, position: int = 0, log=None) -> study.Outcome:
    folder = specimen_folder(out_dir, spec.specimen_id)
    return _locked(folder, "pack", spec.specimen_id,
                   lambda: study.pack_specimen(case, spec, Path(out_dir), progress, position),
                   log)


def compact(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
            progress: bool | None = None, position: int = 0, log=None) -> study.Outcome:
    folder = test_folder(out_dir, test.test_id)
    return _locked(folder, "compact", test.test_id,
                   lambda: study.run_compaction(case, test, Path(out_dir), np_ranks, progress, position),
                   log)


def shear(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
          progress: bool | None = None, position: int = 0, log=None) -> study.Outcome:
    folder = test_folder(out_dir, test.test_id)
    return _locked(folder, "shear", test.test_id,
                   lambda: study.run_shear(case, test, Path(out_dir), np_ranks, progress, position),
                   log)


def run_test(case: Case, test: TestSpec, out_dir: Path, np_ranks: int = 1,
             progress: bool | None = None, position: int = 0, log=None) -> study.Outcome:
    """Compaction then shear of one test, the lock held over both (study.run_test)."""
    folder = test_folder(out_dir, test.test_id)
    return _locked(folder, "compact+shear", test.test_id,
                   lambda: study.run_test(case, test, Path(out_dir), np_ranks, progress, position),
                   log)
