"""shearbox.laws without the engine: damping inversion and the Hertz match, against formulas."""

from __future__ import annotations

import math

import pytest

from shearbox.laws import (LAW_NAMES, TSUJI_ALPHA_MAX, ContactSpec, hertz_material,
                           pair_commands, tsuji_alpha, tsuji_input_for_alpha)

KN, KS, MU = 1e8, 2.5e7, 0.51


def spec(law="spring", h=0.215, **kw):
    return ContactSpec(law, KN, KS, MU, h, h, 0.008, **kw)


@pytest.mark.parametrize("h", [0.01, 0.215, 0.5, 0.6])
def test_tsuji_inversion_gives_two_h(h):
    assert tsuji_alpha(tsuji_input_for_alpha(2 * h)) == pytest.approx(2 * h, rel=1e-12)


def test_spring_lines():
    lines = pair_commands(spec())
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
    for law in LAW_NAMES:
        kw = {"hertz_working_force_n": 10.0, "hertz_reference_radius_m": 1e-3} if law == "hertz_mindlin" else {}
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
        pair_commands(spec(h=1.0))
    with pytest.raises(ValueError, match="impossible"):
        pair_commands(ContactSpec("spring", KN, KS, MU, 0.0, 0.2, 0.008))
    assert TSUJI_ALPHA_MAX == pytest.approx(1.2728)
    with pytest.raises(ValueError, match="hertz_working_force_n"):
        ContactSpec("hertz_mindlin", KN, KS, MU, 0.2, 0.2, 0.008)
