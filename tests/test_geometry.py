"""Geometry against independent calculations: no overlaps, counts, flanges, plate gap."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shearbox.physics import geometry as g
from shearbox.storage import readers


def brute_min_gap(x, y, d, mask_i=None, mask_j=None):
    """O(n^2) smallest surface gap between the discs selected by mask_i and mask_j."""
    n = len(x)
    mi = np.ones(n, bool) if mask_i is None else mask_i
    mj = np.ones(n, bool) if mask_j is None else mask_j
    dx = x[mi][:, None] - x[mj][None, :]
    dy = y[mi][:, None] - y[mj][None, :]
    gap = np.hypot(dx, dy) - (d[mi][:, None] + d[mj][None, :]) / 2
    if mask_i is None or mask_j is None or np.array_equal(mi, mj):
        gap[np.eye(gap.shape[0], gap.shape[1], dtype=bool)] = np.inf
    return gap.min()


@pytest.fixture(scope="module")
def cloud():
    return g.random_cloud(400, 0.002, 0.004, 0.06, 0.45, seed=7)


def test_cloud_has_no_overlaps_and_stays_inside(cloud):
    assert len(cloud) == 400
    assert np.all(cloud.type == g.GRAIN)
    assert cloud.diameter.min() >= 0.002 and cloud.diameter.max() <= 0.004
    assert brute_min_gap(cloud.x, cloud.y, cloud.diameter) > 0
    r = cloud.diameter / 2
    assert np.all(cloud.x - r > 0) and np.all(cloud.x + r < 0.06) and np.all(cloud.y - r > 0)


def test_cloud_is_deterministic_per_seed(cloud):
    again = g.random_cloud(400, 0.002, 0.004, 0.06, 0.45, seed=7)
    other = g.random_cloud(400, 0.002, 0.004, 0.06, 0.45, seed=8)
    assert np.array_equal(cloud.x, again.x) and np.array_equal(cloud.diameter, again.diameter)
    assert not np.array_equal(cloud.x, other.x)


def test_cloud_fill_fraction_sets_its_height(cloud):
    area = np.sum(np.pi * cloud.diameter**2 / 4)
    top = np.max(cloud.y + cloud.diameter / 2)
    # grains cover about 45 % of [0, W] x [0, top] (top can only grow)
    assert area / (0.06 * top) == pytest.approx(0.45, rel=0.1)


def test_container_walls_touch_and_hold_the_cloud(cloud):
    d_w = 0.001
    walls = g.packing_container(0.06, 0.1, d_w)
    floor = walls.y < 0
    # floor spans [-d_w/2, W + d_w/2] with spacing <= d_w: no gap a grain could pass
    xs = np.sort(walls.x[floor])
    assert xs[0] == pytest.approx(-d_w / 2) and xs[-1] == pytest.approx(0.06 + d_w / 2)
    assert np.max(np.diff(xs)) <= d_w * (1 + 1e-12)
    left = np.sort(walls.y[(walls.x < 0) & ~floor])
    assert np.allclose(np.diff(left), d_w)
    both = g.Atoms.concat([cloud, walls])
    grains = both.type == g.GRAIN
    assert brute_min_gap(both.x, both.y, both.diameter, grains, ~grains) > 0


@pytest.fixture(scope="module")
def assembled(cloud):
    # settle the cloud crudely: drop it so its top is at 0.035 m (the geometry does not
    # care whether the grains rest; only where they are)
    return g.assemble_shear_box(cloud, width=0.06, box_height=0.08, d_w=0.001, d_max=0.004,
                                split_fraction=0.5, flange_length=0.006, plate_gap=0.0005,
                                shear_distance=0.002)


def test_assembled_counts_by_type(assembled, cloud):
    atoms, layout = assembled
    d_w, W = 0.001, 0.06
    n_bottom = math.ceil((W + d_w) / d_w - 1e-9) + 1
    n_plate = math.ceil((W - 2 * 0.0005 - d_w) / d_w - 1e-9) + 1
    assert layout.n_bottom == n_bottom and layout.n_plate == n_plate
    assert np.sum(atoms.type == g.GRAIN) == 400
    assert np.sum(atoms.type == g.PLATE) == n_plate
    assert layout.bottom_ids == (401, 400 + n_bottom)
    # ids are array order: the bottom row is exactly ids 401..400+n_bottom at y = -d_w/2
    bottom = slice(400, 400 + n_bottom)
    assert np.all(atoms.type[bottom] == g.LOWER) and np.allclose(atoms.y[bottom], -d_w / 2)
    assert np.mean(atoms.x[bottom]) == pytest.approx(W / 2)   # the deck's bottom_x0
    assert g.bottom_count(W, d_w) == n_bottom and g.plate_count(W, d_w, 0.0005) == n_plate


def test_flanges_are_long_enough(assembled):
    atoms, layout = assembled
    d_w, W, D, d_max = 0.001, 0.06, 0.002, 0.004
    lower = atoms.type == g.LOWER
    upper = atoms.type == g.UPPER
    # the lower flange reaches left of x = 0 by at least D + d_max (surface to surface)
    lower_left_end = np.min(atoms.x[lower] - d_w / 2)
    assert -lower_left_end >= D + d_max
    upper_right_end = np.max(atoms.x[upper] + d_w / 2)
    assert upper_right_end - W >= D + d_max
    # after the lower half has moved by D, its flange still covers the gap [0, D]
    flange = lower & np.isclose(atoms.y, layout.split_height_m - d_w / 2) & (atoms.x < 0)
    assert np.min(atoms.x[flange]) + D < 0 - d_max
    # ... and nothing of the lower half reaches the upper half's lattice rows
    assert np.max(atoms.y[lower]) < np.min(atoms.y[upper])


def test_plate_gap_is_below_half_the_smallest_grain(assembled):
    atoms, layout = assembled
    d_w, W, d_min = 0.001, 0.06, 0.002
    plate = atoms.type == g.PLATE
    left_gap = np.min(atoms.x[plate] - d_w / 2) - 0.0
    right_gap = W - np.max(atoms.x[plate] + d_w / 2)
    assert 0 < left_gap < d_min / 2 and 0 < right_gap < d_min / 2
    assert np.max(np.diff(np.sort(atoms.x[plate]))) <= d_w * (1 + 1e-12)
    top_grain = np.max(atoms.y[atoms.type == g.GRAIN] + atoms.diameter[atoms.type == g.GRAIN] / 2)
    # the plate rests on the highest grain: no overlap, no fall
    assert np.allclose(atoms.y[plate] - d_w / 2, top_grain, rtol=0, atol=1e-12)


def test_split_height_on_the_wall_lattice(assembled):
    atoms, layout = assembled
    d_w = 0.001
    assert layout.split_height_m / d_w == pytest.approx(round(layout.split_height_m / d_w))
    assert abs(layout.split_height_m - 0.5 * layout.specimen_height_m) <= d_w / 2 + 1e-12


def test_box_walls_sit_where_the_container_walls_were(cloud, assembled):
    """Packed grains touch the container walls only; the box's side walls are on the same
    lattice, so assembling creates no new overlap."""
    atoms, _ = assembled
    container = g.packing_container(0.06, 0.1, 0.001)
    sides_c = {(round(x, 9), round(y, 9)) for x, y in zip(container.x, container.y)}
    walls = atoms.type != g.GRAIN
    inner = walls & (atoms.y > 0) & (atoms.y < 0.08) & ((np.abs(atoms.x + 0.0005) < 1e-12) | (np.abs(atoms.x - 0.0605) < 1e-12))
    for x, y in zip(atoms.x[inner], atoms.y[inner]):
        if y < 0.1:
            assert (round(x, 9), round(y, 9)) in sides_c
    grains = atoms.type == g.GRAIN
    assert brute_min_gap(atoms.x, atoms.y, atoms.diameter, grains, walls) > 0


def test_data_file_round_trip_and_masses(tmp_path, assembled):
    atoms, layout = assembled
    path = tmp_path / "a.data"
    dens = {1: 26.5, 2: 4000.0, 3: 4000.0, 4: 80.0}
    g.write_data(path, atoms, layout.bounds, dens)
    back = readers.read_atoms(path)
    assert np.array_equal(back.type, atoms.type)
    assert np.allclose(back.x, atoms.x, rtol=0, atol=0) and np.allclose(back.y, atoms.y, rtol=0, atol=0)
    from shearbox.storage.readers import read_data_file

    frame = read_data_file(path).atoms
    r = frame["diameter_m"] / 2
    mass = frame["density_kg_m3"] * 4 / 3 * np.pi * r**3
    expected = frame["type"].map(dens) * np.pi * r**2
    assert np.allclose(mass, expected, rtol=1e-12)


def test_bounds_hold_the_moving_half(assembled):
    atoms, layout = assembled
    b = layout.bounds
    lower = atoms.type == g.LOWER
    assert np.min(atoms.x - atoms.diameter) > b["xlo"]
    assert np.max(atoms.x[lower] + 0.002 + atoms.diameter[lower]) < b["xhi"]
    assert np.max(atoms.y) < b["yhi"] and np.min(atoms.y) > b["ylo"]
    assert b["zlo"] < 0 < b["zhi"]
