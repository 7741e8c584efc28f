"""The visual dumps are in the shear deck only when the case asks for them, each frame in
a file of its own; the accumulated rotation survives a restart exactly."""

from __future__ import annotations

import json
import subprocess
import warnings

import pytest

from sim_helpers import engine_styles
from shearbox.run import deck
from shearbox.model.case import CaseError, TimeStepWarning, parse_case

CASE = {
    "study": {"name": "tiny", "sizes": [120], "normal_stresses_pa": [1e5, 2e5],
              "laws": ["spring", "hertz_mindlin"], "seeds": [3]},
    "box": {"width_m": 0.04, "height_m": 0.05},
    "shear": {"velocity_m_s": 0.01, "distance_m": 0.005, "segment_m": 0.0005,
              "min_distance_m": 0.001, "window_m": 0.001, "post_peak_m": 0.001},
    "time": {"dt_s": 4e-7},
    "output": {"record_every_steps": 250},
}


def _case(**output):
    raw = json.loads(json.dumps(CASE))
    raw["output"].update(output)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(raw, "tiny.toml")


def test_dumps_only_in_the_tests_asked_for(tmp_path):
    case = _case(visual_tests=["n120-s3-spring-*"])
    for test in case.tests():
        folder = tmp_path / test.test_id
        deck.write_test_decks(case, test, folder)
        text = (folder / "in.shear").read_text()
        asked = test.law == "spring"
        assert ("dump            visual_atoms all custom" in text) == asked
        assert ("visual/contacts.*.dump" in text) == asked
        assert ("store/state" in text) == asked
        assert (folder / "visual").is_dir() == asked
        assert "visual" not in (folder / "in.compact").read_text()
        if asked:
            visual_lines = [l for l in text.splitlines() if "visual" in l and l.startswith("dump")]
            assert all("append" not in l for l in visual_lines)
            assert any("visual/atoms.*.dump" in l for l in visual_lines)


def test_no_visual_output_by_default(tmp_path):
    case = _case()
    test = case.tests()[0]
    deck.write_test_decks(case, test, tmp_path)
    assert "visual" not in (tmp_path / "in.shear").read_text().replace("visual.lmp", "")
    assert not (tmp_path / "visual").exists()


def test_frame_interval_divides_the_segment():
    for every_m in (None, 1e-5, 3.3e-5, 2e-4):
        case = _case(visual_tests=["*"], **({"visual_every_m": every_m} if every_m else {}))
        plan = deck.shear_plan(case)
        every = deck.visual_every_steps(case, plan)
        assert plan.segment_steps % every == 0
        wanted = (every_m or case.model.shear.distance_m / 250) / (0.01 * 4e-7)
        assert 0.5 < every / wanted < 2


def test_a_glob_matching_no_test_is_refused():
    with pytest.raises(CaseError, match="visual_tests"):
        _case(visual_tests=["n2000-*"])


SPIN = """units si
dimension 2
boundary f f p
atom_style sphere
atom_modify map array
newton off
{read}
pair_style gran/hooke 1e5 NULL 0 NULL 0.5 0
pair_coeff * *
comm_modify vel yes
group grains type 1
timestep 1e-6
fix integrate grains nve/sphere disc
fix flat all enforce2d
{visual}
run {steps}
write_restart {restart}
"""
SETUP = """region box block 0 1 0 1 -0.1 0.1
create_box 1 box
create_atoms 1 single 0.2 0.5 0
create_atoms 1 single 0.8 0.5 0
set atom * diameter 0.1
set atom * density 1000
set atom 1 omega 0 0 3.0
set atom 2 omega 0 0 -7.0"""


@pytest.mark.lammps
def test_rotation_carries_on_across_a_restart(tmp_path):
    exe, _ = engine_styles()
    if exe is None:
        pytest.skip("no LAMMPS engine")
    context = {"visual_every": 100, "visual_window_s": 100 * 1e-6,
               "visual_atoms": "visual/atoms.*.dump", "visual_contacts": "visual/contacts.*.dump"}
    lines = deck.render("visual.lmp.j2", context)
    (tmp_path / "visual").mkdir()
    for name, read, steps, restart in (("one", SETUP, 300, "a.restart"),
                                       ("two", "read_restart a.restart", 200, "b.restart")):
        (tmp_path / f"in.{name}").write_text(SPIN.format(read=read, visual=lines, steps=steps,
                                                         restart=restart))
        subprocess.run([exe, "-in", f"in.{name}", "-log", f"log.{name}", "-nocite"],
                       cwd=tmp_path, check=True, capture_output=True, timeout=120)
    from shearbox.output import visual
    steps = visual.frame_steps(tmp_path)
    assert steps == [0, 100, 200, 300, 400, 500]
    _, atoms = visual.read_atoms(tmp_path / "visual" / "atoms.500.dump")
    # free discs spin at constant omega: the sum over 500 steps of omega dt, exactly
    assert atoms["rot_rad"].tolist() == pytest.approx([3.0 * 500e-6, -7.0 * 500e-6], rel=1e-9)
    _, mid = visual.read_atoms(tmp_path / "visual" / "atoms.300.dump")
    assert mid["rot_rad"].tolist() == pytest.approx([3.0 * 300e-6, -7.0 * 300e-6], rel=1e-9)
