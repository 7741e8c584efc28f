"""The rotation map: each disc coloured by its accumulated rotation; the slice profile
finds the band."""

from __future__ import annotations

import numpy as np
import pandas as pd

from shearbox.output import plots, visual

from .frames import grid_atoms


def _banded():
    atoms = grid_atoms(n_side=10, d=0.003)
    rng = np.random.default_rng(1)
    rot = rng.normal(0, np.radians(2), len(atoms))
    band = (atoms["type"] == 1) & atoms["y_m"].between(0.012, 0.018)
    rot[band] += np.radians(30) * rng.choice([-1, 1], band.sum())
    rot[atoms["type"] != 1] = 0
    return atoms.assign(rot_rad=rot, rot_deg=np.degrees(rot)), band


def test_profile_peaks_in_the_band():
    atoms, band = _banded()
    profile = visual.rotation_profile(atoms)
    assert profile["grains"].sum() == (atoms["type"] == 1).sum()
    top = profile.loc[profile["median_abs_rot_deg"].idxmax(), "y_mm"]
    assert 12 <= top <= 18
    outside = profile[(profile["y_mm"] < 10) | (profile["y_mm"] > 20)]
    assert (outside["median_abs_rot_deg"].dropna() < 5).all()   # (a slice may hold no grain)


def test_map_colours_every_grain_by_its_rotation_on_a_symmetric_scale():
    atoms, _ = _banded()
    figure = plots.rotation_map_figure(atoms, visual.rotation_profile(atoms), "t", 0.015)
    coloured = [c for c in figure.axes[0].collections if c.get_array() is not None]
    (discs,) = coloured
    grains = atoms[atoms["type"] == 1]
    assert np.allclose(discs.get_array(), grains["rot_deg"])
    low, high = discs.norm.vmin, discs.norm.vmax
    assert low == -high and high == plots.rotation_limit_deg(grains["rot_deg"])


def test_rotation_limit_ignores_a_few_rattlers():
    values = np.r_[np.full(98, 10.0), 500.0, -800.0]
    assert plots.rotation_limit_deg(values) < 20
    assert plots.rotation_limit_deg([]) == 1.0


def test_displacement_since_matches_by_id():
    first = visual.Frame(0, 0.0, grid_atoms())
    later = grid_atoms()
    later["x_m"] += 0.001
    later = later.iloc[::-1].reset_index(drop=True)   # another order
    out = visual.displacement_since(visual.Frame(1, 0.001, later), first)
    assert np.allclose(out["ux_mm"], 1.0) and np.allclose(out["uy_mm"], 0.0)
