"""The specimen's microstructure at one state (a LAMMPS data file's atoms): area fraction
and mean coordination number, from the geometry alone, so that every law is measured
the same way (docs/analysis.md, "Microstructure"). Pure: DataFrames in, numbers out.

- area fraction: the grains' area over the box interior, W x (plate's lower face - 0),
  the bottom's inner face being y = 0 (shearbox.physics.geometry). While the lower half is
  displaced the specimen is a sheared rectangle of the same area.
- coordination number: contacts per grain, Z = (2 N_gg + N_gw) / N, with N_gg the
  grain-grain contacts and N_gw the grain-wall and grain-plate contacts; a contact is a
  pair whose centre distance is below the sum of the radii (overlap > 0).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

GRAIN, PLATE = 1, 4


def contact_pairs(atoms: pd.DataFrame) -> np.ndarray:
    """Index pairs (i < j, rows of ``atoms``) of overlapping discs."""
    xy = atoms[["x_m", "y_m"]].to_numpy(float)
    radius = atoms["diameter_m"].to_numpy(float) / 2
    if len(xy) < 2:
        return np.zeros((0, 2), dtype=int)
    tree = cKDTree(xy)
    pairs = tree.query_pairs(2 * float(radius.max()), output_type="ndarray")
    if len(pairs) == 0:
        return pairs
    i, j = pairs[:, 0], pairs[:, 1]
    distance = np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])
    return pairs[distance < radius[i] + radius[j]]


def coordination_number(atoms: pd.DataFrame) -> float:
    """Z = (2 N_gg + N_gw) / N over the grains (type 1); wall-wall pairs do not count."""
    types = atoms["type"].to_numpy(int)
    n = int(np.sum(types == GRAIN))
    if n == 0:
        return math.nan
    pairs = contact_pairs(atoms)
    grain_i = types[pairs[:, 0]] == GRAIN
    grain_j = types[pairs[:, 1]] == GRAIN
    n_gg = int(np.sum(grain_i & grain_j))
    n_gw = int(np.sum(grain_i ^ grain_j))
    return (2 * n_gg + n_gw) / n


def area_fraction(atoms: pd.DataFrame, width_m: float) -> float:
    """The grains' area over W x the height of the plate's lower face above y = 0."""
    types = atoms["type"].to_numpy(int)
    plate = atoms[types == PLATE]
    grains = atoms[types == GRAIN]
    if len(plate) == 0 or len(grains) == 0:
        return math.nan
    face = float((plate["y_m"] - plate["diameter_m"] / 2).mean())
    if face <= 0:
        return math.nan
    area = float(np.sum(np.pi * (grains["diameter_m"].to_numpy(float) / 2) ** 2))
    return area / (width_m * face)


def grain_weight_n(atoms: pd.DataFrame, areal_density_kg_m2: float, gravity_m_s2: float) -> float:
    """The grains' weight: areal density x disc area x g, summed."""
    grains = atoms[atoms["type"].to_numpy(int) == GRAIN]
    area = float(np.sum(np.pi * (grains["diameter_m"].to_numpy(float) / 2) ** 2))
    return areal_density_kg_m2 * area * gravity_m_s2


def describe(atoms: pd.DataFrame | None, width_m: float) -> dict[str, float]:
    """area_fraction and coordination of one state (NaN when the state is absent)."""
    if atoms is None:
        return {"area_fraction": math.nan, "coordination": math.nan}
    return {"area_fraction": area_fraction(atoms, width_m),
            "coordination": coordination_number(atoms)}


def disc_area_below(offset: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Area of a disc below the line y = y_centre + offset (offset clipped to [-r, r])."""
    t = np.clip(offset, -radius, radius)
    return radius**2 * np.arccos(-t / radius) + t * np.sqrt(radius**2 - t**2)


def band_area_fraction(atoms: pd.DataFrame, width_m: float, y_lo: float, y_hi: float) -> float:
    """The grains' area inside the band y_lo < y < y_hi over the band's area W (y_hi - y_lo)."""
    grains = atoms[atoms["type"].to_numpy(int) == GRAIN]
    y = grains["y_m"].to_numpy(float)
    r = grains["diameter_m"].to_numpy(float) / 2
    inside = disc_area_below(y_hi - y, r) - disc_area_below(y_lo - y, r)
    return float(inside.sum() / (width_m * (y_hi - y_lo)))
