"""A small real run of all three stages for every law the engine offers, checked for
physical sense: the measured plate load equals sigma W t within 2 % once compacted, no
atom is lost, and tau rises from its at-rest value as shearing starts.

120 discs in a 4 cm box (10 largest diameters), 0.5 mm of shear at 10 mm/s: about half a
minute on 2 cores. Laws needing gran/distance are skipped when the engine lacks it."""

from __future__ import annotations

import csv
import json
import warnings

import pytest

from sim_helpers import engine_has_pair, engine_styles
from shearbox.physics import laws
from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.run import local
from shearbox.model.case import TimeStepWarning, parse_case

pytestmark = pytest.mark.lammps

BUILT_IN = ["spring_builtin", "hertz_mindlin"]
CUSTOM = ["spring", "distance", "spring_literal"]
SIGMA = 1e5
CASE = {
    "study": {"name": "tiny", "sizes": [120], "normal_stresses_pa": [SIGMA], "seeds": [3]},
    "box": {"width_m": 0.04, "height_m": 0.05},
    # the specimen these thresholds were set on: 120 discs are one realisation, which the
    # packing law decides (packed with gran/distance's spring, this seed's distance and
    # spring_literal tests rise by < 0.1 sigma in the first 0.2 mm; the laws themselves are
    # tested in tests/engine)
    "packing": {"law": "spring_builtin", "dt_s": 2e-7, "fill_fraction": 0.45,
                "min_time_s": 0.02, "max_time_s": 0.6},
    "compaction": {"ramp_time_s": 0.004, "min_time_s": 0.008, "max_time_s": 0.05},
    "shear": {"velocity_m_s": 0.01, "distance_m": 0.0005, "stop": "distance"},
    "time": {"dt_s": 4e-7},
    "output": {"record_every_steps": 250, "snapshots": True, "snapshot_every_steps": 62500},
}


def available_laws() -> list[str]:
    laws = list(BUILT_IN)
    if engine_has_pair("gran/distance"):
        laws += CUSTOM
    return laws


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    exe, _ = engine_styles()
    if exe is None:
        pytest.skip("no LAMMPS engine (set SHEARBOX_LMP or build lmp_shearbox)")
    raw = json.loads(json.dumps(CASE))
    raw["study"]["laws"] = available_laws()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, "tiny.toml")
    out = study.build(case, tmp_path_factory.mktemp("tiny") / "run")
    outcomes = local.run_study(case, out, jobs=2, progress=False, log=lambda *_: None)
    return case, out, {o.name: o for o in outcomes}


def rows(path):
    with open(path) as fh:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def count_atoms(path):
    for line in open(path):
        if line.strip().endswith(" atoms"):
            return int(line.split()[0])
    raise AssertionError(f"no atom count in {path}")


@pytest.mark.parametrize("law", BUILT_IN + CUSTOM)
def test_three_stages_make_physical_sense(run_folder, law):
    if law in CUSTOM and not engine_has_pair("gran/distance"):
        pytest.skip("engine has no pair style gran/distance (build lmp_shearbox)")
    case, out, outcomes = run_folder
    test = next(t for t in case.tests() if t.law == law)
    folder = out / "tests" / test.test_id
    outcome = outcomes[test.test_id]
    assert outcome.ok, outcome.message
    status = runfolder.read_status(folder)
    assert status.stages == {"compact": "done", "shear": "done"}, status

    # no lost atoms: every atom of the assembled box is still there at the end
    n = count_atoms(folder / "assembled.data")
    assert count_atoms(folder / "compacted.data") == n
    assert count_atoms(folder / "sheared.data") == n

    # the plate carries sigma W t once compacted: mean over the criterion's last window
    load = SIGMA * 0.04 * 0.01
    compact = rows(folder / "compact.csv")
    window = [r for r in compact if r["time_s"] >= compact[-1]["time_s"] - 0.002]
    mean_plate = sum(r["fy_plate_n"] for r in window) / len(window)
    # laws with static friction come to rest; distance and spring_literal creep by
    # construction, end the compaction at its time limit, and their plate force still
    # fluctuates by a few percent (the distance law's by 2.9 % here since plate contacts
    # are damped with the real m_eff = 0.25 m_i, custom_pair/README.md "Walls")
    settles = laws.law(law).static_friction
    assert abs(mean_plate / load - 1) < (0.02 if settles else 0.05), (mean_plate, load)
    # the bottom carries the load plus the grains' weight less wall friction
    weight = 120 * case.grain_mass(case.d50_m) * 9.81
    mean_bottom = sum(r["fy_bottom_n"] for r in window) / len(window)
    assert 0.5 * load < mean_bottom < 1.5 * (load + weight)

    # tau rises from its at-rest value as the box starts to move
    shear = rows(folder / "shear.csv")
    assert shear[0]["disp_m"] == pytest.approx(0.0, abs=1e-9)
    assert shear[-1]["disp_m"] == pytest.approx(0.0005, rel=0.01)
    tau0 = shear[0]["tau_pa"]
    early = [r["tau_pa"] for r in shear if r["disp_m"] <= 0.0002]
    assert max(early) > tau0 + 0.1 * SIGMA, (tau0, max(early))
    late = [r for r in shear if r["disp_m"] >= 0.00025]
    mean_late = sum(r["tau_pa"] for r in late) / len(late)
    if law != "distance":
        # laws that hold static friction keep a positive resistance once sheared
        assert mean_late > 0.05 * SIGMA, mean_late
    # (the distance conversion with the paper's xi = 2 puts ~95 % of its contacts at the
    # Coulomb limit, flipping every step: it holds no effective friction, and its tau
    # after the first rise wanders around zero in this tiny box; that is the law's
    # behaviour to be measured, not a failure of the run)
    # the load is held while shearing
    mean_sigma = sum(r["sigma_plate_pa"] for r in late) / len(late)
    assert abs(mean_sigma / SIGMA - 1) < 0.05
    if law in CUSTOM:
        assert 0.0 <= shear[-1]["sliding_fraction"] <= 1.0
        assert shear[-1]["contacts"] > 0
    else:
        assert shear[-1]["contacts"] > 100


def test_snapshots_are_ovito_readable_dumps(run_folder):
    case, out, _ = run_folder
    folder = out / "tests" / case.tests()[0].test_id / "snapshots"
    dumps = sorted(folder.glob("shear.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    assert [d.name for d in dumps] == ["shear.0.dump", "shear.62500.dump", "shear.125000.dump"]
    lines = dumps[-1].read_text().splitlines()
    assert "ITEM: ATOMS id type x y radius vx vy omegaz fx fy" in lines
    n = int(lines[lines.index("ITEM: NUMBER OF ATOMS") + 1])
    assert len(lines) == lines.index("ITEM: ATOMS id type x y radius vx vy omegaz fx fy") + 1 + n


def test_specimen_is_packed_once_and_shared(run_folder):
    case, out, outcomes = run_folder
    folders = list((out / "specimens").iterdir())
    assert [f.name for f in folders] == ["n120-s3"]
    assert runfolder.read_status(folders[0]).state("pack") == "done"
    split = {runfolder.read_test(out / "tests" / t.test_id).split_height_m for t in case.tests()}
    assert len(split) == 1 and None not in split


def test_rerun_skips_finished_stages(run_folder):
    case, out, _ = run_folder
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*.data")}
    outcomes = local.run_study(case, out, jobs=1, progress=False, log=lambda *_: None)
    assert all(o.ok for o in outcomes)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.data")} == before
