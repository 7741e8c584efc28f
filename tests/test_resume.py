"""A test killed at any point and resumed gives the same files, byte for byte, as one run
without interruption on the same rank count: the compaction (rerun whole) and the shear
(resumed at its last finished segment, every segment a full set-up from its restart).

Real lmp_shearbox runs of a 120-disc case, killed with SIGKILL (nothing is told to the
process, as with a crash or an out-of-memory kill) in the middle of the compaction and in
the middle of two shear segments."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from shearbox.studies.sweep import to_toml

from executors.executor_helpers import tiny_case_dict
from sim_helpers import engine_has_pair

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

TEST_ID = "n120-s1-spring-100kpa"


@pytest.fixture(scope="module")
def case_file(tmp_path_factory) -> Path:
    if not engine_has_pair("gran/distance"):
        pytest.skip("engine has no pair style gran/distance (build lmp_shearbox)")
    raw = tiny_case_dict(stresses=("100 kPa",))
    # six segments, so that kills can fall in the middle of several
    raw["shear"].update(distance_m=0.0012, segment_m=0.0002)
    raw["output"]["record_every_steps"] = 500
    path = tmp_path_factory.mktemp("resume") / "tiny.toml"
    path.write_text(to_toml(raw))
    return path


def _start(case_or_folder: Path, out: Path | None, np_ranks: int) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "shearbox.cli", "run", str(case_or_folder), "--jobs", "1",
           "--np", str(np_ranks), "--no-progress"]
    if out is not None:
        cmd += ["-o", str(out)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)


def _rows(path: Path) -> int:
    if not path.exists():
        return 0
    return sum(1 for line in path.read_text(errors="replace").splitlines()
               if line.strip() and not line.startswith("#"))


def _finished_segments(folder: Path) -> int:
    try:
        return len(json.loads((folder / "segments.json").read_text())["segments"])
    except (OSError, ValueError, KeyError):
        return 0


def _kill_when(proc: subprocess.Popen, ready, what: str) -> None:
    """SIGKILL the run's whole process group (shearbox and LAMMPS) once ``ready()``."""
    deadline = time.monotonic() + 300
    while not ready():
        if proc.poll() is not None:
            pytest.fail(f"the run ended before {what}: {proc.stdout.read()}")
        if time.monotonic() > deadline:
            os.killpg(proc.pid, signal.SIGKILL)
            pytest.fail(f"never reached {what}")
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _finish(proc: subprocess.Popen) -> str:
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    return out


@pytest.mark.parametrize("np_ranks", [1, 2])
def test_a_killed_and_resumed_test_gives_the_uninterrupted_files(case_file, tmp_path, np_ranks):
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    _finish(_start(case_file, whole, np_ranks))

    folder = broken / "tests" / TEST_ID
    # killed in the middle of the compaction (it has recorded rows, not finished)
    proc = _start(case_file, broken, np_ranks)
    _kill_when(proc, lambda: _rows(folder / "compact.raw") > 5
               and not (folder / "compacted.data").exists(), "the middle of the compaction")
    # killed in the middle of the second, then of the fourth shear segment
    for finished in (1, 3):
        proc = _start(broken, None, np_ranks)
        _kill_when(proc, lambda: _finished_segments(folder) == finished
                   and _rows(folder / "shear.segment.raw") > 10,
                   f"the middle of shear segment {finished + 1}")
    _finish(_start(broken, None, np_ranks))

    for name in ("compact.csv", "shear.csv", "diag.local"):
        assert (folder / name).read_bytes() == (whole / "tests" / TEST_ID / name).read_bytes(), name
    status = json.loads((folder / "status.json").read_text())
    assert status["stages"] == {"compact": "done", "shear": "done"}
    assert any("resumed from shear.restart." in w for w in status["warnings"])
    # time runs on across the segments (each starts where the restart left it)
    times = [float(line.split(",")[1]) for line in (folder / "shear.csv").read_text().splitlines()[1:]]
    assert all(b > a for a, b in zip(times, times[1:]))
    # and results.csv says that the shear was resumed (twice: killed in two segments)
    from shearbox.storage import readers
    from shearbox.reduction import analysis
    assert analysis.summarize_test(readers.read_test_output(folder))["shear_resumes"] == 2


def test_a_resume_on_another_rank_count_is_refused(case_file, tmp_path):
    out = tmp_path / "run"
    folder = out / "tests" / TEST_ID
    proc = _start(case_file, out, 1)
    _kill_when(proc, lambda: _finished_segments(folder) >= 1, "a finished shear segment")
    proc = _start(out, None, 2)
    text, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0
    assert "resumes exactly only on those: rerun with --np 1" in text


def test_a_damaged_last_restart_falls_back_to_the_one_before(case_file, tmp_path):
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    _finish(_start(case_file, whole, 1))
    folder = broken / "tests" / TEST_ID
    proc = _start(case_file, broken, 1)
    _kill_when(proc, lambda: _finished_segments(folder) == 3
               and _rows(folder / "shear.segment.raw") > 10, "the middle of shear segment 4")
    ledger = json.loads((folder / "segments.json").read_text())
    last = folder / ledger["segments"][-1]["restart"]
    last.write_bytes(last.read_bytes()[: last.stat().st_size // 2])   # a truncated restart
    out = _finish(_start(broken, None, 1))
    status = json.loads((folder / "status.json").read_text())
    assert any("damaged" in w and last.name in w for w in status["warnings"]), status["warnings"]
    assert (folder / "shear.csv").read_bytes() == (whole / "tests" / TEST_ID / "shear.csv").read_bytes(), out
