"""The batch jobs submitted for a run folder, in ``DIR/slurm.json``: the one place that
reads and writes it.

    {"version": 1,
     "jobs": {"specimens/<id>/pack":    {"job_id": "12", "stage": "pack", "np": 1,
                                         "depends_on": [], "script": ..., "output": ...,
                                         "submitted": ISO time, "previous": ["7"]},
              "tests/<id>/compact":     {...}, "tests/<id>/shear": {...}},
     "cancelled": ["12", ...]}

A key is the stage folder (relative to DIR) and the stage; resubmitting a stage replaces
its entry and keeps the earlier job ids under ``previous``. Updates are made under a
flock on ``DIR/slurm.json.lock``, so submitters sharing a folder do not lose entries.
"""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

from shearbox import paths
from shearbox.storage.locks import file_lock
from shearbox.storage.runfolder import SPECIMENS_DIR, TESTS_DIR

JOBS_FILE = "slurm.json"


def stage_key(kind: str, ident: str, stage: str) -> str:
    """'specimens/<id>/pack' or 'tests/<id>/<stage>'."""
    if kind not in (SPECIMENS_DIR, TESTS_DIR):
        raise ValueError(f"kind must be {SPECIMENS_DIR!r} or {TESTS_DIR!r}, not {kind!r}")
    return f"{kind}/{ident}/{stage}"


def read_jobs(out_dir: Path) -> dict:
    path = Path(out_dir) / JOBS_FILE
    try:
        data = json.loads(path.read_text())
    except (FileNotFoundError, ValueError):
        data = {}
    data.setdefault("version", 1)
    data.setdefault("jobs", {})
    data.setdefault("cancelled", [])
    return data


def _update(out_dir: Path, change) -> dict:
    out_dir = Path(out_dir)
    with file_lock(out_dir / (JOBS_FILE + ".lock")):
        data = read_jobs(out_dir)
        change(data)
        paths.write_atomically(out_dir / JOBS_FILE, json.dumps(data, indent=2) + "\n")
    return data


def record_job(out_dir: Path, key: str, job_id: str, **info) -> None:
    """Record that ``key``'s stage was submitted as job ``job_id``."""
    def change(data):
        old = data["jobs"].get(key)
        previous = []
        if old:
            previous = old.get("previous", []) + [old["job_id"]]
        data["jobs"][key] = {"job_id": str(job_id), **info, "previous": previous,
                             "submitted": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    _update(out_dir, change)


def record_cancelled(out_dir: Path, job_ids: list[str]) -> None:
    def change(data):
        data["cancelled"] = sorted(set(data["cancelled"]) | {str(j) for j in job_ids}, key=lambda j: (len(j), j))
    _update(out_dir, change)


def job_of(out_dir: Path, key: str, data: dict | None = None) -> dict | None:
    """The latest job recorded for ``key``, or None."""
    return (data or read_jobs(out_dir))["jobs"].get(key)
