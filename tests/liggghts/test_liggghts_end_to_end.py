"""A tiny study on LIGGGHTS, every stage (pack, compact, shear in segments with the stop
check between them): it writes shear.csv and the rest of the run folder as on LAMMPS, and
shearbox.reduction.analysis reads it."""

from __future__ import annotations

import math
import warnings

import pytest

from shearbox.storage import readers
from shearbox.reduction import analysis
from shearbox.run import study
from shearbox.model.case import TimeStepWarning, parse_case

pytestmark = pytest.mark.liggghts

TINY = {
    "engine": {"name": "liggghts"},
    "study": {"name": "tiny", "sizes": [60], "normal_stresses_pa": [1e5], "laws": ["spring"],
              "seeds": [1]},
    "box": {"width_m": 0.04, "height_m": 0.03},
    "packing": {"fill_fraction": 0.45, "ke_ratio": 1e-3, "min_time_s": 0.005,
                "max_time_s": 0.4, "dt_s": 4e-7},
    "compaction": {"ramp_time_s": 0.001, "min_time_s": 0.002, "max_time_s": 0.004,
                   "window_s": 0.001},
    "shear": {"velocity_m_s": 0.02, "distance_m": 0.0002, "segment_m": 0.0001,
              "stop": "distance"},
    "time": {"dt_s": 4e-7},
    "output": {"record_every_steps": 250},
}


def test_tiny_study_on_liggghts(liggghts_exe, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(TINY, "tiny.toml")
    out = study.build(case, tmp_path / "run")
    (spec,) = case.specimens()
    (test,) = case.tests()
    packed = study.pack_specimen(case, spec, out)
    assert packed.ok, packed.message
    compacted = study.run_compaction(case, test, out)
    assert compacted.ok, compacted.message
    sheared = study.run_shear(case, test, out)
    assert sheared.ok, sheared.message
    folder = out / "tests" / test.test_id
    for name in ("compact.csv", "shear.csv", "compacted.data", "sheared.data", "status.json"):
        assert (folder / name).is_file(), name
    assert "liggghts" in (folder / "in.shear").read_text().lower()
    run = analysis.analyze_run(out)
    (row,) = run.results.to_dict("records")
    assert row["test_id"] == test.test_id
    assert row["disp_reached_mm"] == pytest.approx(0.2, abs=0.01)
    # the plate carries the load it was given (sigma W t), and tau is finite
    assert row["sigma_plate_compacted_kpa"] == pytest.approx(100.0, rel=0.1)
    assert math.isfinite(row["tau_peak_kpa"])
    # the sliding share, from the contact dumps: after the compaction, and at the segment
    # ends of the shear (0.1 and 0.2 mm; this 0.2 mm shear has no critical-state window to
    # average them over, so results.csv has none for the end)
    assert 0.0 <= row["sliding_fraction_compacted"] <= 1.0
    shear = readers.read_series(folder / "shear.csv").frame
    dumped = shear.dropna(subset=["sliding_fraction"])
    assert list(dumped["disp_m"].round(7)) == [1e-4, 2e-4]
    assert ((dumped["sliding_fraction"] > 0) & (dumped["sliding_fraction"] < 1)).all()
    # the report says what LIGGGHTS does not measure
    from shearbox.output import report
    from shearbox.engines import liggghts
    text = report.build_report(out, "shearbox report run").read_text()
    assert liggghts.LIGGGHTS.not_measured in text


def test_the_engine_writes_no_log_into_the_working_directory(liggghts_exe, tmp_path,
                                                              monkeypatch):
    """LIGGGHTS opens log.liggghts in its working directory unless told `-log`, even for
    `-h`: the version probe and a whole study (building it probes the version) leave
    the working directory as it was; every stage's log is its own file in its folder."""
    from shearbox.run.runner import engine_version

    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    assert engine_version(liggghts_exe).startswith("LIGGGHTS (Version")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(TINY, "tiny.toml")
    study.build(case, tmp_path / "run")
    assert list(work.iterdir()) == []
