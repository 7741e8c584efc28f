"""The run-folder layer (shearbox.storage.runfolder): each record survives a write and a read, a
folder written by the code before the layer still loads, and a bad file is refused with
the file and the field named."""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import pytest

from shearbox.storage import runfolder
from shearbox.storage.runfolder import ErrorKind, RunFolderError, StageState

RECORD = {
    "test_id": "n300-s1-spring-100kpa", "specimen_id": "n300-s1", "law": "spring",
    "n_particles": 300, "seed": 1, "sigma_pa": 100000.0, "width_m": 0.06,
    "thickness_m": 0.01, "box_height_m": 0.05, "split_height_m": None,
    "velocity_m_s": 0.01, "shear_distance_m": 0.015, "dt_s": 4e-07, "d_min_m": 0.002,
    "d_max_m": 0.004, "d50_m": 0.003, "grain_density_kg_m3": 2650.0, "mu": 0.51,
    "kn_n_per_m": 100000000.0, "ks_n_per_m": 25000000.0, "damping_ratio": 0.215,
    "contact": {"law": "spring", "tangential": "incremental"}, "load_n": 6000.0,
    "record_every_steps": 250, "gravity_m_s2": 9.81, "shear_stop": "critical_state",
    "stop_rule": {"min_distance_m": 0.006, "d50_m": 0.003},
}

#: a status.json as the code before the layer wrote it (free-text error, a warning for
#: the unsettled compaction), as in /root/shearbox-runs/maru2019_cs
OLD_STATUS = {
    "stages": {"compact": "done", "shear": "failed"},
    "error": "shear: lost atoms (2117 -> 2116 atoms): grains left the simulation box "
             "(escaped the shear box, or the run blew up): ERROR: Lost atoms: original 2117 "
             "current 2116\n(shear.csv holds the 12 rows recorded before the failure)",
    "warnings": ["compaction criterion not met within compaction.max_time_s = 0.05 s "
                 "(plate force within 0.01 of sigma W t, plate speed < 0.0001 m/s, KE ratio "
                 "< 0.001); sheared anyway"],
    "wall_s": {"compact": 61.2, "shear": 402.55}, "steps": {"compact": 125000, "shear": 40000},
    "shear_stop": {"rule": "critical_state", "met": False, "reason": "no peak yet"},
}


def test_test_record_round_trip_keeps_the_text(tmp_path):
    runfolder.write_test(tmp_path, RECORD)
    assert json.loads((tmp_path / "test.json").read_text()) == RECORD
    record = runfolder.read_test(tmp_path)
    assert record.as_dict() == RECORD
    assert isinstance(record.as_dict()["n_particles"], int)       # an int stays an int
    runfolder.write_test(tmp_path, record)
    assert json.loads((tmp_path / "test.json").read_text()) == RECORD


def test_an_old_record_keeps_only_its_own_keys_and_gets_the_default_gravity(tmp_path):
    old = {k: v for k, v in RECORD.items() if k not in ("gravity_m_s2", "stop_rule", "shear_stop")}
    old["n_particles"] = 300.0            # a whole float, as older writers may have left it
    (tmp_path / "test.json").write_text(json.dumps(old))
    record = runfolder.read_test(tmp_path)
    assert "gravity_m_s2" not in record.as_dict() and record.gravity == 9.81
    assert record.n_particles == 300 and record.stop_rule is None


def test_split_height_is_kept_when_the_record_is_rebuilt(tmp_path):
    runfolder.write_test(tmp_path, RECORD)
    runfolder.set_split_height(tmp_path, 0.0251)
    runfolder.write_test_keeping_split(tmp_path, RECORD)
    assert runfolder.read_test(tmp_path).split_height_m == 0.0251


def test_split_height_updates_from_threads_are_not_lost(tmp_path):
    runfolder.write_test(tmp_path, RECORD)
    threads = [threading.Thread(target=runfolder.write_test_keeping_split,
                                args=(tmp_path, RECORD)) for _ in range(4)]
    threads.append(threading.Thread(target=runfolder.set_split_height, args=(tmp_path, 0.02)))
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert runfolder.read_test(tmp_path).split_height_m == 0.02
    assert sorted(p.name for p in tmp_path.iterdir()) == ["record.lock", "test.json"]


@pytest.mark.parametrize("change, field", [
    ({"sigma_pa": "100 kPa"}, r"field 'sigma_pa' must be a finite number, found '100 kPa'"),
    ({"n_particles": True}, r"field 'n_particles'"),
    ({"width_m": -0.06}, r"field 'width_m' must be > 0, found -0.06"),
    ({"velocity_m_s": 0}, r"field 'velocity_m_s' must not be 0"),
    ({"d50_m": math.inf}, r"field 'd50_m' must be a finite number"),
])
def test_a_bad_record_names_the_file_and_the_field(tmp_path, change, field):
    (tmp_path / "test.json").write_text(json.dumps({**RECORD, **change}))
    with pytest.raises(RunFolderError, match=rf"{tmp_path / 'test.json'}: {field}"):
        runfolder.read_test(tmp_path)


def test_a_missing_or_broken_record_names_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="test.json not found"):
        runfolder.read_test(tmp_path)
    (tmp_path / "test.json").write_text("[1, 2]")
    with pytest.raises(RunFolderError, match="test.json: expected a JSON object, found list"):
        runfolder.read_test(tmp_path)
    (tmp_path / "test.json").write_text(json.dumps({k: v for k, v in RECORD.items()
                                                    if k not in ("law", "seed")}))
    with pytest.raises(RunFolderError, match="test.json: missing key.s. law, seed"):
        runfolder.read_test(tmp_path)


def test_status_round_trip(tmp_path):
    status = runfolder.read_status(tmp_path, runfolder.TEST_STAGES)
    assert not status.known and status.stages == {"compact": "pending", "shear": "pending"}
    status.mark_running("compact")
    status.wall_s["compact"] = 1.5
    status.compaction_settled = False
    status.mark_failed("compact", ErrorKind.blow_up, "blow-up: NaN/inf")
    runfolder.write_status(tmp_path, status)
    text = json.loads((tmp_path / "status.json").read_text())
    assert text["error"] == {"stage": "compact", "kind": "blow_up", "message": "blow-up: NaN/inf"}
    again = runfolder.read_status(tmp_path, runfolder.TEST_STAGES)
    assert again.known and again.as_dict() == status.as_dict()
    assert again.state("compact") is StageState.failed and again.failed_stages() == ["compact"]
    assert again.stage_error("compact") == "blow-up: NaN/inf" and again.stage_error("shear") == ""
    assert again.error_text() == "compact: blow-up: NaN/inf"


def test_building_again_does_not_write_back_a_status_in_use(tmp_path):
    status = runfolder.ensure_status(tmp_path, runfolder.TEST_STAGES)
    assert status.known is False and (tmp_path / "status.json").exists()
    (tmp_path / "status.json").write_text(json.dumps(OLD_STATUS))   # a stage's update
    before = (tmp_path / "status.json").read_text()
    assert runfolder.ensure_status(tmp_path, runfolder.TEST_STAGES).lost_atoms
    assert (tmp_path / "status.json").read_text() == before        # left alone
    (tmp_path / "status.json").write_text("{")                        # unreadable: replaced
    assert runfolder.ensure_status(tmp_path, ("pack",)).stages == {"pack": "pending"}
    assert runfolder.read_status(tmp_path).known


def test_an_old_free_text_status_loads_with_its_kind_and_settled_flag(tmp_path):
    (tmp_path / "status.json").write_text(json.dumps(OLD_STATUS))
    status = runfolder.read_status(tmp_path)
    assert status.error.stage == "shear" and status.error.kind is ErrorKind.lost_atoms
    assert status.error.message.startswith("lost atoms (2117 -> 2116 atoms)")
    assert status.lost_atoms and status.compaction_settled is False
    assert status.shear_stop.rule == "critical_state" and status.steps["shear"] == 40000
    # written again in the new format, it reads back the same
    runfolder.write_status(tmp_path, status)
    assert runfolder.read_status(tmp_path) == status


@pytest.mark.parametrize("text, stage, kind", [
    ("pack: interrupted", "pack", ErrorKind.interrupted),
    ("compact: LAMMPS error: ERROR: Unrecognized pair style", "compact", ErrorKind.engine_error),
    ("shear: blow-up: NaN/inf in the thermo output", "shear", ErrorKind.blow_up),
    ("pack: not settled: the settling criterion ...", "pack", ErrorKind.not_settled),
    ("pack: LAMMPS engine not found: /x/lmp", "pack", ErrorKind.engine_missing),
    ("specimen n300-s1 is not packed: pack: interrupted", None, ErrorKind.specimen_not_packed),
    ("compact: assembled box does not match the decks", "compact", ErrorKind.other),
    ("something else entirely", None, ErrorKind.other),
])
def test_old_error_texts_map_to_a_kind_once(text, stage, kind):
    status = runfolder.Status.model_validate({"stages": {}, "error": text})
    assert (status.error.stage, status.error.kind) == (stage, kind)
    assert status.error.text() == text           # nothing of the old text is lost


def test_a_settled_old_compaction_and_a_broken_status(tmp_path):
    old = dict(OLD_STATUS, warnings=["shear resumed from shear.restart.4000 (step 4000)"])
    (tmp_path / "status.json").write_text(json.dumps(old))
    assert runfolder.read_status(tmp_path).compaction_settled is True
    (tmp_path / "status.json").write_text('{"stages": {"compact": "do')
    with pytest.warns(UserWarning, match=r"status\.json: unreadable status file \(not valid JSON"):
        status = runfolder.read_status(tmp_path, ("compact",))
    assert not status.known and status.state("compact") is StageState.pending
    (tmp_path / "status.json").write_text(json.dumps({"stages": {"compact": "finished"}}))
    with pytest.warns(UserWarning, match=r"status\.json: unreadable status file \(field 'stages\.compact'"):
        runfolder.read_status(tmp_path)


def test_every_status_of_the_runs_on_disk_loads(tmp_path):
    """The folders the code before the layer wrote (read only: copied to tmp first)."""
    import shutil
    runs = Path("/root/shearbox-runs/maru2019_cs")
    found = sorted(runs.glob("*/*/status.json")) if runs.is_dir() else []
    if not found:
        pytest.skip("no run folder of the earlier code on this machine")
    for path in found:
        copy = tmp_path / path.parent.name
        copy.mkdir(exist_ok=True)
        for name in ("status.json", "test.json"):
            if (path.parent / name).is_file():
                shutil.copy(path.parent / name, copy / name)
        status = runfolder.read_status(copy)
        assert status.known, path
        if (copy / "test.json").exists():
            assert runfolder.read_test(copy).test_id == path.parent.name


def test_diagnostics_round_trip_keeps_nan(tmp_path):
    assert runfolder.read_diagnostics(tmp_path) is None
    data = {"version": 2, "test_id": "t", "law": "spring", "dt_ratio": 0.4,
            "shear_stage": "done", "chatter_share": math.nan,
            "chatter_windows": [{"first_step": 10, "steps": 4, "share": 0.0}],
            "max_overlap_share": 0.01, "energy_ratio": math.inf, "energy_ratio_peak": 3.0,
            "lost_atoms": False, "compaction_settled": True, "compaction_creep_mm_s": 0.0,
            "stable": False, "warnings": ["w"], "notes": [], "limits": {"chatter_share": 0.1}}
    runfolder.write_diagnostics(tmp_path, data)
    assert "NaN" in (tmp_path / "diagnostics.json").read_text()
    back = runfolder.read_diagnostics(tmp_path).as_dict()
    assert math.isnan(back.pop("chatter_share")) and back == {
        k: v for k, v in data.items() if k != "chatter_share"}
    (tmp_path / "diagnostics.json").write_text(json.dumps({"stable": "maybe"}))
    with pytest.raises(RunFolderError, match=r"diagnostics\.json: field 'stable'"):
        runfolder.read_diagnostics(tmp_path)


def test_manifest_study_case_and_stop_check_round_trip(tmp_path):
    manifest = {"shearbox_version": "1.0", "python": "3.11", "platform": "linux",
                "numpy": "1", "jinja2": "3", "pydantic": "2", "engine": "lmp_shearbox",
                "engine_version": None, "case_file": "cases/quick.toml",
                "case_file_sha256": None, "case_sha256": "ab", "parameters_sha256": None,
                "created": "2026-01-01T00:00:00+00:00", "git_revision": "0" * 40,
                "git_dirty": False, "pack_np_ranks": 1}
    runfolder.write_manifest(tmp_path, manifest)
    assert runfolder.read_manifest(tmp_path).model_dump() == manifest
    with pytest.raises(FileNotFoundError, match="no study.json"):
        runfolder.read_study(tmp_path)
    study = {"name": "quick", "case_file": "cases/quick.toml", "case_sha256": "ab",
             "specimens": ["n300-s1"], "tests": [{"test_id": "t", "specimen_id": "n300-s1",
                                                   "law": "spring", "sigma_pa": 1e5}],
             "warnings": []}
    runfolder.write_study(tmp_path, study)
    assert json.loads((tmp_path / "study.json").read_text()) == study
    assert runfolder.read_study(tmp_path).tests[0].law == "spring"
    runfolder.write_study(tmp_path, {"command": ["shearbox", "run", "x.toml"]})
    assert runfolder.read_study(tmp_path).command() == "shearbox run x.toml"
    runfolder.write_case(tmp_path, {"compaction": {"ke_ratio": 1e-3}})
    assert runfolder.read_case_data(tmp_path) == {"compaction": {"ke_ratio": 1e-3}}
    assert runfolder.read_stop_check(tmp_path) is None
    runfolder.write_stop_check(tmp_path, {"step": 5, "rule": "critical_state", "met": True,
                                          "reason": "", "traceback": "kept"})
    found = runfolder.read_stop_check(tmp_path)
    assert found.met and found.step == 5 and found.model_extra == {"traceback": "kept"}


def test_compaction_criteria_come_from_the_run_folders_case(tmp_path):
    folder = tmp_path / "tests" / "t"
    folder.mkdir(parents=True)
    assert runfolder.compaction_criteria(folder) == {}
    runfolder.write_case(tmp_path, {"compaction": {"ke_ratio": 2e-3, "plate_speed_m_s": 1e-3}})
    assert runfolder.compaction_criteria(folder) == {"ke_ratio": 2e-3, "plate_speed_m_s": 1e-3}


def test_analysis_record_round_trip_and_a_bad_one(tmp_path):
    assert runfolder.read_analysis(tmp_path) is None
    runfolder.write_analysis(tmp_path, {"settings": {"window": 0.5}, "command": "shearbox analyze X",
                                        "skipped": []})
    assert runfolder.read_analysis(tmp_path).settings == {"window": 0.5}
    (tmp_path / "analysis.json").write_text(json.dumps({"command": "x"}))
    with pytest.raises(RunFolderError, match=r"analysis\.json: missing key\(s\) settings"):
        runfolder.read_analysis(tmp_path)



def test_a_test_folder_knows_its_run_folders_engine(tmp_path):
    """The diagnostics judge a time step by the law's limit on the engine that ran it
    (shearbox.physics.laws.Law.stable_ratio): the engine comes from the run folder's case."""
    run = tmp_path / "run"
    (run / "tests" / "t1").mkdir(parents=True)
    runfolder.write_case(run, {"engine": {"name": "liggghts"}, "study": {}})
    assert runfolder.engine_name(run) == "liggghts"
    assert runfolder.engine_of_test(run / "tests" / "t1") == "liggghts"
    runfolder.write_case(run, {"study": {}})          # the default engine writes no table
    assert runfolder.engine_of_test(run / "tests" / "t1") == "lammps"
    lone = tmp_path / "lone"
    lone.mkdir()
    assert runfolder.engine_of_test(lone) == "lammps"
