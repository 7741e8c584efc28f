"""Readers of the engines' dump files that the analysis counts from."""

from __future__ import annotations

import math
from pathlib import Path

#: a contact is at the Coulomb limit when |f_t| >= (1 - SLIDING_TOLERANCE) mu |f_n|: while
#: sliding LIGGGHTS scales the tangential force to mu |f_n| exactly, and the dumps carry 10
#: significant digits (templates/liggghts/contacts.lmp.j2)
SLIDING_TOLERANCE = 1e-6


def sliding_shares(path: str | Path, mu: float) -> dict[int, float]:
    """The share of contacts at the Coulomb limit in each frame of a contact dump
    (templates/liggghts/contacts.lmp.j2: ``dump local`` of ``compute pair/gran/local
    force_normal force_tangential``, the x and y components of each). Every pair with a
    normal force is a contact (an overlapping pair has one, the others none), as
    gran/distance counts them. A frame cut short (a killed run) is left out; a step dumped
    twice (a resumed shear) keeps its last frame."""
    shares: dict[int, float] = {}
    lines = Path(path).read_text(errors="replace").splitlines()
    i = 0
    while i < len(lines):
        if lines[i].strip() != "ITEM: TIMESTEP":
            i += 1
            continue
        try:
            step = int(lines[i + 1])
            count = int(lines[i + 3])
        except (IndexError, ValueError):
            break
        start = i + 9          # TIMESTEP, N, NUMBER OF ENTRIES, n, BOX BOUNDS + 3, ENTRIES
        rows = [line.split() for line in lines[start:start + count]]
        i = start + count
        if len(rows) < count or any(len(row) != 4 for row in rows):
            break
        forces = [[float(x) for x in row] for row in rows]
        normal = [math.hypot(fx, fy) for fx, fy, _, _ in forces]
        tangential = [math.hypot(tx, ty) for _, _, tx, ty in forces]
        touching = [(fn, ft) for fn, ft in zip(normal, tangential) if fn > 0.0]
        at_cap = sum(ft >= (1.0 - SLIDING_TOLERANCE) * mu * fn for fn, ft in touching)
        shares[step] = at_cap / len(touching) if touching else math.nan
    return shares
