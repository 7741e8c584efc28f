"""Readers on sound, truncated and corrupt files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shearbox.storage import readers, runfolder
from shearbox.reduction import analysis

from .synthetic import data_text, make_run, series_text, write_test


def test_series_round_trip(tmp_path):
    d = np.linspace(0, 1e-3, 11)
    path = tmp_path / "shear.csv"
    path.write_text(series_text(d, 1000 * d, 0.1 + d, 1e5))
    series = readers.read_series(path)
    assert not series.truncated and series.problems == []
    assert list(series.frame.columns) == list(runfolder.SERIES_COLUMNS)
    assert series.frame["disp_m"].to_numpy() == pytest.approx(d)


def test_cut_off_last_line_is_dropped_and_flagged(tmp_path):
    d = np.linspace(0, 1e-3, 11)
    text = series_text(d, 1000 * d, 0.1 + d, 1e5)
    path = tmp_path / "shear.csv"
    path.write_text(text[:-30])                    # killed while writing the last line
    series = readers.read_series(path)
    assert series.truncated
    assert len(series.frame) == 10
    assert "no newline" in series.problems[0]


def test_short_line_with_newline_and_garbage_rows_are_dropped(tmp_path):
    d = np.linspace(0, 1e-3, 5)
    lines = series_text(d, 1000 * d, 0.1 + d, 1e5).splitlines()
    lines[2] = lines[2][:20]                       # too few fields
    fields = lines[3].split(",")
    fields[5] = "nan-ish"                          # tau_pa not a number
    lines[3] = ",".join(fields)
    path = tmp_path / "shear.csv"
    path.write_text("\n".join(lines) + "\n")
    series = readers.read_series(path)
    assert series.truncated
    assert len(series.frame) == 3
    assert any("line 3" in p for p in series.problems)


def test_header_only_and_missing_columns(tmp_path):
    path = tmp_path / "shear.csv"
    path.write_text("step,time_s,disp_m,tau_pa,plate_y_m\n")
    assert len(readers.read_series(path).frame) == 0
    path.write_text("step,time_s,tau_pa\n1,2,3\n")
    with pytest.raises(runfolder.RunFolderError, match=r"shear\.csv: missing column\(s\) disp_m"):
        readers.read_series(path)
    path.write_text("")
    with pytest.raises(runfolder.RunFolderError, match="empty file"):
        readers.read_series(path)


def test_test_json_errors_name_file_and_field(tmp_path):
    path = tmp_path / "test.json"
    with pytest.raises(FileNotFoundError, match="test.json not found"):
        runfolder.read_test(tmp_path)
    path.write_text('{"test_id": "a", ')
    with pytest.raises(runfolder.RunFolderError, match="not valid JSON"):
        runfolder.read_test(tmp_path)
    meta = write_test(tmp_path / "run", test_id="t", law="spring", n_particles=10, seed=1,
                      sigma_pa=1e5, phi_deg=20, data_files=False)
    bad = dict(meta, sigma_pa="100 kPa")
    path.write_text(json.dumps(bad))
    with pytest.raises(runfolder.RunFolderError, match=r"test\.json: field 'sigma_pa' .*'100 kPa'"):
        runfolder.read_test(tmp_path)
    del bad["sigma_pa"], bad["d50_m"]
    path.write_text(json.dumps(bad))
    with pytest.raises(runfolder.RunFolderError, match="missing key.*sigma_pa, d50_m"):
        runfolder.read_test(tmp_path)


def test_killed_test_gives_a_flagged_partial_curve(tmp_path):
    run = tmp_path / "run"
    write_test(run, test_id="killed", law="spring", n_particles=10, seed=1, sigma_pa=1e5,
               phi_deg=20, stop_at_m=2.5e-3, state="running", cut_last_line=True,
               data_files=False)
    output = readers.read_test_output(run / "tests" / "killed")
    row = analysis.summarize_test(output)
    assert not row["complete"]
    assert "status shear=running" in row["incomplete_reason"]
    assert "reached 2.49 of 5 mm" in row["incomplete_reason"]   # the cut line is lost
    assert "damaged" in row["incomplete_reason"]
    assert row["n_samples"] == 250
    assert row["tau_peak_kpa"] == pytest.approx(100 * math.tan(math.radians(20)), rel=0.03)
    assert math.isnan(row["tau_cv_kpa"])       # the end was never reached
    assert row["strength_state"] == "incomplete"


def test_status_done_but_short_curve_is_still_incomplete(tmp_path):
    run = tmp_path / "run"
    write_test(run, test_id="short", law="spring", n_particles=10, seed=1, sigma_pa=1e5,
               phi_deg=20, stop_at_m=4e-3, data_files=False)
    row = analysis.summarize_test(readers.read_test_output(run / "tests" / "short"))
    assert not row["complete"] and row["incomplete_reason"] == "reached 4 of 5 mm"


def test_corrupt_status_warns_and_counts_as_not_done(tmp_path):
    run = tmp_path / "run"
    write_test(run, test_id="t", law="spring", n_particles=10, seed=1, sigma_pa=1e5,
               phi_deg=20, data_files=False)
    (run / "tests" / "t" / "status.json").write_text('{"stages": {"compact": "do')
    with pytest.warns(UserWarning, match=r"t/status\.json: unreadable status"):
        output = readers.read_test_output(run / "tests" / "t")
    row = analysis.summarize_test(output)
    assert not row["complete"] and "status shear=unknown" in row["incomplete_reason"]


def test_no_shear_csv_yet(tmp_path):
    run = tmp_path / "run"
    write_test(run, test_id="t", law="spring", n_particles=10, seed=1, sigma_pa=1e5,
               phi_deg=20, data_files=False, state="running")
    (run / "tests" / "t" / "shear.csv").unlink()
    row = analysis.summarize_test(readers.read_test_output(run / "tests" / "t"))
    assert not row["complete"] and row["n_samples"] == 0 and math.isnan(row["tau_peak_kpa"])


def test_run_folder_skips_a_broken_test_json_with_a_warning(tmp_path):
    run = tmp_path / "run"
    make_run(run, laws={"spring": 20.0}, sigmas_kpa=(100, 200), seeds=(1,), data_files=False)
    broken = run / "tests" / "spring_n1500_s200_seed1" / "test.json"
    broken.write_text("{")
    with pytest.warns(UserWarning, match="skipped spring_n1500_s200_seed1:.*test.json: not valid"):
        outputs, skipped = readers.read_run_folder(run)
    assert len(outputs) == 1 and len(skipped) == 1
    with pytest.raises(runfolder.RunFolderError, match="not valid JSON"):
        readers.read_run_folder(run, strict=True)
    with pytest.raises(FileNotFoundError, match="no tests/ folder"):
        readers.read_run_folder(tmp_path)


def test_data_file_reader(tmp_path):
    atoms = [(2, 1, 0.003, 0.01, 0.02, 0), (1, 4, 0.004, 0.05, 0.06, -1)]
    path = tmp_path / "x.data"
    path.write_text(data_text(atoms, (0.0, 0.2, 0.0, 0.1)))
    data = readers.read_data_file(path)
    assert list(data.atoms["id"]) == [1, 2]
    first = data.atoms.iloc[0]
    assert first["type"] == 4 and first["diameter_m"] == pytest.approx(0.004)
    assert first["wz_rad_s"] == pytest.approx(0.5)
    x, y = data.unwrapped_xy()
    assert x[0] == pytest.approx(0.05 - 0.2) and y[0] == pytest.approx(0.06)
    assert data.box["xhi"] == pytest.approx(0.2)


def test_data_file_without_image_flags_and_wrong_style(tmp_path):
    path = tmp_path / "x.data"
    path.write_text("title\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n"
                    "1 1 0.003 2650 0.5 0.5 0\n")
    data = readers.read_data_file(path)
    assert data.atoms["ix"].tolist() == [0]
    path.write_text("title\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # atomic\n\n1 1 0.5 0.5 0\n")
    with pytest.raises(runfolder.RunFolderError, match="expected '# sphere'"):
        readers.read_data_file(path)
    path.write_text("title\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n"
                    "1 1 0.003 2650 0.5 0.5 0\n")
    with pytest.raises(runfolder.RunFolderError, match="header says 2 atoms"):
        readers.read_data_file(path)



def test_loop_times_reads_every_run_of_either_engine():
    """The benchmarks' one reader of run times: LAMMPS's and LIGGGHTS's "Loop time"
    lines as the two engines print them, one entry per run (a segmented shear has several)."""
    from shearbox.storage.readers import loop_times
    log = ("Loop time of 42.4729 on 1 procs for 250000 steps with 2141 atoms\n"
           "some thermo line 1 2 3\n"
           "Loop time of 7.75832 on 2 procs for 167000 steps with 563 atoms, finish time "
           "Wed Dec 16 23:43:39 2026\n")
    first, second = loop_times(log)
    assert (first.seconds, first.procs, first.steps, first.atoms) == (42.4729, 1, 250000, 2141)
    assert (second.procs, second.steps, second.atoms) == (2, 167000, 563)
    assert second.atom_steps_per_s == 563 * 167000 / 7.75832
    assert loop_times("Step Time\n 0 0\n") == []
