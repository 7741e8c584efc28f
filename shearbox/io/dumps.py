"""The one reader of the engines' text dumps (``dump local`` and ``dump custom``): the
diagnostics' contact dumps, the LIGGGHTS contact forces the sliding share is counted from,
and the visual frames."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

#: a contact is at the Coulomb limit when |f_t| >= (1 - SLIDING_TOLERANCE) mu |f_n|: while
#: sliding LIGGGHTS scales the tangential force to mu |f_n| exactly, and the dumps carry 10
#: significant digits (templates/liggghts/contacts.lmp.j2)
SLIDING_TOLERANCE = 1e-6

#: the header line that names a frame's columns: ``ITEM: ENTRIES ...`` (dump local) or
#: ``ITEM: ATOMS ...`` (dump custom)
_COLUMN_HEADERS = ("ITEM: ENTRIES", "ITEM: ATOMS")


def read_frames(path: str | Path) -> list[tuple[int, pd.DataFrame]]:
    """Every frame of a text dump -> [(step, table)], the columns named from the frame's
    ENTRIES or ATOMS header. Reading stops at a frame cut short (a killed run) or with a
    row of the wrong length; the frames before it are kept."""
    frames = []
    lines = Path(path).read_text(errors="replace").splitlines()
    i, n = 0, len(lines)
    while i < n:
        if not lines[i].startswith("ITEM: TIMESTEP"):
            i += 1
            continue
        try:
            step = int(lines[i + 1])
            count = int(lines[i + 3])
            j = i + 4
            while not lines[j].startswith(_COLUMN_HEADERS):
                j += 1
        except (IndexError, ValueError):
            break
        columns = lines[j].split()[2:]
        rows = [line.split() for line in lines[j + 1:j + 1 + count]]
        if len(rows) < count or any(len(row) != len(columns) for row in rows):
            break
        try:
            data = np.array(rows, dtype=float).reshape(count, len(columns))
        except ValueError:
            break
        frames.append((step, pd.DataFrame(data, columns=columns)))
        i = j + 1 + count
    return frames


def read_frame(path: str | Path) -> tuple[int, pd.DataFrame] | None:
    """A dump file of one frame -> (step, table with the header's column names), read in
    one pass by pandas (a visual frame holds every disc or contact); None when the file is
    cut short (a killed run)."""
    text = Path(path).read_text(errors="replace")
    lines = text.split("\n", 9)
    if len(lines) < 9 or not lines[0].startswith("ITEM: TIMESTEP"):
        return None
    try:
        step = int(lines[1])
        count = int(lines[3])
    except ValueError:
        return None
    header = lines[8].split()
    if len(header) < 3 or header[0] != "ITEM:":
        return None
    columns = header[2:]
    body = lines[9] if len(lines) > 9 else ""
    if count == 0:
        return step, pd.DataFrame({c: pd.Series(dtype=float) for c in columns})
    table = pd.read_csv(io.StringIO(body), sep=" ", header=None, usecols=range(len(columns)),
                        names=columns, skipinitialspace=True, engine="c")
    table = table.dropna()
    if len(table) < count:
        return None
    return step, table


def sliding_shares(path: str | Path, mu: float) -> dict[int, float]:
    """The share of contacts at the Coulomb limit in each frame of a contact dump
    (templates/liggghts/contacts.lmp.j2: ``dump local`` of ``compute pair/gran/local
    force_normal force_tangential``, the x and y components of each). Every pair with a
    normal force is a contact (an overlapping pair has one, the others none), as
    gran/distance counts them. A frame cut short (a killed run) is left out; a step dumped
    twice (a resumed shear) keeps its last frame."""
    shares: dict[int, float] = {}
    for step, frame in read_frames(path):
        if frame.shape[1] != 4:
            break
        fx, fy, tx, ty = (frame.iloc[:, k].to_numpy() for k in range(4))
        normal, tangential = np.hypot(fx, fy), np.hypot(tx, ty)
        touching = normal > 0.0
        at_cap = int(np.sum(tangential[touching] >= (1.0 - SLIDING_TOLERANCE) * mu * normal[touching]))
        shares[step] = at_cap / int(touching.sum()) if touching.any() else math.nan
    return shares
