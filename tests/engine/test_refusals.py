"""gran/distance refuses input on which it would compute wrong forces, naming the value."""

from __future__ import annotations

import pytest

from engine_helpers import run_lammps

pytestmark = pytest.mark.lammps

GOOD_STYLE = "pair_style gran/distance 1e8 2.5e7 0.215 0.215 0.51"


def deck(style=GOOD_STYLE, coeff="pair_coeff * *", dimension=2, comm="comm_modify vel yes",
         nve="fix 1 all nve/sphere disc"):
    zlo, zhi = (-0.001, 0.001) if dimension == 2 else (-0.01, 0.01)
    lines = [
        "units si", f"dimension {dimension}", "atom_style sphere", "boundary p p p",
        f"region box block -0.01 0.01 -0.01 0.01 {zlo} {zhi}", "create_box 1 box",
        "create_atoms 1 single 0 0 0", "create_atoms 1 single 0.0029 0 0",
        "set atom * diameter 0.003",
        "set atom * density/disc 26.5" if dimension == 2 else "set atom * density 2650",
        comm, style, coeff, nve, "timestep 1e-7", "run 1",
    ]
    return "\n".join(line for line in lines if line) + "\n"


CASES = {
    "3d": (deck(dimension=3, nve="fix 1 all nve/sphere"), "2D discs only"),
    "no_ghost_velocity": (deck(comm=""), "comm_modify vel yes"),
    "sphere_inertia": (deck(nve="fix 1 all nve/sphere"), "disc inertia"),
    "negative_kn": (deck(style="pair_style gran/distance -1e8 2.5e7 0.2 0.2 0.5"), "kn must be > 0, got -1e8"),
    "negative_ks": (deck(style="pair_style gran/distance 1e8 -2.5e7 0.2 0.2 0.5"), "ks must be >= 0"),
    "negative_hn": (deck(style="pair_style gran/distance 1e8 2.5e7 -0.2 0.2 0.5"), "hn must be >= 0"),
    "negative_hs": (deck(style="pair_style gran/distance 1e8 2.5e7 0.2 -0.2 0.5"), "hs must be >= 0"),
    "negative_mu": (deck(style="pair_style gran/distance 1e8 2.5e7 0.2 0.2 -0.5"), "mu must be >= 0"),
    "negative_xi": (deck(style=GOOD_STYLE + " xi -1"), "xi must be >= 0, got -1"),
    "negative_cohesion": (deck(style=GOOD_STYLE + " cohesion -2"), "cohesion must be >= 0"),
    "unknown_keyword": (deck(style=GOOD_STYLE + " colour red"), "unknown keyword 'colour'"),
    "bad_tangential": (deck(style=GOOD_STYLE + " tangential sticky"), "got 'sticky'"),
    "bad_mass": (deck(style=GOOD_STYLE + " mass heavy"), "got 'heavy'"),
    "missing_value": (deck(style=GOOD_STYLE + " xi"), "keyword 'xi' needs a value"),
    "too_few": (deck(style="pair_style gran/distance 1e8 2.5e7"), "expected kn ks hn hs mu"),
    "coeff_args": (deck(coeff="pair_coeff * * 1e8"), "pair_coeff takes only"),
    "small_cutoff": (deck(style=GOOD_STYLE + " cutoff 0.001"), "smaller than the largest radius sum"),
    "unknown_walls": (deck(style=GOOD_STYLE + " walls nosuchgroup"), "walls group 'nosuchgroup'"),
    "bad_normal": (deck(style=GOOD_STYLE + " normal hertz"), "normal must be 'linear' or 'power15', got 'hertz'"),
    # keywords that would be silently ignored under the chosen tangential option
    "spring_mass": (deck(style=GOOD_STYLE + " tangential spring mass reduced"),
                    "keyword 'mass' has no effect under tangential spring"),
    "spring_xi": (deck(style=GOOD_STYLE + " tangential spring xi 1"),
                  "keyword 'xi' has no effect under tangential spring"),
    "spring_walls": (deck(style=GOOD_STYLE + " tangential spring walls all"),
                     "keyword 'walls' has no effect under tangential spring"),
    "literal_xi": (deck(style=GOOD_STYLE + " tangential spring_literal xi 1"),
                   "keyword 'xi' has no effect under tangential spring_literal"),
    "reduced_walls": (deck(style=GOOD_STYLE + " mass reduced walls all"),
                      "keyword 'walls' has no effect with mass reduced"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_refused(engine, tmp_path, case):
    text, message = CASES[case]
    out = run_lammps(engine, tmp_path, text, expect_error=True)
    assert "ERROR" in out and message in out, out[-1500:]


def test_good_deck_runs(engine, tmp_path):
    run_lammps(engine, tmp_path, deck())


@pytest.mark.parametrize("extra", ["tangential spring", "tangential spring normal power15",
                                   "normal power15 mass neighbor xi 1 walls all"])
def test_good_options_run(engine, tmp_path, extra):
    run_lammps(engine, tmp_path, deck(style=GOOD_STYLE + " " + extra))


def test_help_lists_gran_distance(engine):
    import subprocess
    out = subprocess.run([str(engine), "-h", "-log", "none"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    section = out.stdout.split("* Pair styles:")[1].split("* Bond styles:")[0]
    names = section.split()
    assert "gran/distance" in names and "gran/hooke/history" in names and "granular" in names
