"""shearbox.physics.laws without the engine: damping inversion and the Hertz match, against formulas."""

from __future__ import annotations

import math

import pytest

from shearbox.physics.laws import (LAWS, laws_reading, TSUJI_ALPHA_MAX, ContactSpec, hertz_material,
                           pair_commands, tangent_stiffness, tsuji_alpha,
                           tsuji_input_for_alpha)

KN, KS, MU = 1e8, 2.5e7, 0.51


def spec(law="spring", h=0.215, **kw):
    return ContactSpec(law, KN, KS, MU, h, h, 0.008, **kw)


@pytest.mark.parametrize("h", [0.01, 0.215, 0.5, 0.6])
def test_tsuji_inversion_gives_two_h(h):
    assert tsuji_alpha(tsuji_input_for_alpha(2 * h)) == pytest.approx(2 * h, rel=1e-12)


def test_spring_builtin_lines():
    lines = pair_commands(spec("spring_builtin"))
    assert lines[0] == "comm_modify vel yes"
    words = lines[2].split()
    assert words[:3] == ["pair_coeff", "*", "*"] and "tsuji" in words
    xgammat = float(words[words.index("linear_history") + 2])
    assert xgammat == pytest.approx(math.sqrt(KS / KN))  # h_s = h_n


def test_hertz_matches_kn_ks_at_working_force():
    fw, r = 20.0, 1.5e-3
    hm = hertz_material(spec("hertz_mindlin", hertz_working_force_n=fw, hertz_reference_radius_m=r))
    big_k = 4 / 3 * hm["E"] / (2 * (1 - hm["nu"] ** 2))
    reff = r / 2
    delta = fw / KN
    assert big_k * math.sqrt(reff) * delta**1.5 == pytest.approx(fw, rel=1e-12)  # F(δ_w) = F_w
    a = math.sqrt(reff * delta)
    assert hm["kt"] * a == pytest.approx(KS, rel=1e-12)


def test_every_law_has_commands():
    for law in LAWS:
        kw = ({"hertz_working_force_n": 10.0, "hertz_reference_radius_m": 1e-3}
              if LAWS[law].takes("hertz_working_force_n") else {})
        assert any(line.startswith("pair_style") for line in pair_commands(spec(law, **kw)))


@pytest.mark.parametrize("bad", [
    dict(law="frictionless"), dict(kn_n_per_m=-1.0), dict(mu=-0.1), dict(damping_ratio_normal=-0.2),
    dict(mass="heavy"), dict(xi=float("nan")), dict(max_contact_distance_m=0.0),
])
def test_bad_specs_raise(bad):
    args = dict(law="distance", kn_n_per_m=KN, ks_n_per_m=KS, mu=MU, damping_ratio_normal=0.2,
                damping_ratio_tangential=0.2, max_contact_distance_m=0.008)
    args.update(bad)
    with pytest.raises(ValueError):
        ContactSpec(**args)


def test_impossible_granular_damping_raises():
    with pytest.raises(ValueError, match="reference_mass_kg"):
        pair_commands(spec("spring_builtin", h=1.0))
    with pytest.raises(ValueError, match="impossible"):
        pair_commands(ContactSpec("spring_builtin", KN, KS, MU, 0.0, 0.2, 0.008))
    assert TSUJI_ALPHA_MAX == pytest.approx(1.2728)
    with pytest.raises(ValueError, match="hertz_working_force_n"):
        ContactSpec("hertz_mindlin", KN, KS, MU, 0.2, 0.2, 0.008)


def test_spring_is_gran_distance_with_only_its_keywords():
    lines = pair_commands(spec("spring"))
    assert lines[0] == "comm_modify vel yes" and lines[2] == "pair_coeff * *"
    words = lines[1].split()
    assert words[:2] == ["pair_style", "gran/distance"]
    assert words[words.index("tangential") + 1] == "spring"
    assert words[words.index("normal") + 1] == "linear"
    for absent in ("mass", "xi", "walls"):
        assert absent not in words
    distance = pair_commands(spec("distance", wall_group="walls"))[1].split()
    assert distance[distance.index("mass") + 1] == "neighbor"
    assert float(distance[distance.index("xi") + 1]) == 2.0
    assert distance[distance.index("walls") + 1] == "walls"


@pytest.mark.parametrize("law,kw,message", [
    ("spring", {"mass": "neighbor"}, "mass = 'neighbor' has no effect under law 'spring'"),
    ("spring", {"xi": 2.0}, "xi = 2.0 has no effect"),
    ("spring", {"wall_group": "walls"}, "wall_group = 'walls' has no effect"),
    ("spring_literal", {"mass": "reduced"}, "has no effect under law 'spring_literal'"),
    ("spring_builtin", {"xi": 1.0}, "has no effect under law 'spring_builtin'"),
    ("distance", {"mass": "reduced", "wall_group": "walls"}, "no effect with mass 'reduced'"),
    ("spring", {"reference_mass_kg": 1e-4}, "reference_mass_kg = 0.0001 has no effect"),
    ("distance", {"hertz_working_force_n": 3.0}, "hertz_mindlin only"),
    ("spring_builtin", {"normal_reading": "power15"}, "hooke normal model is linear"),
    ("hertz_mindlin", {"normal_reading": "power15", "hertz_working_force_n": 3.0,
                       "hertz_reference_radius_m": 1e-3}, "its own Hertzian reading"),
    ("spring", {"normal_reading": "cubic"}, "normal_reading must be one of"),
])
def test_options_without_effect_are_refused(law, kw, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ContactSpec(law, KN, KS, MU, 0.2, 0.2, 0.008, **kw)


def test_power15_lines_and_tangent_stiffness():
    for law in laws_reading("power15"):
        words = pair_commands(spec(law, normal_reading="power15"))[1].split()
        assert words[words.index("normal") + 1] == "power15"
    # F = k delta^1.5 at F: delta = (F/k)^(2/3); dF/ddelta = 1.5 k delta^0.5
    k, force = 1e9, 12.0
    delta = (force / k) ** (2 / 3)
    assert tangent_stiffness(k, "power15", force) == pytest.approx(1.5 * k * delta**0.5, rel=1e-12)
    assert tangent_stiffness(k, "linear") == k
    with pytest.raises(ValueError, match="working force"):
        tangent_stiffness(k, "power15")
