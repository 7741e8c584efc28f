"""The box's start-up ramp (shear.ramp_m) in a real run: the lower half's travel follows
the kinematics of a velocity rising linearly from rest, x(k) = V dt k (k + 1) / (2 R) over
the first R steps and V dt (k - (R - 1) / 2) after, worked out by hand here, and the shear
still ends at its hard limit, across the segments' restarts. The tiny specimen of tests/test_real_run.py, one law."""

from __future__ import annotations

import csv
import json
import warnings

import pytest

from sim_helpers import engine_styles
from test_real_run import CASE
from shearbox.model.case import TimeStepWarning, parse_case
from shearbox.run import local, study

pytestmark = pytest.mark.lammps

V, DT, RAMP, DISTANCE = 0.01, 4e-7, 0.0002, 0.0005


def test_the_ramped_box_moves_as_a_uniformly_accelerated_one_then_at_v(tmp_path):
    exe, _ = engine_styles()
    if exe is None:
        pytest.skip("no LAMMPS engine (set SHEARBOX_LMP or build lmp_shearbox)")
    raw = json.loads(json.dumps(CASE))
    raw["study"]["laws"] = ["spring_builtin"]
    raw["output"] = {"record_every_steps": 250}
    # segments of 0.25 mm, each one process from the last one's restart: the ramp (0.2 mm
    # of travel, 100 000 steps) runs across the first two
    raw["shear"] = {**raw["shear"], "ramp_m": RAMP, "segment_m": 0.00025}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, "ramp.toml")
    out = study.build(case, tmp_path / "run")
    outcomes = local.run_study(case, out, jobs=1, progress=False, log=lambda *_: None)
    assert all(o.ok for o in outcomes), [o.message for o in outcomes]
    with open(out / "tests" / case.tests()[0].test_id / "shear.csv") as fh:
        shear = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    step_m, ramp_steps = V * DT, 2 * RAMP / (V * DT)          # R = 100 000 steps
    start = shear[0]["time_s"]
    for row in shear:
        k = round((row["time_s"] - start) / DT)
        expected = (step_m * k * (k + 1) / (2 * ramp_steps) if k <= ramp_steps
                    else step_m * (k - (ramp_steps - 1) / 2))
        assert row["disp_m"] == pytest.approx(expected, rel=1e-6, abs=1e-12), k
    # the shear ends at its hard limit, and a record falls within the ramp
    assert shear[-1]["disp_m"] == pytest.approx(DISTANCE, rel=0.01)
    assert any(abs((r["time_s"] - start) / DT - ramp_steps / 2) < 1 for r in shear)
