"""Writing tiny decks, running lmp_shearbox on them and reading what they print: the deck
header, runner and thermo reader are the package's (shearbox.studies.pages.two_discs, which the
distance-law measurements of bench/ run on too); the dump reader and the pair lines are
the engine tests' own."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shearbox.studies.pages.two_discs import (AREAL_DENSITY, KN, KS, MU, EngineError,  # noqa: F401
                                      disc_mass, header, run_lammps, thermo_table)


def read_dump(path: Path) -> dict[str, np.ndarray]:
    """The last frame of a `dump custom` text file, sorted by id."""
    lines = path.read_text().splitlines()
    start = max(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    names = lines[start].split()[2:]
    data = np.array([[float(v) for v in line.split()] for line in lines[start + 1 :]])
    data = data[np.argsort(data[:, names.index("id")])]
    return {n: data[:, k] for k, n in enumerate(names)}



def gran_distance(tangential="distance", mass="neighbor", hn=0.215, hs=0.215, extra="",
                  kn=KN, ks=KS, mu=MU, cutoff=0.01) -> list[str]:
    return [
        "comm_modify vel yes",
        f"pair_style gran/distance {kn!r} {ks!r} {hn!r} {hs!r} {mu!r} tangential {tangential} "
        f"mass {mass} cutoff {cutoff!r} {extra}".strip(),
        "pair_coeff * *",
    ]
