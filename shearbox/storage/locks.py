"""One lock per stage folder (``DIR/specimens/<id>/stage.lock``, ``DIR/tests/<id>/stage.lock``).

A stage is run only by whoever holds its folder's lock, so several ``shearbox run``
processes, threads or SLURM jobs sharing a run folder never run one stage twice: the
second waits, then finds the stage done (the stage functions skip a finished stage).
The locks are ``flock(2)`` locks (Python's ``fcntl``): the kernel drops them when their
holder exits, however it exits, so a killed run never leaves a stale lock behind. Two
threads of one process exclude each other too (each opens the file itself). On NFS,
Linux maps flock onto the server's byte-range locks (NFSv4, or v3 with lockd).

The lock file holds who has it (pid, host, SLURM job, stage, since), for ``shearbox status``;
its content means nothing once the lock is free.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import socket
import time
from contextlib import contextmanager
from pathlib import Path
from threading import Event

LOCK_NAME = "stage.lock"


class LockWaitStopped(Exception):
    """Waiting for a lock was given up because ``stop`` was set."""


def lock_path(folder: Path) -> Path:
    return Path(folder) / LOCK_NAME


def _holder(stage: str) -> dict:
    return {"pid": os.getpid(), "host": socket.gethostname(), "stage": stage,
            "slurm_job_id": os.environ.get("SLURM_JOB_ID"),
            "since": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "since_epoch": time.time()}


@contextmanager
def stage_lock(folder: Path, stage: str, stop: Event | None = None, poll_s: float = 0.2,
               on_wait=None):
    """Hold ``folder``'s stage lock for the block. Waits while another process or thread
    has it (``on_wait(holder)`` is called once when it has to wait); raises
    LockWaitStopped when ``stop`` is set while waiting."""
    path = lock_path(folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        told = False
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if not told and on_wait is not None:
                    on_wait(read_holder(folder))
                    told = True
                if stop is not None and stop.wait(poll_s):
                    raise LockWaitStopped(str(path))
                if stop is None:
                    time.sleep(poll_s)
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(_holder(stage)) + "\n").encode(), 0)
        yield
    finally:
        os.close(fd)   # releases the lock


def read_holder(folder: Path) -> dict | None:
    try:
        return json.loads(lock_path(folder).read_text() or "null")
    except (OSError, ValueError):
        return None


def is_held(folder: Path) -> dict | None:
    """Who holds ``folder``'s lock now (its holder record, ``{}`` if unreadable), or None
    when nobody does."""
    path = lock_path(folder)
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return read_holder(folder) or {}
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


@contextmanager
def file_lock(path: Path):
    """Hold an exclusive flock on ``path`` (created if missing) for the block, waiting
    for it: for short read-modify-write updates of a shared file."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)
