"""Sliding at the Coulomb limit on LIGGGHTS, with the contact lines shearbox writes for the
``spring`` law: one disc held still, the other pressed into it and moved tangentially at
constant speed (fix move). Before the cap the tangential force is k_s times the slip; once
k_s s exceeds mu F_n it stays at mu F_n (F_n the current normal force), to rounding. The
contact dump shearbox writes on LIGGGHTS (templates/liggghts/contacts.lmp.j2) counts the
contact as sliding exactly where k_s s passes mu F_n."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from shearbox.io import dumps
from shearbox.engines import liggghts
from shearbox.physics.laws import ContactSpec
from shearbox.io.templating import render_lines

pytestmark = pytest.mark.liggghts

RADIUS = 1.5e-3
KN, KS, MU = 1.0e8, 2.5e7, 0.51
OVERLAP = 1e-5          # F_n = k_n x overlap = 1000 N
SPEED, DT, STEPS = 1.0, 1e-8, 6000      # the cap is reached at about 2e-5 m of slip


def test_spring_slides_at_the_coulomb_limit(liggghts_exe, tmp_path):
    mass = 26.5 * math.pi * RADIUS**2
    spec = ContactSpec("spring", KN, KS, MU, 0.0, 0.0, 4 * RADIUS)
    lines = liggghts.contact_lines(spec, mass, {1: mass, 2: mass, 3: mass, 4: mass})
    x0 = RADIUS - OVERLAP / 2
    deck = "\n".join([
        "units si", "dimension 2", "boundary f f p", "atom_style granular",
        "atom_modify map array", "newton off",
        "region box block -0.01 0.01 -0.01 0.01 -0.002 0.002 units box",
        "create_box 4 box",
        f"create_atoms 1 single {-x0!r} 0 0 units box",
        f"create_atoms 1 single {x0!r} 0 0 units box",
        f"set atom * diameter {2 * RADIUS!r}", "set type 1 density 26.5",
        *lines,
        "neighbor 0.0005 bin", "neigh_modify delay 0",
        "group mover id 2",
        # disc 1 has no integrator (held still); disc 2 slides along y
        f"fix slide mover move linear 0 {SPEED!r} 0 units box",
        "fix flat all enforce2d", f"timestep {DT!r}",
        "variable s equal step",
        *[f"variable {n} equal {n[:-1]}[{n[-1]}]" for n in ("fx1", "fy1", "x1", "y1", "x2", "y2")],
        'fix out all print 100 "${s} ${fx1} ${fy1} ${x1} ${y1} ${x2} ${y2}" file series.txt screen no',
        "compute contact_forces all pair/gran/local force_normal force_tangential",
        *render_lines("liggghts/contacts.lmp.j2",
                      {"contacts_every": 100, "contacts_file": "contacts.local"}),
        f"run {STEPS}", "",
    ])
    (tmp_path / "in.test").write_text(deck)
    proc = subprocess.run([str(liggghts_exe), "-in", "in.test", "-log", "log.test", "-nocite",
                           "-screen", "none"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    log = (tmp_path / "log.test").read_text() if (tmp_path / "log.test").exists() else ""
    assert proc.returncode == 0 and "ERROR" not in log, log[-2000:]
    step, fx, fy, x1, y1, x2, y2 = np.loadtxt(tmp_path / "series.txt", comments="#").T
    dx, dy = x2 - x1, y2 - y1
    dist = np.hypot(dx, dy)
    nx, ny = dx / dist, dy / dist
    f_n = -(fx * nx + fy * ny)             # force on disc 1 pushes it away from disc 2
    f_t = np.abs(-fx * ny + fy * nx)
    slip = SPEED * step * DT
    sticking = KS * slip < 0.9 * MU * f_n
    assert sticking[1:5].all() and not sticking[-10:].any()
    # elastic before the cap (the normal turns a little with the slip)
    np.testing.assert_allclose(f_t[1:5], KS * slip[1:5], rtol=1e-3)
    # at the cap: mu F_n
    np.testing.assert_allclose(f_t[-10:], MU * f_n[-10:], rtol=1e-9)
    assert f_n[-1] == pytest.approx(KN * (2 * RADIUS - dist[-1]), rel=1e-6)
    # the dump's count: no contact at the cap while k_s s < mu F_n, the one contact at it after
    shares = dumps.sliding_shares(tmp_path / "contacts.local", MU)
    steps = step.astype(int)
    assert set(steps) <= set(shares)       # (and step 0, which the print skips)
    capped = KS * slip >= MU * f_n
    clear = np.abs(KS * slip - MU * f_n) > 0.01 * MU * f_n     # not at the turning point itself
    assert [shares[s] for s in steps[clear]] == [1.0 if c else 0.0 for c in capped[clear]]
    assert capped.any() and (~capped).any()
