"""A run folder shared by several processes or threads: every stage runs once."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time

import warnings
from pathlib import Path

from executor_helpers import small_case_dict
from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.model.case import TimeStepWarning, parse_case
from shearbox.storage import locks
from shearbox.run import overview, stages


def test_lock_excludes_threads_of_one_process(tmp_path):
    inside, most = [0], [0]
    guard = threading.Lock()

    def work():
        with locks.stage_lock(tmp_path, "pack"):
            with guard:
                inside[0] += 1
                most[0] = max(most[0], inside[0])
            time.sleep(0.05)
            with guard:
                inside[0] -= 1

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert most[0] == 1
    assert locks.is_held(tmp_path) is None


def test_two_processes_pack_a_specimen_once(built, fake_engine):
    case, out = built
    spec = case.specimens()[0]
    cmd = [sys.executable, "-m", "shearbox.cli", "stage", str(out), "--specimen", spec.specimen_id]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for _ in range(2)]
    texts = [p.communicate(timeout=120)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], texts
    assert len(fake_engine.read_text().splitlines()) == 1, fake_engine.read_text()
    assert sum("already packed" in t for t in texts) == 1, texts
    status = runfolder.read_status(out / "specimens" / spec.specimen_id, runfolder.SPECIMEN_STAGES)
    assert status.state("pack") == "done"


def test_threads_sharing_a_folder_pack_once(built, fake_engine):
    case, out = built
    spec = case.specimens()[0]
    results = []
    threads = [threading.Thread(target=lambda: results.append(stages.pack(case, spec, out)))
               for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(o.ok for o in results)
    assert len(fake_engine.read_text().splitlines()) == 1


def test_status_sees_a_running_stage_and_an_interrupted_one(built, fake_engine, monkeypatch):
    case, out = built
    spec = case.specimens()[0]
    monkeypatch.setenv("FAKE_ENGINE_SECONDS", "4")
    proc = subprocess.Popen([sys.executable, "-m", "shearbox.cli", "stage", str(out),
                             "--specimen", spec.specimen_id],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            rows = {(r.ident, r.stage): r for r in overview.stage_rows(out)}
            if rows[(spec.specimen_id, "pack")].job:   # running, and its holder recorded
                break
            time.sleep(0.1)
        row = rows[(spec.specimen_id, "pack")]
        assert row.state == "running" and row.job == f"pid {proc.pid}@{os.uname().nodename}", row
        assert rows[(case.tests()[0].test_id, "compact")].state == "pending"
    finally:
        proc.wait(timeout=60)
    rows = {(r.ident, r.stage): r for r in overview.stage_rows(out)}
    assert rows[(spec.specimen_id, "pack")].state == "done"
    # a stage marked running that nobody holds was interrupted (a killed process)
    test = case.tests()[0]
    folder = out / "tests" / test.test_id
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    status.mark_running("compact")
    runfolder.write_status(folder, status)
    row = next(r for r in overview.stage_rows(out) if r.ident == test.test_id and r.stage == "compact")
    assert row.state == "failed" and "interrupted" in row.diagnosis


def test_status_command_prints_the_table(built, fake_engine, capsys):
    from shearbox import cli

    case, out = built
    monkey_fail = {"FAKE_ENGINE_FAIL": "1"}
    os.environ.update(monkey_fail)
    try:
        assert cli.main(["stage", str(out), "--specimen", case.specimens()[0].specimen_id]) == 1
    finally:
        os.environ.pop("FAKE_ENGINE_FAIL")
    capsys.readouterr()
    assert cli.main(["status", str(out)]) == 1     # a failed stage: exit status 1
    text = capsys.readouterr().out
    line = next(l for l in text.splitlines() if " pack " in l)
    assert "failed" in line and "fake failure" in line, text
    assert "3 pending" not in text and "4 pending" in text, text


def test_watch_returns_once_nothing_is_queued_or_running(built, capsys):
    from shearbox import cli

    case, out = built
    assert cli.main(["status", str(out), "--watch", "0.1"]) == 0
    assert "5 stages: 5 pending" in capsys.readouterr().out
    assert cli.main(["cancel", str(out)]) == 0
    assert "nothing was submitted" in capsys.readouterr().out


def test_status_says_how_far_a_shear_got_and_how_it_ended(built):
    """A running shear's row gives its displacement at the last stop check (step x dt x V)
    and what the rule still misses; a finished one its length and how it stopped."""
    case, out = built
    test = case.tests()[0]
    folder = out / "tests" / test.test_id
    record = runfolder.read_test(folder)
    runfolder.write_test(folder, record.model_copy(update={"shear_stop": "critical_state"}))
    record = runfolder.read_test(folder)
    mm_per_step = record.dt_s * record.velocity_m_s * 1e3
    step = int(round(2.5 / mm_per_step))                       # 2.5 mm
    runfolder.write_stop_check(folder, {"step": step, "rule": "critical_state", "met": False,
                                        "reason": "no complete critical-state window yet"})
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    text = overview.shear_progress(folder, status, running=True)
    assert text == (f"at 2.5 of {record.shear_distance_m * 1e3:g} mm; stop rule not yet: "
                    "no complete critical-state window yet"), text
    status.steps["shear"] = 4 * step                           # 10 mm
    status.shear_stop = runfolder.ShearStop(rule="critical_state", met=True, reason="stop rule met")
    assert overview.shear_progress(folder, status, running=False) == "stopped at 10.0 mm: stop rule met"
    status.shear_stop = runfolder.ShearStop(rule="critical_state", met=False, reason="a new maximum")
    assert overview.shear_progress(folder, status, running=False).endswith("the hard limit, stop rule not met")


def test_a_second_process_takes_a_stage_nobody_holds_instead_of_waiting(tmp_path, fake_engine,
                                                                        monkeypatch):
    """Two `shearbox run` processes on one folder spread over its stages: the second one,
    started while the first holds specimen 1's packing, packs specimen 2 rather than
    queueing behind the first one's lock, and each is packed once. The tests use the same
    work list (shearbox.run.local.WorkList); the fake engine only packs."""
    raw = small_case_dict()
    raw["study"]["seeds"] = [1, 2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, str(tmp_path / "two.toml"))
    out = study.build(case, tmp_path / "run")
    first_pack, second_pack = (out / "specimens" / s.specimen_id for s in case.specimens())
    release = tmp_path / "release"          # every packing lasts until this file exists
    monkeypatch.setenv("FAKE_ENGINE_SECONDS", "0")
    monkeypatch.setenv("FAKE_ENGINE_RELEASE", str(release))
    cmd = [sys.executable, "-m", "shearbox.cli", "run", str(out), "--jobs", "1", "--no-progress"]

    def until_held(folder):
        deadline = time.monotonic() + 90
        while locks.is_held(folder) is None and time.monotonic() < deadline:
            time.sleep(0.05)
        return locks.is_held(folder) is not None

    first = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    second = None
    try:
        assert until_held(first_pack), "the first process never took specimen 1"
        second = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        # while the first still holds specimen 1, the second must take specimen 2
        assert until_held(second_pack), "the second process did not take specimen 2"
    finally:
        release.touch()
    texts = [p.communicate(timeout=120)[0] for p in (first, second)]
    # (after the release either may still wait for the other's specimen: nothing free is
    # left to it then; what shows the scheduling is that the second held specimen 2 while
    # the first could not yet have let specimen 1 go)
    runs = [line.split() for line in fake_engine.read_text().splitlines()]
    packed_by = {Path(folder).name: pid for folder, deck, pid in runs if deck == "in.pack"}
    assert set(packed_by) == {first_pack.name, second_pack.name}, runs   # each packed once
    assert len([r for r in runs if r[1] == "in.pack"]) == 2, runs
    assert packed_by[first_pack.name] != packed_by[second_pack.name], runs


def test_the_work_list_gives_free_items_first_and_a_held_one_last(tmp_path):
    from shearbox.run.local import WorkList

    folders = [tmp_path / name for name in ("a", "b", "c")]
    for folder in folders:
        folder.mkdir()
    work = WorkList(folders, lambda folder: folder)
    with locks.stage_lock(folders[0], "pack"):          # held by someone else
        assert work.take() == (1, folders[1])
        assert work.take() == (2, folders[2])
        assert work.take() == (0, folders[0])            # only held ones left: wait for it
    assert work.take() is None
