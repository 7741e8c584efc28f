"""The time a shear has cost is kept when it fails or is interrupted, since the shear
resumes from its last segment and its cost is reported (results.csv, docs/performance.md)."""

from __future__ import annotations

from shearbox.storage import runfolder
from shearbox.run import shear_stage, study


def _compacted_test(case, out):
    test = case.tests()[0]
    folder = out / "tests" / test.test_id
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    status.mark_done("compact")
    runfolder.write_status(folder, status)
    for name in (study.STAGE_OUTPUT["compact"], "compacted.restart"):   # its files, faked
        (folder / name).write_text("fake compacted state\n")
    return test, folder


def test_a_failed_shear_keeps_the_seconds_it_ran(built, fake_engine, monkeypatch):
    case, out = built
    test, folder = _compacted_test(case, out)
    monkeypatch.setenv("FAKE_ENGINE_SECONDS", "1.5")
    monkeypatch.setenv("FAKE_ENGINE_FAIL", "1")
    outcome = study.run_shear(case, test, out, progress=False)
    assert not outcome.ok
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    assert status.state("shear") == "failed"
    assert 1.5 <= status.wall_s["shear"] < 60.0, status.wall_s


def test_a_resumed_shear_adds_its_seconds_to_the_earlier_ones(built, fake_engine, monkeypatch):
    case, out = built
    test, folder = _compacted_test(case, out)
    monkeypatch.setenv("FAKE_ENGINE_SECONDS", "1")
    monkeypatch.setenv("FAKE_ENGINE_FAIL", "1")
    study.run_shear(case, test, out, progress=False)
    first = runfolder.read_status(folder, runfolder.TEST_STAGES).wall_s["shear"]
    # a finished segment as run_shear records it: its restart, checksum and appended files
    restart = folder / "shear.restart.100"
    restart.write_text("fake restart\n")
    (folder / "shear.raw").write_text("# header\n")
    runfolder.write_segments(folder, runfolder.SegmentLedger(np_ranks=1, segments=[
        runfolder.Segment(end_step=100, restart=restart.name,
                          restart_sha256=shear_stage._sha256(restart),
                          sizes={"shear.raw": (folder / "shear.raw").stat().st_size})]))
    study.run_shear(case, test, out, progress=False)
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    assert any("resumed from shear.restart.100" in w for w in status.warnings)
    assert status.wall_s["shear"] >= first + 1.0
