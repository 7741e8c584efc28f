"""The incremental spring of gran/distance (``tangential spring``, shearbox's law ``spring``).

Against independent solutions, and against pair granular's ``linear_history`` (the law
``spring_builtin``) within stated tolerances, each difference explained:

* head-on: the same normal forces to 1e-9 (no tangential force);
* an oblique impact of two equal discs that sticks, then slips as the normal force falls:
  the stick phase against the closed form, the slip phase exactly at the cap, and the
  whole impact against linear_history;
* a loaded contact turned through 90 degrees keeps its tangential force in its tangent
  plane (the spring turns with the normal);
* a contact at rest at the cap whose normal load then drops keeps the sign of its force;
* the springs survive ``write_restart`` / ``read_restart`` into a new process (serial and
  2 ranks): the same forces as a run split inside one process, to round-off;
  undamped, the same as an unbroken run.

(A disc pushed sideways below the cap stops at F / k_s, where the memoryless laws creep:
tests/engine/test_distance_creep.py, ``test_spring_law_stops_at_f_over_ks``.)

Oblique impact, undamped, stick phase: the slip velocity of the contact, vs, obeys
m_t vs' = -f_s with the tangential mass of two equal discs m_t = m/6 (translation 2/m and
rotation 2 a^2/I = 4/m per unit force), so f_s = k_s (vs0 / w_t) sin(w_t t),
w_t = sqrt(6 k_s / m), while the normal force is k_n (v_n / w_n) sin(w_n t), w_n =
sqrt(2 k_n / m). The contact sticks while |f_s| <= mu f_n: from the start (k_s |vs0| <
mu k_n v_n) until the normal force, which falls to zero first (w_t < w_n), meets it.

Differences from linear_history, all measured here:
1. Cap: pair granular caps at mu |F_n| of the total normal force, so once the unclipped
   normal dashpot pulls at the end of a damped contact (f_n > 0) it keeps a tangential
   force of up to mu |f_n|; gran/distance caps at C + mu max(0, -f_n), i.e. zero then.
   At h = 0.215 that is the last 14 % of this impact, and it leaves the spins 2 % apart.
2. Lever: pair granular's torque uses r - delta/2, gran/distance the paper's a_i; the
   relative difference is delta/(2a) ~ 1e-4 here.
3. Sign at the cap: both take the trial force's direction (pair granular rescales the
   trial vector, which in 2D is the same), not sgn(slip).
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from scipy.optimize import brentq

from engine_helpers import KN, KS, MU, disc_mass, header, read_dump, run_lammps, thermo_table
from shearbox.physics.laws import ContactSpec, pair_commands
from test_parallel_momentum import data_file, packing

pytestmark = pytest.mark.lammps

R = 1.5e-3
M = disc_mass(R)
VN, VT = 0.2, 0.1       # approach speed and tangential speed of A (B at rest)
DT = 4e-9


def oblique(engine, folder, lines, vn=VN, vt=VT, dt=DT, steps=1200):
    """A (id 1) at (-R, 0) moving (vn, vt) onto B (id 2) at (R, 0) at rest: per step the
    centre distance and the normal (paper's sign) and tangential force on A in the
    contact's current frame, and the final velocities and spins."""
    gap = 1e-8
    x0 = R + gap / 2
    deck = header() + "\n".join([
        f"create_atoms 1 single {-x0!r} 0 0",
        f"create_atoms 1 single {x0!r} 0 0",
        f"set atom * diameter {2 * R!r}",
        "set atom * density/disc 26.5",
        "velocity all set 0 0 0",
        f"set atom 1 vx {vn!r} vy {vt!r}",
        *lines,
        "fix 1 all nve/sphere disc",
        "fix 2 all enforce2d",
        "compute om all property/atom omegaz",
        "variable xa equal x[1]", "variable ya equal y[1]",
        "variable xb equal x[2]", "variable yb equal y[2]",
        "variable fx equal fx[1]", "variable fy equal fy[1]",
        "variable wa equal c_om[1]", "variable wb equal c_om[2]",
        "variable vya equal vy[1]", "variable vyb equal vy[2]",
        f"timestep {dt!r}",
        "thermo_style custom step v_xa v_ya v_xb v_yb v_fx v_fy v_wa v_wb v_vya v_vyb",
        "thermo_modify format float %.17g",
        "thermo 1",
        f"run {steps}",
    ]) + "\n"
    d = thermo_table(run_lammps(engine, folder, deck))[-1]
    nx, ny = d["v_xb"] - d["v_xa"], d["v_yb"] - d["v_ya"]
    r = np.hypot(nx, ny)
    nx, ny = nx / r, ny / r
    return {
        "t": d["Step"] * dt, "r": r,
        "fn": d["v_fx"] * nx + d["v_fy"] * ny,      # on A along n: < 0 in compression
        "fs": -d["v_fx"] * ny + d["v_fy"] * nx,     # on A along s = (-ny, nx)
        "wa": d["v_wa"][-1], "wb": d["v_wb"][-1], "vya": d["v_vya"][-1], "vyb": d["v_vyb"][-1],
    }


def spec(law, h):
    return ContactSpec(law, KN, KS, MU, h, h, 4 * R)


def test_oblique_impact_sticks_then_slips_against_the_closed_form(engine, tmp_path):
    out = oblique(engine, tmp_path, pair_commands(spec("spring", 0.0)))
    w_n, w_t = math.sqrt(2 * KN / M), math.sqrt(6 * KS / M)
    vs0 = -VT                                   # (v_B - v_A).s with s = +y
    assert KS * abs(vs0) < MU * KN * VN         # sticks at first
    contact = out["r"] < 2 * R
    k = contact.nonzero()[0]
    # start of the contact between the steps around the first overlap
    r0, r1 = out["r"][k[0] - 1], out["r"][k[0]]
    t0 = out["t"][k[0] - 1] + (r0 - 2 * R) / (r0 - r1) * DT
    tau = out["t"] - t0
    fs_exact = KS * vs0 / w_t * np.sin(w_t * tau)
    fn_exact = -KN * VN / w_n * np.sin(w_n * tau)
    # slip onset: the tangential spring meets the falling cap
    onset = brentq(lambda t: KS * abs(vs0) / w_t * math.sin(w_t * t)
                   - MU * KN * VN / w_n * math.sin(w_n * t), 0.5 * math.pi / w_n, math.pi / w_n)
    at_cap = contact & (np.abs(np.abs(out["fs"]) - MU * np.abs(out["fn"]))
                        <= 1e-12 * MU * np.abs(out["fn"]).max())
    first_slip = tau[at_cap.nonzero()[0][0]]
    peak = np.abs(fs_exact).max()
    stick = contact & (tau < onset - 2 * DT)
    err = np.abs(out["fs"][stick] - fs_exact[stick]).max() / peak
    print(f"\nstick phase: |f_s - closed form| <= {err:.2e} of the peak {peak:.4f} N; "
          f"slip from {first_slip * 1e6:.4f} us (closed form {onset * 1e6:.4f} us), "
          f"{at_cap.sum()} steps at the cap, contact {contact.sum()} steps")
    assert err < 5e-3                           # O(w dt) of the time discretisation
    assert np.abs(out["fn"][stick] - fn_exact[stick]).max() < 5e-3 * KN * VN / w_n
    assert not at_cap[stick].any()              # no sliding before the onset
    assert first_slip == pytest.approx(onset, abs=3 * DT)
    # from the onset to the end it slides, exactly at the cap, against the slip
    sliding = contact & (tau > onset + 3 * DT)
    assert sliding.sum() > 10 and at_cap[sliding].all()
    assert (out["fs"][sliding] < 0).all()


@pytest.mark.parametrize("h", [0.0, 0.215])
def test_head_on_against_linear_history(engine, tmp_path, h):
    """Head-on there is no tangential force: the same normal law, the same numbers
    (each also against the formulas in tests/engine/test_head_on.py)."""
    ours = oblique(engine, tmp_path / "gran_distance", pair_commands(spec("spring", h)), vt=0.0)
    ref = oblique(engine, tmp_path / "granular", pair_commands(spec("spring_builtin", h)), vt=0.0)
    scale = np.abs(ref["fn"]).max()
    assert np.abs(ours["fn"] - ref["fn"]).max() <= 1e-9 * scale
    assert np.abs(ours["fs"]).max() <= 1e-12 * scale and np.abs(ref["fs"]).max() <= 1e-12 * scale
    assert ours["wa"] == 0.0 and ref["wa"] == 0.0


@pytest.mark.parametrize("h", [0.0, 0.215])
def test_oblique_impact_against_linear_history(engine, tmp_path, h):
    ours = oblique(engine, tmp_path / "gran_distance", pair_commands(spec("spring", h)))
    ref = oblique(engine, tmp_path / "granular", pair_commands(spec("spring_builtin", h)))
    scale = np.abs(ref["fs"]).max()
    pressed = (ours["r"] < 2 * R) & (ours["fn"] < 0) & (ref["fn"] < 0)
    pulling = (ours["r"] < 2 * R) & (ours["fn"] > 0)
    diff = np.abs(ours["fs"][pressed] - ref["fs"][pressed]).max() / scale
    ends = {key: (ours[key], ref[key]) for key in ("wa", "wb", "vya", "vyb")}
    print(f"\nh = {h}: |f_s - linear_history| <= {diff:.2e} of max |f_s| while pressed; "
          f"{pulling.sum()} steps with a pulling normal force; after the impact "
          + ", ".join(f"{k} {a:.6g} / {b:.6g}" for k, (a, b) in ends.items()))
    # 2. the levers differ by delta / (2 a) ~ 1e-4
    assert diff < 1e-3
    # the normal forces are the same law; they part by 1e-8 once the tangential forces do
    assert np.abs(ours["fn"] - ref["fn"]).max() <= 1e-6 * np.abs(ref["fn"]).max()
    if h == 0.0:
        assert pulling.sum() == 0
        for key, (a, b) in ends.items():
            assert a == pytest.approx(b, rel=1e-3), key
    else:
        # 1. the damped contact ends pulling: pair granular keeps mu |f_n|, we have zero
        assert pulling.sum() > 10
        assert np.abs(ours["fs"][pulling]).max() < 1e-12 * scale   # zero up to the frame's round-off
        assert (np.abs(ref["fs"][pulling]) <= MU * ref["fn"][pulling] * (1 + 1e-9)).all()
        assert np.abs(ref["fs"][pulling]).max() > 0.05 * scale
        # which leaves the spins a few percent apart
        assert ours["wa"] == pytest.approx(ref["wa"], rel=0.05)


# --------------------------------------------------------------- a turning contact

RB = 2.0e-3
DELTA0 = 1.0e-5


def test_spring_turns_with_the_contact(engine, tmp_path):
    """A (r 1.5 mm) on B (r 2 mm), overlap 1e-5 m. First A is moved along the contact so
    that its spring holds f0 below the cap; then A is carried round B's centre through
    90 degrees (fix move rotate, which also spins A at the orbit rate Omega) while B
    spins at Omega (a_B - delta) / a_B, which makes the slip vs = Omega d - (a_A Omega +
    a_B w_B) exactly zero: the contact turns without slipping. The spring must keep f0
    along the turning s, so the force on A turns with the contact: from (f0, k_n delta)
    to (-k_n delta, f0). A spring kept as a fixed vector in space would instead be along
    the new normal, with no tangential part left."""
    ra = 1.5e-3
    dist = ra + RB - DELTA0
    u, steps1, dt = 0.02, 100, 1e-8
    f0 = KS * u * steps1 * dt                   # 0.5 N; the cap is 510 N
    period = 4e-4
    omega = 2 * math.pi / period
    steps2 = int(round(period / 4 / dt))        # a quarter turn
    omega_b = omega * (RB - DELTA0) / RB
    lines = pair_commands(ContactSpec("spring", KN, KS, MU, 0.0, 0.0, 2 * (ra + RB)))
    deck = header(ntypes=2) + "\n".join([
        f"create_atoms 1 single 0 {dist!r} 0",
        "create_atoms 2 single 0 0 0",
        f"set atom 1 diameter {2 * ra!r}",
        f"set atom 2 diameter {2 * RB!r}",
        "set atom * density/disc 26.5",
        "velocity all set 0 0 0",
        *lines,
        "group a id 1",
        "compute tq all property/atom tqz",
        "variable xa equal x[1]", "variable ya equal y[1]",
        "variable fx equal fx[1]", "variable fy equal fy[1]", "variable tqa equal c_tq[1]",
        f"timestep {dt!r}",
        "thermo_style custom step v_xa v_ya v_fx v_fy v_tqa",
        "thermo_modify format float %.17g",
        "thermo 1",
        # A slides -x over B: B moves +x = +s relative to A (n = -y from A to B)
        f"fix load a move linear {-u!r} 0 0 units box",
        f"run {steps1}",
        "unfix load",
        f"set atom 2 omega 0 0 {omega_b!r}",
        f"fix turn a move rotate 0 0 0 0 0 1 {period!r} units box",
        f"run {steps2}",
    ]) + "\n"
    blocks = thermo_table(run_lammps(engine, tmp_path, deck))
    first, turn = blocks[0], blocks[-1]

    def frame(block, k):
        x, y = block["v_xa"][k], block["v_ya"][k]
        r = math.hypot(x, y)
        nx, ny = -x / r, -y / r                 # from A to B (B at the origin)
        fx, fy = block["v_fx"][k], block["v_fy"][k]
        return fx * nx + fy * ny, -fx * ny + fy * nx, r

    fn1, fs1, _ = frame(first, -1)
    fn2, fs2, r2 = frame(turn, -1)
    delta = ra + RB - r2
    turned = omega * steps2 * dt
    print(f"\nloaded: f_s {fs1:.9g} N (k_s u t = {f0:.9g}); after {math.degrees(turned):.1f} "
          f"deg: f_s {fs2:.9g} N along the turned s, force on A ({turn['v_fx'][-1]:.6g}, "
          f"{turn['v_fy'][-1]:.6g}) N")
    assert fs1 == pytest.approx(f0, rel=1e-4)   # the contact tilts by 2e-8 m / 3.5 mm
    assert turned == pytest.approx(math.pi / 2, rel=1e-9)
    assert delta == pytest.approx(DELTA0, rel=1e-6)
    # the slip left by the loading (A's orbit radius is 6e-14 m off) is 1e-9 m/s: 4e-6 of f0
    slip = omega * r2 - (ra * omega + RB * omega_b)
    assert fs2 == pytest.approx(fs1 + KS * slip * steps2 * dt, rel=1e-7)
    assert fs2 == pytest.approx(fs1, rel=1e-5)
    assert fn2 == pytest.approx(-KN * delta, rel=1e-6)
    # the force on A has turned with the contact: by the angle A went round B
    def angle(x1, y1, x0, y0):                  # from (x0, y0) to (x1, y1), in (-pi, pi]
        return (math.atan2(y1, x1) - math.atan2(y0, x0) + math.pi) % (2 * math.pi) - math.pi

    turned_contact = angle(turn["v_xa"][-1], turn["v_ya"][-1],
                           first["v_xa"][-1], first["v_ya"][-1])
    turned_force = angle(turn["v_fx"][-1], turn["v_fy"][-1],
                         first["v_fx"][-1], first["v_fy"][-1])
    assert turned_contact == pytest.approx(math.pi / 2, abs=1e-4)
    assert turned_force == pytest.approx(turned_contact, abs=1e-8)
    assert turn["v_tqa"][-1] == pytest.approx(fs2 * ra, rel=1e-6)


def test_unloading_at_the_cap_keeps_the_sign(engine, tmp_path):
    """A contact loaded to the cap and then held still while its overlap shrinks: the
    force follows the falling cap with the sign it had (the trial force's), where
    sgn(slip) = 0 would have dropped it to zero."""
    ra = 1.5e-3
    delta_a, delta_b = 1.0e-5, 0.5e-5
    dt = 1e-8
    lines = pair_commands(ContactSpec("spring", KN, KS, MU, 0.0, 0.0, 2 * (ra + RB)))
    deck = header(ntypes=2) + "\n".join([
        f"create_atoms 1 single 0 {ra + RB - delta_a!r} 0",
        "create_atoms 2 single 0 0 0",
        f"set atom 1 diameter {2 * ra!r}",
        f"set atom 2 diameter {2 * RB!r}",
        "set atom * density/disc 26.5",
        "velocity all set 0 0 0",
        *lines,
        "variable fx equal fx[1]", "variable fy equal fy[1]",
        f"timestep {dt!r}",
        "thermo_style custom step v_fx v_fy",
        "thermo_modify format float %.17g",
        "thermo 1",
        "set atom 1 vx -20.0",                # slip +s: 5 N a step, at the cap in 102 steps
        "run 200",
        "set atom 1 vx 0.0",
        f"set atom 1 y {ra + RB - delta_b!r}",  # the overlap halves, nothing moves
        "run 20",
    ]) + "\n"
    blocks = thermo_table(run_lammps(engine, tmp_path, deck))
    loaded, unloaded = blocks[0]["v_fx"][-1], blocks[-1]["v_fx"][-1]
    print(f"\nat the cap {loaded:.6g} N (mu k_n delta = {MU * KN * delta_a:.6g}); "
          f"after unloading {unloaded:.6g} N (cap {MU * KN * delta_b:.6g})")
    assert loaded == pytest.approx(MU * KN * delta_a, rel=1e-9)
    assert unloaded == pytest.approx(MU * KN * delta_b, rel=1e-9)
    assert blocks[-1]["v_fy"][-1] == pytest.approx(KN * delta_b, rel=1e-9)


# --------------------------------------------------------------- restart

N1, N2 = 200, 200


def _packing_deck(pair_lines, body):
    return "\n".join([
        "units si", "dimension 2", "atom_style sphere", "boundary p p p", "newton off",
        "read_data packing.data", "set atom * density/disc 26.5", *pair_lines,
        "fix 1 all nve/sphere disc", "fix 2 all enforce2d", "timestep 2e-7",
        *body,
        "write_dump all custom forces.dump id fx fy tqz modify sort id format float %.17g",
    ]) + "\n"


def _restart_decks(pair_lines):
    first = _packing_deck(pair_lines, [f"run {N1}", "write_restart split.restart"])
    second = "\n".join([
        "read_restart split.restart", *pair_lines,
        "fix 1 all nve/sphere disc", "fix 2 all enforce2d",
        f"run {N2}",
        "write_dump all custom forces.dump id fx fy tqz modify sort id format float %.17g",
    ]) + "\n"
    return first, second


def _run_restart_split(engine, folder, pair_lines, nprocs):
    folder.mkdir(parents=True, exist_ok=True)
    data_file(folder / "packing.data", *packing(unequal=True))
    first, second = _restart_decks(pair_lines)
    run_lammps(engine, folder, first, nprocs=nprocs)
    log = run_lammps(engine, folder, second, nprocs=nprocs)
    return read_dump(folder / "forces.dump"), log


def _run_one_process(engine, folder, pair_lines, split):
    folder.mkdir(parents=True, exist_ok=True)
    data_file(folder / "packing.data", *packing(unequal=True))
    body = [f"run {N1}", f"run {N2}"] if split else [f"run {N1 + N2}"]
    run_lammps(engine, folder, _packing_deck(pair_lines, body))
    return read_dump(folder / "forces.dump")


def _max_rel(a, b):
    """Largest difference of forces and of torques, each relative to its own scale."""
    out = {}
    for col in ("fx", "fy", "tqz"):
        scale = np.max(np.abs(b[col]))
        out[col] = float(np.max(np.abs(a[col] - b[col])) / scale)
    return out


@pytest.mark.parametrize("nprocs", [1, 2])
@pytest.mark.parametrize("h", [0.0, 0.215])
def test_springs_survive_a_restart(engine, tmp_path, h, nprocs):
    """A run split by write_restart / read_restart (a new LAMMPS process) against the same
    run split inside one process and against an unbroken one. Undamped, all three agree
    to round-off: the springs are carried exactly. Damped, the restart agrees with the
    in-process split to round-off, but both differ from the unbroken run: at the start of
    every run LAMMPS recomputes the forces with the full-step velocities v(n), where the
    unbroken run used the half-step v(n - 1/2) of velocity Verlet, so every dashpot
    (every law, pair granular's too) gives a slightly different first force. That is a
    property of splitting a run, not of the springs."""
    if nprocs > 1 and shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    lines = pair_commands(ContactSpec("spring", KN, KS, MU, h, h, 0.01))
    restarted, log = _run_restart_split(engine, tmp_path / "restart", lines, nprocs)
    assert "Resetting peratom fix info from restart file" in log
    assert "NEIGH_HISTORY_GRAN_DISTANCE" in log
    split = _run_one_process(engine, tmp_path / "split", lines, split=True)
    unbroken = _run_one_process(engine, tmp_path / "unbroken", lines, split=False)
    # the springs matter here: without history (zeroed springs) the torques would differ
    fresh = _run_one_process(engine, tmp_path / "fresh", pair_commands(
        ContactSpec("spring_literal", KN, KS, MU, h, h, 0.01)), split=False)
    vs_split = _max_rel(restarted, split)
    vs_unbroken = _max_rel(restarted, unbroken)
    vs_memoryless = _max_rel(restarted, fresh)
    print(f"\nh {h}, {nprocs} rank(s): restart vs in-process split {vs_split}; "
          f"vs unbroken {vs_unbroken}; vs a memoryless law {vs_memoryless}")
    assert vs_memoryless["tqz"] > 0.1
    for col, value in vs_split.items():
        assert value < 1e-9, col
    if h == 0.0:
        for col, value in vs_unbroken.items():
            assert value < 1e-9, col
    else:
        assert vs_unbroken["tqz"] > 1e-9       # the dashpots' restart effect, see above
        assert vs_unbroken["tqz"] < 1e-2
