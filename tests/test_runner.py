"""Runner and study bookkeeping without LAMMPS: diagnoses, a fake engine, the tidy
series, resume rules, build folders and the CLI's one-line errors."""

from __future__ import annotations

import json
import math
import os
import stat
import warnings
from pathlib import Path

import pytest

from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.run import local
from shearbox.model.case import TimeStepWarning, parse_case
from shearbox.cli import main as cli_main
from shearbox.run.runner import RunError, diagnose, run_deck

CLEAN = "LAMMPS (29 Sep 2021)\nStep Time\n 0 0\n 100 1e-4\nLoop time of 1\nTotal wall time: 0:00:01\n"


def test_diagnose_clean_run():
    assert diagnose(CLEAN, 0) is None


def test_diagnose_lost_atoms():
    log = CLEAN.replace("Loop time", "ERROR: Lost atoms: original 532 current 473 (src/thermo.cpp:439)\nLoop")
    text = diagnose(log, 1)
    assert text.startswith("lost atoms (532 -> 473 atoms)")


def test_lost_atoms_without_usable_counts_quotes_none():
    """Debian's LIGGGHTS prints its counts in a wrong format (seen: 'original 222 current
    222' for 563 atoms): equal counts cannot be a loss, so none is quoted."""
    log = CLEAN.replace("Loop time", "ERROR: Lost atoms: original 222 current 222 (./src/thermo.cpp:445)\nLoop")
    text = diagnose(log, 1)
    assert text.startswith("lost atoms: grains left") and "222 ->" not in text


def test_diagnose_error_line():
    log = "ERROR: Unrecognized pair style 'gran/distance' (src/force.cpp:270)\n"
    assert diagnose(log, 1) == "LAMMPS error: " + log.strip()


def test_diagnose_blow_up():
    log = CLEAN.replace(" 100 1e-4", " 100 nan")
    assert diagnose(log, 0).startswith("blow-up: NaN/inf")


def test_diagnose_killed_and_unfinished():
    assert "exited with code -9" in diagnose("Step Time\n 0 0\n", -9)
    assert "stopped before the end" in diagnose("Step Time\n 0 0\n", 0)


def test_each_failure_has_a_kind_the_status_records():
    """The runner names the kind, so no module has to read the diagnosis text."""
    from shearbox.run.runner import failure
    lost = CLEAN.replace("Loop time", "ERROR: Lost atoms: original 532 current 473\nLoop")
    cases = [(lost, 1, "lost_atoms"), ("ERROR: Unrecognized pair style\n", 1, "engine_error"),
             (CLEAN.replace(" 100 1e-4", " 100 nan"), 0, "blow_up"),
             ("Step Time\n 0 0\n", -9, "engine_exit"), ("Step Time\n 0 0\n", 0, "engine_incomplete")]
    for log, code, kind in cases:
        found, text = failure(log, code)
        assert found == kind and text == diagnose(log, code)
        assert runfolder.ErrorKind(found).value == kind      # one of the status's kinds
    assert failure(CLEAN, 0) is None


def fake_engine(tmp_path: Path, body: str) -> Path:
    exe = tmp_path / "fake_lmp"
    exe.write_text("#!/bin/sh\n# args: -in DECK -log LOG -nocite\n" + body)
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    return exe


def test_run_deck_raises_with_diagnosis_and_tail(tmp_path):
    lines = "".join(f"echo 'line {i}' >> \"$4\"\n" for i in range(40))
    exe = fake_engine(tmp_path, lines + "echo 'ERROR: Lost atoms: original 10 current 9' >> \"$4\"\nexit 1\n")
    (tmp_path / "in.x").write_text("")
    with pytest.raises(RunError) as info:
        run_deck(tmp_path, "in.x", "log.x", engine=exe, progress=False)
    err = info.value
    assert err.diagnosis.startswith("lost atoms (10 -> 9 atoms)")
    assert "line 39" in err.log_tail and "line 5\n" not in err.log_tail   # the last 30 lines
    assert len(err.log_tail.splitlines()) == 30


def test_run_deck_success_and_halt(tmp_path):
    exe = fake_engine(tmp_path, "printf 'Step\\n 0 1\\n 500 2\\nFix halt condition for fix-id settle met on step 500 with value 1\\nTotal wall time: 0:00:00\\n' | tee \"$4\"\n")
    result = run_deck(tmp_path, "in.x", "log.x", engine=exe, progress=False)
    assert result.halted_at == 500 and result.last_step == 500


def test_progress_bar_follows_the_step_counter(tmp_path, capsys):
    exe = fake_engine(tmp_path, "printf 'Step\\n 0 1\\n 250 2\\n 500 3\\nTotal wall time: 0:00:00\\n' | tee \"$4\"\n")
    result = run_deck(tmp_path, "in.x", "log.x", engine=exe, progress=True, total_steps=500,
                      label="demo")
    assert result.last_step == 500
    assert "demo" in capsys.readouterr().err


def test_run_refuses_a_missing_engine_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-such-lmp"))
    case = tmp_path / "c.toml"
    case.write_text("")
    code = cli_main(["run", str(case), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "no-such-lmp" in err


def _dump_frame(step: int, rows: list[str]) -> str:
    return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\n"
            "ITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n-0.002 0.002\n"
            "ITEM: ENTRIES c_contact_forces[1] c_contact_forces[2] c_contact_forces[4] c_contact_forces[5]\n"
            + "".join(row + "\n" for row in rows))


def test_liggghts_sliding_shares_count_contacts_at_the_cap_from_the_contact_dump(tmp_path):
    """A LIGGGHTS stage's sliding share comes from its contact dump: per frame, the
    pairs with a normal force are the contacts, those with |f_t| = mu |f_n| slide. By hand:
    frame 1000 has 3 contacts (|f_n| = 5, 10, 2; the fourth pair has no force), one of them
    at the cap (|f_t| = 0.5 * 10 = 5 along x and y: 3, 4); step 2000 is dumped twice (a resumed
    shear): the last counts; the frame cut short by a killed run is left out."""
    from shearbox.io import dumps, rawfiles
    dump = tmp_path / rawfiles.CONTACT_DUMPS["shear"]
    dump.write_text(
        _dump_frame(1000, ["3 4 0.1 0.2", "6 8 3 4", "0 2 0.5 0", "0 0 0 0"])
        + _dump_frame(2000, ["5 0 2.5 0", "0 1 0 0.1"])        # 1 of 2 at the cap
        + _dump_frame(2000, ["5 0 2.5 0", "0 1 0 0.5"])        # resumed: 2 of 2
        + _dump_frame(3000, ["5 0 1 0", "5 0 1 0"])[:-12])     # cut short
    shares = dumps.sliding_shares(dump, mu=0.5)
    assert shares == {1000: pytest.approx(1 / 3), 2000: 1.0}
    # the series takes the share at the dumped steps, NaN between them
    raw = tmp_path / "shear.raw"
    raw.write_text("0 0 0 1 -1 60 61 0.05 1e-7 4 nan\n"
                   "1000 4e-4 4e-6 12 -11 60 62 0.05 2e-7 3 nan\n"
                   "1500 6e-4 6e-6 12 -11 60 62 0.05 2e-7 3 nan\n")
    record = runfolder.TestRecord.model_validate({
        "test_id": "t", "law": "spring", "n_particles": 10, "seed": 1, "sigma_pa": 1e5,
        "width_m": 0.06, "thickness_m": 0.01, "velocity_m_s": 0.01, "shear_distance_m": 1e-3,
        "d50_m": 0.003, "grain_density_kg_m3": 2650, "mu": 0.5})
    source = runfolder.sliding_source(tmp_path, record, "shear")
    rows, _ = runfolder.raw_to_series(raw, record.as_dict(), source)
    shares_in_series = [row[-1] for row in rows]
    assert math.isnan(shares_in_series[0]) and math.isnan(shares_in_series[2])
    assert shares_in_series[1] == pytest.approx(1 / 3)
    # without a dump (LAMMPS): the law's own pair count (gran/distance's spring has one)
    assert runfolder.sliding_source(tmp_path, record, "compact") is True


def test_raw_to_series_drops_a_cut_line_and_computes_stresses(tmp_path):
    raw = tmp_path / "shear.raw"
    raw.write_text("# step time_s disp_m fx_box_n fx_upper_n fy_plate_n fy_bottom_n plate_y_m ke_j contacts sliding_fraction\n"
                   "0 0 0 1.0 -1.0 60 61 0.05 1e-7 400 nan\n"
                   "1000 0.0004 4e-6 12.0 -11.0 60.6 62 0.05 2e-7 390 0.1\n"
                   "2000 0.0008 8e-6 13.0 -1")
    record = {"width_m": 0.06, "thickness_m": 0.01}
    rows, dropped = runfolder.raw_to_series(raw, record, sliding_available=True)
    assert dropped == 1 and len(rows) == 2
    cols = dict(zip(runfolder.SERIES_COLUMNS, rows[1]))
    assert cols["tau_pa"] == pytest.approx(12.0 / 6e-4)
    assert cols["sigma_plate_pa"] == pytest.approx(60.6 / 6e-4)
    assert cols["sliding_fraction"] == 0.1
    rows, _ = runfolder.raw_to_series(raw, record, sliding_available=False)
    assert math.isnan(rows[1][-1])
    out = tmp_path / "shear.csv"
    runfolder.write_series(rows, out)
    assert out.read_text().splitlines()[0] == ",".join(runfolder.SERIES_COLUMNS)


SMALL = {"study": {"sizes": [120], "normal_stresses_pa": [1e5], "laws": ["spring"]},
         "box": {"width_m": 0.04, "height_m": 0.05}, "time": {"dt_s": 4e-7},
         "packing": {"dt_s": 2e-7}, "shear": {"velocity_m_s": 0.01, "distance_m": 0.0005, "stop": "distance"}}


def small_case(source="small.toml", **changes):
    raw = json.loads(json.dumps(SMALL))
    for table, values in changes.items():
        raw.setdefault(table, {}).update(values)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, source)


def test_build_writes_the_run_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    case = small_case()
    out = study.build(case, tmp_path / "run")
    spec = out / "specimens" / "n120-s1"
    test = out / "tests" / "n120-s1-spring-100kpa"
    for f in ("in.pack", "initial.data", "status.json", "manifest.json"):
        assert (spec / f).exists(), f
    for f in ("in.compact", "in.shear", "test.json", "status.json", "manifest.json"):
        assert (test / f).exists(), f
    record = runfolder.read_test(test).as_dict()
    assert set(runfolder.TestRecord.model_fields) <= set(record)
    assert record["sigma_pa"] == 1e5 and record["contact"]["law"] == "spring"
    man = runfolder.read_manifest(test)
    assert len(man.parameters_sha256) == 64 and man.shearbox_version
    assert runfolder.read_study(out).tests[0].test_id == test.name
    status = runfolder.read_status(test)
    assert status.stages == {"compact": "pending", "shear": "pending"}
    # the resolved case reloads as the same case
    assert study.load_run_folder(out).digest() == case.digest()


def test_rebuild_keeps_results_and_other_study_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    out = study.build(small_case(), tmp_path / "run")
    folder = out / "tests" / "n120-s1-spring-100kpa"
    status = runfolder.read_status(folder, runfolder.TEST_STAGES)
    status.mark_done("compact")
    runfolder.write_status(folder, status)
    (folder / "compacted.data").write_text("x")
    (folder / "compacted.restart").write_text("x")
    (folder / "in.compact").write_text("the deck that was run")
    study.build(small_case(), out)
    again = runfolder.read_status(folder, runfolder.TEST_STAGES)
    assert again.state("compact") == "done"
    assert (folder / "in.compact").read_text() == "the deck that was run"   # kept
    assert "fix             shear_move" in (folder / "in.shear").read_text()   # rewritten
    with pytest.raises(study.StudyError, match="another study"):
        study.build(small_case(shear={"distance_m": 0.001}), out)


def _mark_packed(folder: Path, text: str, np_ranks: int | None = 1) -> None:
    """A specimen packed (as pack_specimen records it: done, on ``np_ranks`` ranks)."""
    (folder / "packed.data").write_text(text)
    status = runfolder.read_status(folder, runfolder.SPECIMEN_STAGES)
    status.mark_done("pack")
    if np_ranks is None:
        status.np_ranks.pop("pack", None)
    else:
        status.np_ranks["pack"] = np_ranks
    runfolder.write_status(folder, status)


def test_a_specimen_packed_on_another_rank_count_is_not_taken_over(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    first = study.build(small_case("first.toml", study={"name": "first"}), tmp_path / "first")
    _mark_packed(first / "specimens" / "n120-s1", "packed on two ranks", np_ranks=2)
    case = small_case("second.toml", study={"name": "second"})
    second = study.build(case, tmp_path / "second")
    lines = study.adopt_specimens(case, second, first)
    assert len(lines) == 1 and "rank count" in lines[0] and "(2, this case packs on 1)" in lines[0]
    assert not (second / "specimens" / "n120-s1" / "packed.data").exists()
    # a specimen packed before the ranks were recorded: read from log.pack's processor grid
    _mark_packed(first / "specimens" / "n120-s1", "packed on one rank", np_ranks=None)
    (first / "specimens" / "n120-s1" / "log.pack").write_text(
        "  1 by 1 by 1 MPI processor grid\n")
    assert runfolder.packed_ranks(first / "specimens" / "n120-s1") == 1
    assert "packed specimen taken" in " ".join(study.adopt_specimens(case, second, first))


def test_packed_specimens_are_taken_over_only_from_an_equal_packing(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    # a first study (another name, loads and shear: none of that enters the packing)
    first = study.build(small_case("first.toml", study={"name": "first"}), tmp_path / "first")
    _mark_packed(first / "specimens" / "n120-s1", "the packed state")
    case = small_case("second.toml", study={"name": "second", "normal_stresses_pa": [2e5]},
                      shear={"distance_m": 0.001})
    second = study.build(case, tmp_path / "second")
    mine = second / "specimens" / "n120-s1"
    assert "packed specimen taken" in " ".join(study.adopt_specimens(case, second, first))
    assert (mine / "packed.data").read_text() == "the packed state"
    assert study.stage_done(mine, runfolder.read_status(mine, runfolder.SPECIMEN_STAGES), "pack")
    assert study.adopt_specimens(case, second, first) == []      # already packed here
    # another packing (other grain density): refused, nothing copied
    other = small_case("third.toml", study={"name": "third"}, particles={"density_kg_m3": 2000.0})
    third = study.build(other, tmp_path / "third")
    lines = study.adopt_specimens(other, third, first)
    assert len(lines) == 1 and "in.pack" in lines[0] and "will pack" in lines[0]
    assert not (third / "specimens" / "n120-s1" / "packed.data").exists()
    with pytest.raises(study.StudyError, match="not a run folder"):
        study.adopt_specimens(other, third, tmp_path / "nowhere")


def test_two_processes_taking_the_same_specimen_over_copy_it_once(tmp_path, monkeypatch):
    """Two sweeps or runs started on one folder with --specimens-from adopt under the
    specimen's lock: one takes it over, the other finds it packed and says nothing."""
    import threading

    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    first = study.build(small_case("first.toml", study={"name": "first"}), tmp_path / "first")
    _mark_packed(first / "specimens" / "n120-s1", "the packed state " * 100000)   # 1.7 MB
    case = small_case("second.toml", study={"name": "second"})
    second = study.build(case, tmp_path / "second")
    found, errors = [], []

    def adopt():
        try:
            found.append(study.adopt_specimens(case, second, first))
        except Exception as error:          # noqa: BLE001 - the test reports it
            errors.append(error)

    threads = [threading.Thread(target=adopt) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, errors
    assert sorted(len(lines) for lines in found) == [0, 0, 0, 1], found
    assert (second / "specimens" / "n120-s1" / "packed.data").read_text().startswith("the packed state")


def test_a_specimen_packed_by_a_deck_with_a_known_no_op_line_is_taken_over(tmp_path, monkeypatch):
    """Earlier versions wrote ``fix flat all enforce2d`` into in.pack; it changed nothing
    (byte-identical packed.data, tests/golden/CHANGES.md), so such a specimen is this
    version's. Any other extra line still makes the packing another one."""
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    old = study.build(small_case("old.toml", study={"name": "old"}), tmp_path / "old")
    theirs = old / "specimens" / "n120-s1"
    _mark_packed(theirs, "packed by the older deck")
    deck = (theirs / "in.pack").read_text().splitlines()
    at = next(i for i, line in enumerate(deck) if line.startswith("compute"))
    (theirs / "in.pack").write_text("\n".join(deck[:at] + ["fix             flat all enforce2d"]
                                              + deck[at:]) + "\n")
    case = small_case("new.toml", study={"name": "new"})
    new = study.build(case, tmp_path / "new")
    assert "packed specimen taken" in " ".join(study.adopt_specimens(case, new, old))
    # an extra line that does act: refused
    _mark_packed(theirs, "packed with a viscous fix")
    (theirs / "in.pack").write_text("\n".join(deck[:at] + ["fix             drag grains viscous 0.1"]
                                              + deck[at:]) + "\n")
    other = study.build(case, tmp_path / "other")
    lines = study.adopt_specimens(case, other, old)
    assert len(lines) == 1 and "in.pack" in lines[0] and "will pack" in lines[0]


def test_a_specimen_poured_on_the_other_engine_is_taken_over_when_the_pour_is_the_same(
        tmp_path, monkeypatch):
    """The cross-engine check shears LAMMPS's packed specimens on LIGGGHTS: the two
    in.pack decks cannot be equal, so the pour's numbers (and initial.data) are compared,
    and the line names the engine that packed it."""
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    monkeypatch.setenv("SHEARBOX_LIGGGHTS", str(tmp_path / "no-liggghts"))
    lammps = study.build(small_case("a.toml", study={"name": "a"}), tmp_path / "lammps")
    _mark_packed(lammps / "specimens" / "n120-s1", "packed on LAMMPS")
    on_liggghts = small_case("b.toml", study={"name": "b"}, engine={"name": "liggghts"})
    target = study.build(on_liggghts, tmp_path / "liggghts")
    mine = target / "specimens" / "n120-s1"
    assert (mine / "in.pack").read_text() != (lammps / "specimens" / "n120-s1" / "in.pack").read_text()
    (line,) = study.adopt_specimens(on_liggghts, target, lammps)
    assert "taken" in line and "(packed on lammps)" in line
    assert (mine / "packed.data").read_text() == "packed on LAMMPS"
    # another pour (a longer settling time) on the other engine: refused, nothing copied
    slower = small_case("c.toml", study={"name": "c"}, engine={"name": "liggghts"},
                        packing={"min_time_s": 0.5})
    refused = study.build(slower, tmp_path / "refused")
    (line,) = study.adopt_specimens(slower, refused, lammps)
    assert "the pour's numbers (packed on lammps)" in line and "will pack" in line
    assert not (refused / "specimens" / "n120-s1" / "packed.data").exists()


def test_a_stage_is_done_only_with_its_output(tmp_path):
    status = runfolder.Status(stages={"compact": "done", "shear": "done"})
    assert not study.stage_done(tmp_path, status, "compact")
    (tmp_path / "compacted.data").write_text("x")
    assert not study.stage_done(tmp_path, status, "compact")     # restart missing too
    (tmp_path / "compacted.restart").write_text("x")
    assert study.stage_done(tmp_path, status, "compact")
    status.mark_running("compact")
    assert not study.stage_done(tmp_path, status, "compact")
    assert not study.stage_done(tmp_path, status, "shear")


def test_failed_engine_fails_the_test_not_the_study(tmp_path, monkeypatch):
    exe = fake_engine(tmp_path, "echo 'ERROR: Unrecognized pair style' > \"$4\"\nexit 1\n")
    monkeypatch.setenv("SHEARBOX_LMP", str(exe))
    case = small_case(study={"normal_stresses_pa": [1e5, 2e5]})
    out = study.build(case, tmp_path / "run")
    outcomes = local.run_study(case, out, jobs=2, progress=False, log=lambda *_: None)
    assert [o.ok for o in outcomes] == [False, False, False]
    spec = runfolder.read_status(out / "specimens" / "n120-s1")
    assert spec.state("pack") == "failed" and "Unrecognized pair style" in spec.error.message
    assert spec.error.kind == runfolder.ErrorKind.engine_error and spec.error.stage == "pack"
    for t in case.tests():
        status = runfolder.read_status(out / "tests" / t.test_id)
        assert status.error.kind == runfolder.ErrorKind.specimen_not_packed
        assert "not packed" in status.error.message


def test_a_missing_liggghts_is_named_with_its_variable_when_its_stage_runs(tmp_path, monkeypatch):
    """A LIGGGHTS case whose binary is gone when a stage runs (`shearbox stage`, what a
    SLURM job runs, checks nothing before): the failed stage names LIGGGHTS and
    $SHEARBOX_LIGGGHTS, not the LAMMPS engine or its variable."""
    missing = tmp_path / "no-liggghts"
    monkeypatch.setenv("SHEARBOX_LIGGGHTS", str(missing))
    case = small_case(engine={"name": "liggghts"})
    out = study.build(case, tmp_path / "run")
    local.run_study(case, out, jobs=1, progress=False, log=lambda *_: None)
    error = runfolder.read_status(out / "specimens" / "n120-s1").error
    assert error.kind == runfolder.ErrorKind.engine_missing
    assert error.message.startswith(f"LIGGGHTS engine (liggghts) not found: {missing} (")
    assert "$SHEARBOX_LIGGGHTS" in error.message
    assert "LAMMPS" not in error.message and "SHEARBOX_LMP" not in error.message


def test_cli_refuses_a_bad_case_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[box]\nwidth_m = '20 kPa'\n")
    code = cli_main(["build", str(bad), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert str(bad) in err and "box.width_m" in err and "20 kPa" in err


def test_only_the_selected_tests_and_their_specimens_run(tmp_path):
    case = small_case(study={"normal_stresses_pa": [1e5, 2e5], "seeds": [1, 2]})
    specimens, tests = study.select_tests(case, ["n120-s2-*-200kpa"])
    assert [t.test_id for t in tests] == ["n120-s2-spring-200kpa"]
    assert [s.specimen_id for s in specimens] == ["n120-s2"]
    specimens, tests = study.select_tests(case, None)
    assert len(tests) == 4 and len(specimens) == 2
    with pytest.raises(study.StudyError, match="'n999-\\*' matches none"):
        study.select_tests(case, ["n999-*"])


def test_ctrl_c_stops_a_running_study_at_once(tmp_path, monkeypatch):
    """A SIGINT while LAMMPS runs stops the run within seconds (not when LAMMPS would have
    ended) and leaves the stage marked interrupted."""
    import signal
    import subprocess
    import sys
    import time

    exe = fake_engine(tmp_path, 'if [ "$1" = "-h" ]; then echo "LAMMPS (fake)"; exit 0; fi\nsleep 60\n')
    case_file = tmp_path / "small.toml"
    from shearbox.studies.sweep import to_toml
    case_file.write_text(to_toml(SMALL))
    env = {**os.environ, "SHEARBOX_LMP": str(exe)}
    # a shell starts background jobs with SIGINT ignored, and a child inherits that (Python
    # then never turns SIGINT into KeyboardInterrupt): give the run the terminal's default
    proc = subprocess.Popen([sys.executable, "-m", "shearbox.cli", "run", str(case_file),
                             "-o", str(tmp_path / "run"), "--no-progress"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    status = tmp_path / "run" / "specimens" / "n120-s1" / "status.json"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not (
            status.exists() and '"running"' in status.read_text()):
        time.sleep(0.1)
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=20)
    assert time.monotonic() - start < 10, out
    assert proc.returncode == 130, out
    assert "interrupted" in out
    written = runfolder.read_status(status.parent)
    assert written.state("pack") == "failed"
    assert written.error.kind == runfolder.ErrorKind.interrupted
