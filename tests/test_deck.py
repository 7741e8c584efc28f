"""Decks: the expected commands with the numbers computed in Python, nothing left
unrendered, and templates that do no arithmetic."""

from __future__ import annotations

import json
import math
import re
import warnings

import pytest

from shearbox.io import templating
from shearbox.physics import laws
from shearbox.run import deck
from shearbox.model.case import CaseError, TimeStepWarning, parse_case
from shearbox.paths import templates_dir

SMALL = {
    "study": {"sizes": [150], "normal_stresses_pa": [1e5, 2e5],
              "laws": ["spring", "distance", "hertz_mindlin", "spring_literal",
                       "spring_builtin"]},
    "box": {"width_m": 0.04, "height_m": 0.05},
    "time": {"dt_s": 4e-7}, "packing": {"dt_s": 2e-7},
    "shear": {"velocity_m_s": 0.01, "distance_m": 0.001, "stop": "distance"},
}


@pytest.fixture(scope="module")
def case():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(SMALL, "small.toml")


def decks_of(case, law, sigma=1e5):
    test = next(t for t in case.tests() if t.law == law and t.sigma_pa == sigma)
    return (deck.render("compact.lmp.j2", deck.compact_context(case, test)),
            deck.render("shear.lmp.j2", deck.shear_context(case, test)), test)


def test_templates_do_no_arithmetic():
    """Every {{ }} in every template (the laws' and LIGGGHTS's too) is a bare name,
    optionally through the `num` or `words` filter; every {% %} tests or loops over bare
    names."""
    expr = re.compile(r"{{(.*?)}}", re.S)
    stmt = re.compile(r"{%(.*?)%}", re.S)
    name = r"[A-Za-z_][A-Za-z_0-9]*"
    paths = sorted(templates_dir().rglob("*.j2"))
    assert any(p.parent.name == "laws" for p in paths)
    for path in paths:
        text = re.sub(r"{#.*?#}", "", path.read_text(), flags=re.S)   # comments aside
        for e in expr.findall(text):
            # a name (through num or words), or a quoted literal (an escaped brace)
            assert (re.fullmatch(rf"\s*{name}(\s*\|\s*(num|words))?\s*", e)
                    or re.fullmatch(r"\s*'[^']*'\s*", e)), f"{path.name}: {{{{{e}}}}}"
        for s in stmt.findall(text):
            s = s.strip()
            ok = (re.fullmatch(rf"(if|elif) {name}( is defined)?", s)
                  or re.fullmatch(rf"for {name}(, {name})* in {name}", s)
                  or re.fullmatch(rf'with {name} = "{name}"', s)       # a word, no number
                  or re.fullmatch(r"(else|endif|endfor|endblock|endwith)", s)
                  or re.fullmatch(rf"block {name}", s)
                  or re.fullmatch(r'(extends|include) "[a-z_./]+"', s.replace('.lmp.j2', '')))
            assert ok, f"{path.name}: {{% {s} %}}"


def test_pack_deck(case):
    text = deck.render("pack.lmp.j2", deck.pack_context(case, case.specimens()[0]))
    assert "{{" not in text and "{%" not in text
    for line in ("dimension       2", "boundary        f f p", "atom_style      sphere",
                 "fix             integrate grains nve/sphere disc",
                 "comm_modify vel yes", "read_data       initial.data", "write_data      packed.data.part"):
        assert line in text
    # every force lies in the plane: enforce2d would zero nothing (templates/base.lmp.j2)
    assert "enforce2d" not in text
    # areal density rho t and the KE scale N m50 g d50, computed independently
    assert f"set             type 1 density/disc {2650 * 0.01!r}" in text
    m50 = 2650 * 0.01 * math.pi * 0.003**2 / 4
    scale = 150 * m50 * 9.81 * 0.003
    found = float(re.search(r"v_ke/(\S+)", text).group(1))
    assert found == pytest.approx(scale, rel=1e-12)
    assert "fix             settle all halt" in text and "error soft" in text
    assert f"run             {math.ceil(2.0 / 2e-7)}" in text
    assert "timestep        2e-07" in text
    assert "neigh_modify" in text and "exclude type 2 3" in text and "exclude type 4 4" in text
    assert "dump" not in text


def test_a_softer_pour_scales_only_the_packing_stiffnesses():
    """packing.stiffness_scale: kn and ks of the pour's pair style times the scale; the
    compaction and shear decks keep the contact's own; the packing's time-step check is
    against the softer contact (a step 4x longer at 1/16 warns no more than the case's)."""
    soft = {**SMALL, "study": {**SMALL["study"], "laws": ["spring"]},
            "packing": {"dt_s": 8e-7, "stiffness_scale": 1 / 16}}
    with warnings.catch_warnings():
        warnings.simplefilter("error", TimeStepWarning)     # 8e-7 s at kn/16: no warning
        case = parse_case(soft, "soft.toml")
    pack = deck.render("pack.lmp.j2", deck.pack_context(case, case.specimens()[0]))
    words = next(line for line in pack.splitlines() if line.startswith("pair_style")).split()
    assert (float(words[2]), float(words[3])) == (1e8 / 16, 2.5e7 / 16)
    assert "timestep        8e-07" in pack
    compact, shear, _ = decks_of(case, "spring")
    for text in (compact, shear):
        words = next(line for line in text.splitlines() if line.startswith("pair_style")).split()
        assert (float(words[2]), float(words[3])) == (1e8, 2.5e7)
    # the same step at the full stiffness: omega dt = sqrt(2) x 8e-7 / sqrt(m_min/kn) = 1.6
    # is beyond the damped limit at h = 1 (0.83), and the case is warned
    stiff = {**soft, "packing": {"dt_s": 8e-7}}
    with pytest.warns(TimeStepWarning, match="packing.dt_s"):
        parse_case(stiff, "stiff.toml")


def test_compact_deck_loads_the_plate_with_sigma_w_t(case):
    compact, _, test = decks_of(case, "spring")
    assert "{{" not in compact and "{%" not in compact
    n_plate = int(re.search(r"shared by\n# (\d+) discs", compact).group(1))
    per_disc = float(re.search(r"variable        plate_force equal (\S+?)\*", compact).group(1))
    assert per_disc * n_plate == pytest.approx(-1e5 * 0.04 * 0.01, rel=1e-12)
    # fix plate/load: integrated, held in x, the ramped load shared (custom_pair/README.md)
    assert "fix             plate plate plate/load v_plate_force" in compact
    assert "(time<0.005)*time/0.005+(time>=0.005)" in compact   # the ramp, default 5 ms
    commands = [line for line in compact.splitlines() if not line.startswith("#")]
    assert not any("aveforce" in line or "setforce" in line for line in commands)
    assert "variable        fy_plate equal f_plate[2]" in compact
    assert "variable        fx_upper equal -(c_f_upper+f_plate[1])" in compact
    assert "variable        fx_box equal -c_f_lower" in compact
    assert "write_restart   compacted.restart.part" in compact
    assert "fix             gravity grains gravity 9.81" in compact
    assert "gravity plate" not in compact
    # the tolerance, the window and the load appear in the halt condition
    assert "abs(f_window[1]-40.0)/40.0" in compact
    window = round(0.002 / 4e-7)
    assert f"fix             window all ave/time 1 {window} {window}" in compact


def test_shear_deck(case):
    _, shear, test = decks_of(case, "spring", 2e5)
    assert "{{" not in shear and "{%" not in shear
    assert "fix             shear_move lower move linear 0.01 0.0 0.0 units box" in shear
    # one run in segments up to the hard limit, from the compacted state (a restart)
    # segments of shear.segment_m = 0.5 mm, the last ending at the hard limit (1 mm)
    steps = math.ceil(0.001 / (0.01 * 4e-7))
    # one segment a process (run_shear gives the others with -var): by hand, the first
    assert f"variable        segment_end index {steps // 2}\n" in shear
    assert "read_restart    ${restart_in}\n" in shear and "write_restart   ${restart_out}\n" in shear
    assert "run             ${segment_end} upto" in shear
    # every segment is a full set-up from its restart: no run continues another ("pre no")
    assert "pre no" not in shear and "shell" not in shear
    assert "variable        restart_in index compacted.restart" in shear
    assert "read_restart    ${restart_in}" in shear and "reset_timestep 0" in shear
    load = -2e5 * 0.04 * 0.01 / int(re.search(r"shared by\n# (\d+) discs", decks_of(case, "spring", 2e5)[0]).group(1))
    assert f"fix             plate plate plate/load {load!r}" in shear
    # each segment writes its own raw file; run_shear appends it to shear.raw when it is done
    assert "file shear.segment.raw" in shear and "title \"# step time_s disp_m" in shear
    # the spring law runs on gran/distance: its contact and sliding counts
    assert "compute         pairout all pair gran/distance" in shear and "${sliding}" in shear
    _, builtin, _ = decks_of(case, "spring_builtin", 2e5)
    assert "compute         ncontact all contact/atom" in builtin
    assert " nan\"" in builtin   # pair granular gives no sliding count
    # no snapshots unless asked (the stability diagnostics' dump local is always there)
    assert "dump            snapshots" not in shear


def test_custom_law_decks_use_the_engine_outputs(case):
    for law in (name for name, record in laws.LAWS.items() if record.gran_distance):
        compact, shear, _ = decks_of(case, law)
        assert "pair_style gran/distance" in compact
        # walls count as the grain's mass in eq. (7) only: the distance law's keyword
        assert (" walls walls" in compact) == (law == "distance")
        assert "compute         pairout all pair gran/distance" in shear
        assert "${sliding}" in shear and "read_restart    ${restart_in}" in shear
        assert f"tangential {law}" in compact


def test_hertz_mindlin_deck(case):
    compact, shear, _ = decks_of(case, "hertz_mindlin")
    assert "hertz/material" in compact and "tangential mindlin" in compact
    assert "variable        restart_in index compacted.restart" in shear


def test_snapshots_only_when_asked():
    raw = dict(SMALL, output={"snapshots": True, "snapshot_every_steps": 5000})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, "snap.toml")
    test = case.tests()[0]
    shear = deck.render("shear.lmp.j2", deck.shear_context(case, test))
    assert ("dump            snapshots all custom 5000 snapshots/shear.*.dump id type x y radius "
            "vx vy omegaz fx fy") in shear
    compact = deck.render("compact.lmp.j2", deck.compact_context(case, test))
    assert "dump" not in compact


def test_num_filter_is_exact_and_refuses_non_numbers():
    assert float(templating.num(0.1 + 0.2)) == 0.1 + 0.2
    assert templating.num(7) == "7"
    with pytest.raises(ValueError):
        templating.num(float("nan"))
    with pytest.raises(TypeError):
        templating.num(True)


def test_missing_context_value_is_an_error(case):
    import jinja2

    ctx = deck.pack_context(case, case.specimens()[0])
    del ctx["dt"]
    with pytest.raises(jinja2.UndefinedError):
        deck.render("pack.lmp.j2", ctx)


def test_smooth_side_walls_group_their_columns_and_reach_the_pair_style():
    raw = json.loads(json.dumps(SMALL))
    raw["study"]["laws"] = ["spring", "distance"]
    raw["box"] = dict(raw.get("box", {}), side_walls="smooth")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        smooth = parse_case(raw, "smooth.toml")
    test = next(t for t in smooth.tests() if t.law == "spring")
    compact = deck.render("compact.lmp.j2", deck.compact_context(smooth, test))
    shear = deck.render("shear.lmp.j2", deck.shear_context(smooth, test))
    d_w = smooth.wall_disc_diameter_m
    width = smooth.model.box.width_m
    # two thin slabs around the columns' centres (x = -d_w/2, W + d_w/2), above the bottom row
    assert (f"region          side_left block {-0.75 * d_w!r} {-0.25 * d_w!r} 0.0 INF INF INF units box"
            in compact)
    assert f"region          side_right block {width + 0.25 * d_w!r} {width + 0.75 * d_w!r}" in compact
    assert "group           sides region side_left" in compact
    assert " smooth sides " in compact and " smooth sides " in shear
    assert "region          side_left" not in shear          # the restart carries the group
    with warnings.catch_warnings():       # SMALL's laws include hertz_mindlin at its dt
        warnings.simplefilter("ignore", TimeStepWarning)
        rough_case = parse_case(json.loads(json.dumps(SMALL)), "r.toml")
    rough = deck.render("compact.lmp.j2", deck.compact_context(rough_case, test))
    assert "smooth" not in rough.split("pair_style", 1)[1].splitlines()[0] and "side_left" not in rough
    raw["study"]["laws"] = ["hertz_mindlin"]
    with pytest.raises(CaseError, match="box.side_walls = 'smooth'.*cannot make the side walls frictionless"):
        parse_case(raw, "smooth.toml")


def test_the_tangential_dashpot_takes_its_own_ratio_in_compaction_and_shear_only():
    """shear.tangential_damping_ratio: h_s of the compaction's and shear's pair style
    (gran/distance's fourth number; pair granular's x_gammat = (h_s/h_n) sqrt(k_s/k_n)),
    h_n unchanged, the pour's pair style as before; unset, h_s = shear.damping_ratio."""
    laws_given = ["spring", "spring_builtin"]
    raw = {**SMALL, "study": {**SMALL["study"], "laws": laws_given},
           "shear": {**SMALL["shear"], "tangential_damping_ratio": 0.0}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        off = parse_case(raw, "off.toml")
        same = parse_case({**SMALL, "study": {**SMALL["study"], "laws": laws_given}}, "same.toml")
    for text in decks_of(off, "spring")[:2]:
        words = next(line for line in text.splitlines() if line.startswith("pair_style")).split()
        assert (float(words[4]), float(words[5])) == (0.215, 0.0)
    for text in decks_of(same, "spring")[:2]:
        words = next(line for line in text.splitlines() if line.startswith("pair_style")).split()
        assert (float(words[4]), float(words[5])) == (0.215, 0.215)
    builtin = next(line for line in decks_of(off, "spring_builtin")[1].splitlines()
                   if line.startswith("pair_coeff"))
    assert float(builtin.split()[9]) == 0.0          # x_gammat
    same_builtin = next(line for line in decks_of(same, "spring_builtin")[1].splitlines()
                        if line.startswith("pair_coeff"))
    assert float(same_builtin.split()[9]) == pytest.approx(math.sqrt(2.5e7 / 1e8))
    pack_off = deck.render("pack.lmp.j2", deck.pack_context(off, off.specimens()[0]))
    pack_same = deck.render("pack.lmp.j2", deck.pack_context(same, same.specimens()[0]))
    assert pack_off.split("\n", 3)[3] == pack_same.split("\n", 3)[3]   # after the title lines
    # a folder built before the key existed is the same study while the key is unset
    assert same.digest() in same.accepted_digests()
    assert "tangential_damping_ratio" not in json.dumps(same.to_dict())
    assert off.digest() != same.digest()


def test_a_tangential_ratio_pair_granular_cannot_build_is_refused_when_read():
    raw = {**SMALL, "study": {**SMALL["study"], "laws": ["spring_builtin"]},
           "shear": {**SMALL["shear"], "damping_ratio": 0.0, "tangential_damping_ratio": 0.1}}
    with pytest.raises(CaseError, match=r"shear.tangential_damping_ratio = 0.1.*multiple of the normal"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            parse_case(raw, "bad.toml")
    raw["engine"] = {"name": "liggghts"}
    raw["study"] = {**SMALL["study"], "laws": ["hertz_mindlin"]}
    raw["shear"] = {**SMALL["shear"], "tangential_damping_ratio": 0.1}
    with pytest.raises(CaseError, match=r"shear.tangential_damping_ratio.*restitution"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            parse_case(raw, "bad.toml")


def test_the_box_start_up_ramp_is_a_velocity_rising_over_the_steps_python_counts():
    """shear.ramp_m: the lower half's velocity rises linearly to V over R = 2 ramp / (V dt)
    steps, and the hard limit comes (R - 1) / 2 steps later than without it; unset, the
    box moves at V from the first step (the paper's)."""
    raw = {**SMALL, "shear": {**SMALL["shear"], "ramp_m": 0.0002}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        ramped = parse_case(raw, "ramp.toml")
        steady = parse_case(SMALL, "steady.toml")
    step_m = 0.01 * 4e-7
    ramp_steps = round(2 * 0.0002 / step_m)                     # 100 000 steps
    # by hand: the box moves step_m k / R in its step k <= R, so after N >= R steps it has
    # moved step_m (N - (R - 1) / 2); the 1 mm limit is reached at N = 250 000 + 49 999.5
    assert deck.shear_plan(ramped).ramp_steps == ramp_steps == 100_000
    assert deck.shear_plan(ramped).max_steps == 250_000 + 50_000
    assert deck.shear_plan(steady).max_steps == 250_000 and deck.shear_plan(steady).ramp_steps == 0
    shear = decks_of(ramped, "spring")[1]
    assert ("variable        shear_vx equal 0.01*((step<100000)*step/100000+(step>=100000))"
            in shear)
    assert "move variable NULL v_shear_still NULL v_shear_vx v_shear_still NULL units box" in shear
    assert "move linear 0.01 0.0 0.0" in decks_of(steady, "spring")[1]
    # a folder built before the key existed is the same study while the key is unset
    assert "ramp_m" not in json.dumps(steady.to_dict()) and ramped.digest() != steady.digest()


def test_a_ramp_as_long_as_the_shear_before_the_stop_rule_looks_is_refused():
    raw = {**SMALL, "shear": {**SMALL["shear"], "ramp_m": 0.001}}
    with pytest.raises(CaseError, match=r"shear.ramp_m = 0.001.*still speeding up"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            parse_case(raw, "ramp.toml")
    raw = {**SMALL, "engine": {"name": "liggghts"}, "study": {**SMALL["study"], "laws": ["spring"]},
           "shear": {**SMALL["shear"], "ramp_m": 0.0002}}
    with pytest.raises(CaseError, match=r"shear.ramp_m.*liggghts"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            parse_case(raw, "ramp.toml")


def test_a_segment_longer_than_any_shear_is_the_whole_shear():
    from shearbox.model.case import case_from_dict, load_case
    from shearbox import paths
    quick = load_case(paths.REPO_DIR / "cases" / "quick.toml")
    data = quick.model.model_dump(mode="json")
    data["shear"]["segment_m"] = 1e300
    plan = deck.shear_plan(case_from_dict(data))
    assert plan.segment_steps == plan.max_steps
