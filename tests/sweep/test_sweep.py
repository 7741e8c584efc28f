"""shearbox.studies.sweep without LAMMPS: overrides, the TOML round trip, the table."""

import math
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from shearbox.studies import sweep
import warnings

from shearbox.model.case import TimeStepWarning, parse_case

ROOT = Path(__file__).resolve().parents[2]
QUICK = ROOT / "cases" / "quick.toml"


def test_set_dotted_creates_and_replaces():
    raw = {"time": {"dt_s": 4e-7}}
    sweep.set_dotted(raw, "time.dt_s", 1e-6)
    sweep.set_dotted(raw, "shear.velocity_m_s", 0.001)
    assert raw == {"time": {"dt_s": 1e-6}, "shear": {"velocity_m_s": 0.001}}


def test_set_dotted_refuses_scalar_parent_and_empty_parts():
    raw = {"time": 3}
    with pytest.raises(ValueError, match="not a table"):
        sweep.set_dotted(raw, "time.dt_s", 1e-6)
    with pytest.raises(ValueError, match="empty"):
        sweep.set_dotted({}, "time..dt_s", 1)


def test_merge_leaves_the_original_alone():
    raw = {"study": {"laws": ["spring"]}, "time": {"dt_s": 4e-7}}
    merged = sweep.merge_overrides(raw, {"study.laws": ["distance"], "time.dt_s": 1e-6})
    assert raw == {"study": {"laws": ["spring"]}, "time": {"dt_s": 4e-7}}
    assert merged["study"]["laws"] == ["distance"] and merged["time"]["dt_s"] == 1e-6


def test_variant_case_is_validated_with_the_override():
    case = sweep.variant_case(QUICK, sweep.Variant("a", {"time.dt_s": 1e-6,
                                                         "shear.velocity_m_s": 0.001}))
    assert case.model.time.dt_s == 1e-6
    assert case.model.shear.velocity_m_s == 0.001
    # the rest of the base file is kept
    assert case.model.box.width_m == pytest.approx(0.04)
    with pytest.raises(ValueError):     # an unknown key is refused as in a case file
        sweep.variant_case(QUICK, sweep.Variant("b", {"time.dtt_s": 1e-6}))


def test_variant_names_are_folder_safe():
    for bad in ("", "a/b", "a b", "_x"):
        with pytest.raises(ValueError):
            sweep.Variant(bad)


def test_to_toml_round_trip_of_the_quick_case():
    raw = sweep.variant_raw(QUICK, {"time.dt_s": 1e-6, "contact.xi": 0.67,
                                    "time.allow_unstable_dt": True,
                                    "study.normal_stresses_pa": [1e5, "200 kPa"]})
    text = sweep.to_toml(raw)
    assert tomllib.loads(text) == raw
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        a, b = parse_case(raw), parse_case(tomllib.loads(text))
    assert a.digest() == b.digest()


def test_to_toml_floats_stay_floats():
    text = sweep.to_toml({"t": {"a": 2.0, "b": 1e-06, "c": 3, "d": math.inf}})
    back = tomllib.loads(text)["t"]
    assert back == {"a": 2.0, "b": 1e-6, "c": 3, "d": math.inf}
    assert isinstance(back["a"], float) and isinstance(back["c"], int)


def _results():
    return pd.DataFrame({
        "test_id": ["s-100", "s-200", "d-100", "d-200"],
        "law": ["spring", "spring", "distance", "distance"],
        "sigma_kpa": [100.0, 200.0, 100.0, 200.0],
        "tau_peak_kpa": [50.0, 90.0, 45.0, 80.0],
        "tau_cv_kpa": [40.0, 80.0, 30.0, 60.0],
        "inertial_number": [1.6e-4, 1.1e-4, 1.6e-4, 1.1e-4],
        "complete": [True, True, True, False],
        "incomplete_reason": ["", "", "", "reached 1 of 2 mm"],
        "chatter_share": [0.0, 0.01, 0.3, 0.2],
        "max_overlap_share": [1e-4, 2e-4, 1e-4, 3e-4],
        "energy_ratio": [2.0, 3.0, 1.0, 5.0],
        "stable": [True, True, False, False],
        "warnings": ["", "", "tangential chatter: 30%", ""],
    })


def test_variant_rows_one_row_per_law_with_costs_and_flags():
    phi = pd.DataFrame({"law": ["distance", "spring"], "phi_origin_deg": [22.0, 25.0]})
    costs = pd.DataFrame({"test_id": ["s-100", "s-200", "d-100", "d-200"],
                          "law": ["spring", "spring", "distance", "distance"],
                          "compact_wall_s": [1.0, 2.0, 3.0, 4.0],
                          "shear_wall_s": [10.0, 20.0, 30.0, 40.0],
                          "atom_steps": [100, 200, 300, 400]})
    rows = sweep.variant_rows("v", {"dt_s": 1e-6}, _results(), phi, costs)
    by_law = {r["law"]: r for r in rows}
    s, d = by_law["spring"], by_law["distance"]
    assert s["variant"] == "v" and s["dt_s"] == 1e-6
    assert s["wall_s"] == pytest.approx(33.0) and s["shear_wall_s"] == pytest.approx(30.0)
    assert s["atom_steps"] == 300 and d["atom_steps"] == 700
    assert s["phi_origin_deg"] == 25.0 and d["phi_origin_deg"] == 22.0
    # critical state: tau_cv = 0.4 sigma exactly for spring -> atan(0.4)
    assert s["phi_residual_deg"] == pytest.approx(math.degrees(math.atan(0.4)))
    assert s["tau_peak_100kpa"] == 50.0 and s["tau_peak_200kpa"] == 90.0
    # the distance law's 200 kPa test stopped short: no peak figure for that load
    assert d["tau_peak_100kpa"] == 45.0 and math.isnan(d["tau_peak_200kpa"])
    # and its residual envelope uses the finished test only: tau = 0.3 sigma
    assert d["phi_residual_deg"] == pytest.approx(math.degrees(math.atan(0.3)))
    assert s["I_100kpa"] == pytest.approx(1.6e-4)
    assert s["stable"] is True and d["stable"] is False
    assert d["chatter_share"] == pytest.approx(0.3)
    assert d["energy_ratio"] == pytest.approx(5.0)
    assert "tangential chatter" in d["warnings"] and "reached 1 of 2 mm" in d["warnings"]
    assert s["complete"] is True and d["complete"] is False


def test_a_variant_not_yet_run_to_its_end_has_no_stability_verdict(tmp_path):
    waiting = pd.DataFrame({"stable": [True, False, False], "warnings": ["", "", None]})
    assert sweep.variant_stable(waiting, complete=False) is None
    # a finding in any test decides: unstable, whether or not the others have run
    found = waiting.assign(warnings=["", "lost atoms: grains left the simulation box", ""])
    assert sweep.variant_stable(found, complete=False) is False
    done = pd.DataFrame({"stable": [True, True], "warnings": ["", ""]})
    assert sweep.variant_stable(done, complete=True) is True
    # every test stable but one series cut short: not stable, as before
    assert sweep.variant_stable(done, complete=False) is False
    # no verdict is an empty cell of the table, read back as missing
    pd.DataFrame({"variant": ["a", "b"], "stable": [sweep.variant_stable(waiting, False), True]}
                 ).to_csv(tmp_path / "sweep.csv", index=False)
    assert pd.read_csv(tmp_path / "sweep.csv")["stable"].isna().tolist() == [True, False]


def test_a_variant_takes_the_shared_packing_only_when_its_pour_is_the_same(tmp_path, monkeypatch):
    """run_variant hands the shared packed specimens over through the run-folder layer
    (study.adopt_specimens): a variant that changes only the shear takes them; one that
    changes the pour keeps none and says it will pack. No engine: the runs themselves fail,
    which is not what is checked here."""
    from shearbox.storage import runfolder
    from shearbox.run import study
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    one = sweep.Variant("base", {"study.seeds": [1]})   # one specimen is enough here
    base = sweep.variant_case(QUICK, one)
    shared = study.build(base, tmp_path / "_specimens")
    for spec in base.specimens():
        folder = shared / "specimens" / spec.specimen_id
        (folder / "packed.data").write_text("the shared pour")
        status = runfolder.read_status(folder, runfolder.SPECIMEN_STAGES)
        status.mark_done("pack")
        status.np_ranks["pack"] = base.model.packing.np_ranks   # part of the specimen
        runfolder.write_status(folder, status)
    lines = []
    faster = sweep.Variant("faster", {"study.seeds": [1], "shear.velocity_m_s": 0.02})
    sweep.run_variant(QUICK, faster, tmp_path, shared, log=lines.append)
    (spec,) = base.specimens()
    assert (tmp_path / "faster" / "specimens" / spec.specimen_id / "packed.data").read_text() == "the shared pour"
    # ten times softer grains, the pour scaled back to the base's stiffness and the step to
    # the same ratio: the same pour deck, so the same packed specimen
    softer = sweep.Variant("softer", {"study.seeds": [1], "contact.kn_n_per_m": 1e7,
                                      "contact.ks_n_per_m": 2.5e6,
                                      "packing.stiffness_scale": 0.625, "time.dt_s": 1.2649e-6})
    sweep.run_variant(QUICK, softer, tmp_path, shared, log=lines.append)
    assert (tmp_path / "softer" / "specimens" / spec.specimen_id / "packed.data").read_text() == "the shared pour"
    looser = sweep.Variant("looser", {"study.seeds": [1], "packing.fill_fraction": 0.40})
    sweep.run_variant(QUICK, looser, tmp_path, shared, log=lines.append)
    assert not (tmp_path / "looser" / "specimens" / spec.specimen_id / "packed.data").exists()
    assert any(line.startswith("looser:") and "will pack" in line for line in lines)
    assert not any(line.startswith(("faster:", "softer:")) for line in lines if "will pack" in line)


def test_a_variant_with_seeds_of_its_own_takes_them_from_the_specimens_folder(tmp_path, monkeypatch):
    """The shared packing holds the common seeds only; a variant with other seeds takes
    those from the folder given as specimens_from (the sweep's --specimens-from) instead
    of packing them. No engine: only the hand-over is checked."""
    from shearbox.storage import runfolder
    from shearbox.run import study
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))
    shared = study.build(sweep.variant_case(QUICK, sweep.Variant("base", {"study.seeds": [1]})),
                         tmp_path / "_specimens")
    donor_case = sweep.variant_case(QUICK, sweep.Variant("donor", {"study.seeds": [1, 2]}))
    donor = study.build(donor_case, tmp_path / "donor")
    for spec in donor_case.specimens():
        folder = donor / "specimens" / spec.specimen_id
        (folder / "packed.data").write_text(f"the donor's {spec.specimen_id}")
        status = runfolder.read_status(folder, runfolder.SPECIMEN_STAGES)
        status.mark_done("pack")
        status.np_ranks["pack"] = donor_case.model.packing.np_ranks
        runfolder.write_status(folder, status)
    second = sweep.Variant("second", {"study.seeds": [2], "output.visual_tests": []})
    lines = []
    sweep.run_variant(QUICK, second, tmp_path, shared, log=lines.append, specimens_from=donor)
    (spec,) = sweep.variant_case(QUICK, second).specimens()
    packed = tmp_path / "second" / "specimens" / spec.specimen_id / "packed.data"
    assert packed.read_text() == f"the donor's {spec.specimen_id}"


def test_a_variant_whose_build_was_cut_short_is_named_and_left_out_of_the_table(tmp_path):
    """A variant folder with a test folder but no test.json (its build stopped at the
    first deck) costs the other variants' table nothing: the table leaves it out and says
    why."""
    cut = sweep.Variant("cut", {"study.seeds": [1]})
    (tmp_path / "cut" / "tests" / "n150-s1-spring-100kpa").mkdir(parents=True)
    (tmp_path / "cut" / "tests" / "n150-s1-spring-100kpa" / "in.compact").write_text("# deck\n")
    lines = []
    table = sweep.collect(QUICK, [cut], tmp_path, log=lines.append)
    assert table.empty
    assert len(lines) == 1 and lines[0].startswith("variant cut: left out of the table:")
    assert "test.json not found" in lines[0]


def test_tests_patterns_run_only_the_named_specimens_in_every_variant_that_has_them(
        tmp_path, monkeypatch):
    """run_sweep(patterns=...): the shared packing pours only the specimens the matched
    tests need, and each variant runs only its matching tests (a variant without one runs
    nothing), so that a long paired sweep can go specimen by specimen. The engine is
    replaced by recorders: only what would be run is checked."""
    packed, ran = [], {}
    monkeypatch.setattr(sweep.stages, "pack",
                        lambda case, spec, out, progress=False: packed.append(spec.specimen_id))
    monkeypatch.setattr(sweep.local, "run_study",
                        lambda case, folder, patterns=None, **kw: ran.setdefault(
                            Path(folder).name, patterns) and [])
    common = {"study.seeds": [1, 2, 3]}
    wide = sweep.Variant("wide", dict(common))
    narrow = sweep.Variant("narrow", {"study.seeds": [1], "shear.velocity_m_s": 0.02})
    specimen = sweep.variant_case(QUICK, wide).specimens()[2].specimen_id   # seed 3
    sweep.run_sweep(QUICK, [wide, narrow], tmp_path, write_table=False, common=common,
                    patterns=[f"{specimen}-*"], log=lambda *_: None)
    assert packed == [specimen]
    assert ran == {"wide": [f"{specimen}-*"]}
    with pytest.raises(sweep.SweepError, match=r"--tests = 'n9-\*'.*matches no test"):
        sweep.run_sweep(QUICK, [wide], tmp_path, write_table=False, patterns=["n9-*"],
                        log=lambda *_: None)


def test_a_variant_run_in_parts_records_the_wall_time_of_every_part():
    """variant.json's run_wall_s sums the calls that ran tests (a sweep run specimen by
    specimen calls once a specimen); a call that finds everything finished adds nothing."""
    first = sweep.spent_wall_s(None, 400.0)
    assert first == 400.0
    assert sweep.spent_wall_s(first, 230.5) == 630.5
    assert sweep.spent_wall_s(630.5, 0.2) == 630.5
    assert sweep.spent_wall_s(None, 0.2) == 0.2     # a first call, however short, counts


def test_two_sweep_tables_differ_only_where_a_value_does(tmp_path):
    old = pd.DataFrame({"variant": ["a", "b", "c"], "phi_origin_deg": [20.1, 21.2, 19.0],
                        "warnings": [None, "creep", None], "wall_s": [10.0, 11.0, 12.0]})
    new = pd.DataFrame({"variant": ["b", "a", "d"], "phi_origin_deg": [21.2, 20.1000001, 1.0],
                        "warnings": ["creep", None, None], "wall_s": [99.0, 98.0, 97.0]})
    # through the CSV files, as the tables are read: the run times never count
    old.to_csv(tmp_path / "old.csv", index=False)
    new.to_csv(tmp_path / "new.csv", index=False)
    changed = sweep.changed_columns(pd.read_csv(tmp_path / "old.csv"), pd.read_csv(tmp_path / "new.csv"))
    assert changed == {"a": ["phi_origin_deg"], "b": []}
