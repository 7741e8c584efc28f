"""shearbox.reduction.diagnostics without LAMMPS: the dump window schedule, the dump reader, the
reduction of frames and of a test folder."""

import json
import math
import re

import numpy as np
import pandas as pd
import pytest

from shearbox.io import dumps
from shearbox.physics import laws
from shearbox.storage import runfolder
from shearbox.reduction import diagnostics, stability
from shearbox.run import deck


def diag_lines(law, max_steps, **kw):
    """The deck lines of the diagnostics window (templates/diagnostics.lmp.j2) of a law."""
    text = deck.render("diagnostics.lmp.j2", {**deck.diagnostics_context(max_steps, **kw),
                                              "gran_distance": laws.law(law).gran_distance})
    return [line for line in text.splitlines() if line.strip()]


def _schedule(lines, last_step):
    """The dump steps LAMMPS would write, by evaluating the deck's variables here
    (LAMMPS: no dump at the run's setup; then every value the variable returns)."""
    text = "\n".join(lines)
    inside = re.search(r"variable\s+diag_in equal (.+)", text).group(1)
    nxt = re.search(r'variable\s+diag_next equal "(.+)"', text).group(1)
    to_py = lambda expr, step: eval(expr.replace("floor", "math.floor").replace("step", str(step))
                                    .replace("&&", " and "), {"math": math})
    steps, step = [], 0
    while True:
        flag = float(to_py(inside, step))
        step = int(to_py(nxt.replace("v_diag_in", repr(flag)).replace(">=", ">="), step))
        if step > last_step:
            return steps
        steps.append(step)


def test_deck_schedule_gives_windows_of_consecutive_steps():
    lines = diag_lines("spring", 5000, windows=4, steps=4)
    steps = _schedule(lines, 5000)
    assert steps == [1000, 1001, 1002, 1003, 2000, 2001, 2002, 2003, 3000, 3001, 3002, 3003,
                     4000, 4001, 4002, 4003]
    windows = diagnostics.consecutive_windows(steps)
    assert [len(w) for w in windows] == [4, 4, 4, 4]
    # a run not divisible by windows + 1
    assert len(_schedule(diag_lines("distance", 5003), 5003)) == 16


def test_deck_columns_by_law():
    granular = "\n".join(diag_lines("hertz_mindlin", 1000))
    distance = "\n".join(diag_lines("distance", 1000))
    assert "pair/local dist p1 p2 p10 p11" in granular and "c_diag_pair[5]" in granular
    assert "pair/local dist p2" in distance and "c_diag_pair[3]" not in distance


DUMP = """ITEM: TIMESTEP
10
ITEM: NUMBER OF ENTRIES
2
ITEM: BOX BOUNDS ff ff pp
0 1
0 1
-1 1
ITEM: ENTRIES index c_diag_ids[1] c_diag_ids[2] c_diag_pair[1] c_diag_pair[2]
1 1 2 0.0019 0.5
2 1 3 0.0030 -0.25
ITEM: TIMESTEP
11
ITEM: NUMBER OF ENTRIES
1
ITEM: BOX BOUNDS ff ff pp
0 1
0 1
-1 1
ITEM: ENTRIES index c_diag_ids[1] c_diag_ids[2] c_diag_pair[1] c_diag_pair[2]
1 1 2 0.0019 -0.5
ITEM: TIMESTEP
12
ITEM: NUMBER OF ENTRIES
3
ITEM: BOX BOUNDS ff ff pp
0 1
0 1
-1 1
ITEM: ENTRIES index c_diag_ids[1] c_diag_ids[2] c_diag_pair[1] c_diag_pair[2]
1 1 2 0.0019 0.5
"""


def test_a_dump_frame_cut_short_is_dropped(tmp_path):
    path = tmp_path / "diag.local"
    path.write_text(DUMP)
    frames = dumps.read_frames(path)
    assert [s for s, _ in frames] == [10, 11]
    assert list(frames[0][1].columns) == ["index", "c_diag_ids[1]", "c_diag_ids[2]",
                                          "c_diag_pair[1]", "c_diag_pair[2]"]
    assert frames[0][1]["c_diag_pair[2]"].tolist() == [0.5, -0.25]


def test_a_dump_row_of_the_wrong_length_ends_the_reading(tmp_path):
    """A row with a field missing (a write cut mid-line, then more frames appended by a
    resumed run) is not read as numbers shifted into the wrong columns."""
    lines = DUMP.splitlines()
    at = next(k for k, line in enumerate(lines) if line.startswith("1 1 2 0.0019 0.5"))
    lines[at] = "1 1 2 0.0019"
    path = tmp_path / "diag.local"
    path.write_text("\n".join(lines) + "\n")
    assert [s for s, _ in dumps.read_frames(path)] == []


def test_a_custom_dump_is_read_by_its_atoms_header(tmp_path):
    path = tmp_path / "frame.dump"
    path.write_text("ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n"
                    "0 1\n0 1\n-1 1\nITEM: ATOMS id x y\n1 0.1 0.2\n2 0.3 0.4\n")
    ((step, frame),) = dumps.read_frames(path)
    assert step == 7 and frame["y"].tolist() == [0.2, 0.4]
    one_step, one = dumps.read_frame(path)
    assert one_step == 7 and one["x"].tolist() == [0.1, 0.3]


def _frame(rows, law="distance"):
    if law == "distance":
        cols = ["index", "c_diag_ids[1]", "c_diag_ids[2]", "c_diag_pair[1]", "c_diag_pair[2]"]
    else:
        cols = ["index", "c_diag_ids[1]", "c_diag_ids[2]", "c_diag_pair[1]", "c_diag_pair[2]",
                "c_diag_pair[3]", "c_diag_pair[4]", "c_diag_pair[5]"]
    return pd.DataFrame([[k + 1, *r] for k, r in enumerate(rows)], columns=cols, dtype=float)


def test_diagnose_frames_chatter_and_overlap():
    # three contacts over 4 consecutive steps: 1-2 flips every step, 1-3 and 2-3 do not
    radii = {1: 1e-3, 2: 1e-3, 3: 2e-3}
    frames = []
    for k in range(4):
        sign = 1 if k % 2 == 0 else -1
        frames.append((100 + k, _frame([[1, 2, 1.99e-3, 0.4 * sign],     # overlap 1e-5 m
                                        [1, 3, 2.9e-3, 0.2],             # overlap 1e-4 m
                                        [2, 3, 3.5e-3, -0.1]])))         # apart (still > 0)
    out = diagnostics.diagnose_frames(frames, "distance", radii)
    assert out["chatter_share"] == pytest.approx(1 / 3)
    assert len(out["chatter_windows"]) == 1 and out["chatter_windows"][0]["steps"] == 4
    # 1e-4 m over the smaller diameter 2e-3 m
    assert out["max_overlap_share"] == pytest.approx(0.05)


def test_pair_table_granular_ignores_pairs_out_of_contact():
    # pair 1-2 in contact along x: i at the right of j (x_i - x_j = +d): n = -x, s = -y;
    # a tangential force on i of (0, -0.3) is +0.3 along s. Pair 1-3 out of contact: zeros.
    frame = _frame([[1, 2, 2e-3, 0.0, -0.3, 2e-3, 0.0], [1, 3, 4e-3, 0, 0, 0, 0]], law="spring_builtin")
    table = diagnostics.pair_table(frame, "spring_builtin")
    assert table["fs"].tolist() == pytest.approx([0.3, 0.0])


def test_sustained_energy_ratio_ignores_a_burst_but_not_growth():
    mass, speed = 2.0, 0.01      # reference 1e-4 J
    calm = np.full(100, 2e-4)
    burst = calm.copy()
    burst[90] = 1.0               # one slip event: the peak ratio is 1e4
    assert stability.energy_ratio(burst, mass, speed) == pytest.approx(1e4)
    assert stability.sustained_energy_ratio(burst, mass, speed) == pytest.approx(2.0)
    growing = 1e-4 * np.exp(np.linspace(0, 12, 100))
    assert stability.sustained_energy_ratio(growing, mass, speed) > 1e3
    assert stability.sustained_energy_ratio(np.array([1.0, np.nan]), mass, speed) == math.inf
    with pytest.raises(ValueError):
        stability.sustained_energy_ratio(calm, mass, speed, tail=0)


def _record(**changes) -> dict:
    """A test record of 10 grains at the paper's dt (the keys the layer requires, and
    those the diagnostics use)."""
    meta = {"test_id": "t", "law": "distance", "n_particles": 10, "seed": 1, "sigma_pa": 1e5,
            "width_m": 0.2, "thickness_m": 0.01, "velocity_m_s": 0.01,
            "shear_distance_m": 0.005, "dt_s": 1e-6, "d_min_m": 0.002, "d_max_m": 0.004,
            "d50_m": 0.003, "grain_density_kg_m3": 2650.0, "kn_n_per_m": 1e8,
            "gravity_m_s2": 9.81}
    meta.update(changes)
    return meta


def _status(compact="done", shear="done", error=None, settled=True) -> runfolder.Status:
    return runfolder.Status(stages={"compact": compact, "shear": shear}, error=error,
                            compaction_settled=settled if compact == "done" else None)


def _test_folder(tmp_path, status, ke, **changes):
    meta = _record(**changes)
    runfolder.write_test(tmp_path, meta)
    runfolder.write_status(tmp_path, status)
    pd.DataFrame({"step": np.arange(len(ke)), "ke_j": ke}).to_csv(tmp_path / "shear.csv",
                                                                   index=False)
    return meta


def test_diagnose_folder_lost_atoms_and_missing_dump(tmp_path):
    lost = runfolder.StageError(stage="shear", kind="lost_atoms",
                                message="lost atoms (370 -> 369 atoms): ...")
    _test_folder(tmp_path, _status(shear="failed", error=lost), [1e-6] * 8)
    out = diagnostics.diagnose_folder(tmp_path)
    assert out["lost_atoms"] is True and out["stable"] is False
    assert any("lost atoms" in w for w in out["warnings"])
    assert (tmp_path / "diagnostics.json").exists()
    # dt ratio of the paper's setting: 1e-6 / sqrt(2650 * 0.01 * pi * 1e-6 / 1e8)
    assert out["dt_ratio"] == pytest.approx(1e-6 / math.sqrt(2650 * 0.01 * math.pi * 1e-6 / 1e8))


def test_a_shear_stopped_from_outside_is_not_judged_and_no_failure_of_the_method(tmp_path):
    stopped = runfolder.StageError(stage="shear", kind="interrupted",
                                   message="in.shear stopped at step 4300000 (interrupted)")
    _test_folder(tmp_path, _status(shear="failed", error=stopped), [1e-7] * 8, dt_s=4e-7)
    out = diagnostics.diagnose_folder(tmp_path)
    # not stable (its shear has not run to its end), but no finding: no warning at all
    assert out["stable"] is False and out["warnings"] == []
    assert any("stopped from outside" in n for n in out["notes"])
    # the same stage failing in the engine is a finding
    broken = runfolder.StageError(stage="shear", kind="blow_up", message="NaN in thermo")
    (tmp_path / "b").mkdir()
    _test_folder(tmp_path / "b", _status(shear="failed", error=broken), [1e-7] * 8, dt_s=4e-7)
    assert diagnostics.diagnose_folder(tmp_path / "b")["warnings"] == ["shear failed: shear: NaN in thermo"]


def test_diagnose_folder_calm_run_without_dump_is_noted_unmeasured_not_unstable(tmp_path):
    meta = _test_folder(tmp_path, _status(), [1e-7] * 8)
    out = diagnostics.diagnose_folder(tmp_path)
    reference = 0.5 * diagnostics.specimen_mass(meta) * 0.01 ** 2
    assert out["energy_ratio"] == pytest.approx(1e-7 / reference)
    # what was measured passed; what could not be measured is a note, not a failure
    # (the fixture's dt = 1e-6 s is beyond the map's boundary: that is the only warning)
    assert [w.split(":")[0] for w in out["warnings"]] == ["time step"]
    assert any("not measured" in n for n in out["notes"])
    row = diagnostics.result_columns(tmp_path)
    assert set(row) == set(diagnostics.RESULT_FIELDS)
    assert "not measured" in row["diagnostic_notes"] and "not measured" not in row["warnings"]


def test_every_shear_deck_carries_the_diagnostics_window():
    import warnings
    from shearbox.run import deck
    from shearbox.model.case import TimeStepWarning, parse_case
    raw = {"study": {"sizes": [150], "normal_stresses_pa": [1e5],
                     "laws": ["spring", "distance", "hertz_mindlin", "spring_literal"]},
           "box": {"width_m": 0.04, "height_m": 0.05}, "time": {"dt_s": 4e-7},
           "packing": {"dt_s": 2e-7}, "shear": {"velocity_m_s": 0.01, "distance_m": 0.001, "stop": "distance"}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, "small.toml")
    steps = deck.stage_steps(case, "shear")
    for test in case.tests():
        text = deck.render("shear.lmp.j2", deck.shear_context(case, test))
        # the commands (comments aside) of the window, in order, before the run
        lines = [line for line in text.splitlines() if not line.startswith("#")]
        expected = [line for line in diag_lines(test.law, steps) if not line.startswith("#")]
        start = lines.index(expected[0])
        assert lines[start:start + len(expected)] == expected
        run_at = next(i for i, line in enumerate(lines) if line.startswith("run "))
        assert start < run_at          # defined before the run


def test_slow_shear_is_judged_against_the_rest_level_not_its_tiny_drive_energy():
    mass, slow = 2.0, 1e-3            # 1/2 M V^2 = 1e-6 J
    ke = np.full(40, 5e-5)            # 50 x the drive energy, but below a 1e-4 J rest level
    assert stability.sustained_energy_ratio(ke, mass, slow) == pytest.approx(50.0)
    assert stability.sustained_energy_ratio(ke, mass, slow, floor_j=1e-4) == pytest.approx(0.5)
    # the floor does not lower a fast shear's reference
    fast = 0.1                         # 1/2 M V^2 = 1e-2 J
    assert stability.sustained_energy_ratio(ke, mass, fast, floor_j=1e-4) == pytest.approx(5e-3)


def test_rest_energy_is_the_compaction_criterion_level():
    meta = {"d_min_m": 0.002, "d_max_m": 0.004, "d50_m": 0.003, "n_particles": 300,
            "grain_density_kg_m3": 2650.0, "thickness_m": 0.01}
    m50 = 2650.0 * 0.01 * math.pi * 0.003 ** 2 / 4
    assert diagnostics.rest_energy(meta) == pytest.approx(1e-3 * 300 * m50 * 9.81 * 0.003)
    # the test's own gravity and criterion, not constants
    moon = dict(meta, gravity_m_s2=1.62)
    assert diagnostics.rest_energy(moon, ke_ratio=1e-4) == pytest.approx(1e-4 * 300 * m50 * 1.62 * 0.003)


def test_the_creep_limit_is_the_compaction_criterion_of_the_tests_case(tmp_path):
    # a plate sinking at 0.5 mm/s: above the default criterion (0.1 mm/s), below a case's 1 mm/s
    folder = tmp_path / "run" / "tests" / "t"
    folder.mkdir(parents=True)
    _compaction(folder, "spring", 5e-4, settled=False)
    assert diagnostics.diagnose_folder(folder)["stable"] is False
    runfolder.write_case(tmp_path / "run", {"compaction": {"plate_speed_m_s": 1e-3,
                                                           "ke_ratio": 1e-3}})
    assert diagnostics.diagnose_folder(folder)["stable"] is True


def test_a_run_beyond_the_mapped_boundary_is_warned(tmp_path):
    # the paper's dt (ratio 1.10) for the distance law: beyond its mapped 0.8
    _test_folder(tmp_path, _status(), [1e-7] * 8)
    out = diagnostics.diagnose_folder(tmp_path)
    assert any("beyond 0.8" in w and "docs/stability.md" in w for w in out["warnings"])


def _compaction(tmp_path, law, plate_speed_m_s, settled):
    """A test folder whose compaction ends with the plate sinking at a steady speed."""
    # dt inside the map: no time-step warning
    _test_folder(tmp_path, _status(settled=settled), [1e-7] * 8, law=law, dt_s=4e-7)
    t = np.arange(0.0, 0.05, 5e-4)
    pd.DataFrame({"time_s": t, "plate_y_m": 0.07 - plate_speed_m_s * t}).to_csv(
        tmp_path / "compact.csv", index=False)


@pytest.mark.parametrize("law", ["spring", "hertz_mindlin"])
def test_a_creeping_specimen_of_a_law_with_static_friction_is_unstable(tmp_path, law):
    _compaction(tmp_path, law, 2e-3, settled=False)        # 2 mm/s, 20 % of V = 10 mm/s
    out = diagnostics.diagnose_folder(tmp_path)
    assert out["compaction_creep_mm_s"] == pytest.approx(2.0)
    assert out["stable"] is False
    [creep] = [w for w in out["warnings"] if w.startswith("creep under load")]
    assert "+2.00 mm/s" in creep and "20%" in creep
    assert diagnostics.result_columns(tmp_path)["compaction_creep_mm_s"] == pytest.approx(2.0)


def test_creep_is_reported_not_judged_for_the_distance_law_or_below_the_limit(tmp_path):
    (tmp_path / "a").mkdir()
    _compaction(tmp_path / "a", "distance", 2e-3, settled=False)
    out = diagnostics.diagnose_folder(tmp_path / "a")
    assert out["compaction_creep_mm_s"] == pytest.approx(2.0) and out["stable"] is True
    assert any(n.startswith("creep under load") and "no static friction" in n
               for n in out["notes"])
    (tmp_path / "b").mkdir()
    _compaction(tmp_path / "b", "spring", 0.5 * diagnostics.CREEP_LIMIT_M_S, settled=False)
    assert diagnostics.diagnose_folder(tmp_path / "b")["stable"] is True
    (tmp_path / "c").mkdir()
    _compaction(tmp_path / "c", "spring", 2e-3, settled=True)   # the criterion said settled
    assert diagnostics.diagnose_folder(tmp_path / "c")["stable"] is True


def test_an_old_diagnostics_file_without_a_newer_check_is_recomputed(tmp_path):
    _compaction(tmp_path, "spring", 2e-3, settled=False)
    out = diagnostics.diagnose_folder(tmp_path)
    old = {k: v for k, v in out.items() if k not in ("compaction_creep_mm_s", "version")}
    old["stable"] = True
    (tmp_path / "diagnostics.json").write_text(json.dumps(old))
    row = diagnostics.result_columns(tmp_path)
    assert row["stable"] is False and row["compaction_creep_mm_s"] == pytest.approx(2.0)


def test_a_failed_compaction_is_not_judged_for_creep(tmp_path):
    _compaction(tmp_path, "spring", 2.0, settled=False)   # the plate flew off: 2 m/s
    status = runfolder.read_status(tmp_path)
    status.mark_failed("compact", runfolder.ErrorKind.lost_atoms, "lost atoms (370 -> 369 atoms)")
    status.stages["shear"] = runfolder.StageState.pending
    runfolder.write_status(tmp_path, status)
    out = diagnostics.diagnose_folder(tmp_path)
    assert math.isnan(out["compaction_creep_mm_s"])
    assert not any(w.startswith("creep") for w in out["warnings"])
    assert out["lost_atoms"] is True


def test_a_verdict_of_stability_needs_a_finding_or_a_finished_test():
    """stable and warnings (result_columns) as a verdict: a warning is False whatever
    stable says, a stable test without one is True, and an unfinished test without one has
    no verdict (None), as has every test of a table without the diagnostics' columns."""
    table = pd.DataFrame({"stable": [True, False, False, True, None],
                          "warnings": ["", "", "lost atoms", "time step: beyond", None]})
    assert list(diagnostics.stability_verdicts(table)) == [True, None, False, False, None]
    assert list(diagnostics.stability_verdicts(pd.DataFrame({"x": [1, 2]}))) == [None, None]
