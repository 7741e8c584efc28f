"""The specimen and the box as particles, generated in Python (deterministic: the same
seed gives the same specimen on any number of MPI ranks) and written as LAMMPS data files.

Frame: x to the right, y up; the inner faces of the box are x = 0 (left), x = W (right)
and y = 0 (bottom). Walls are rows of touching wall discs of diameter d_w whose inner
surface lies on those faces (centres at -d_w/2, W + d_w/2): the gap between neighbours is
zero, so no grain can pass between them.

Atom types: 1 grains, 2 lower (moving) box half (and the floor of the packing container),
3 upper (fixed) box half (and the sides of the packing container), 4 top plate.

Shear box (assemble_shear_box), with y_s the split height and L_f the flange length:
- lower half (type 2): bottom row y = -d_w/2 from x = -d_w/2 to W + d_w/2; side columns
  x = -d_w/2 and x = W + d_w/2 up to y_s - d_w/2 (side walls lie on one lattice
  y = -d_w/2 + k d_w shared with the packing container, so y_s is a multiple of d_w
  nearest to split_fraction x the specimen height); a horizontal flange at y = y_s - d_w/2
  running from the left column L_f further left. When the lower half has moved by D it
  still closes the gap [0, D] that opens under the upper half's left wall (L_f >= D + d_max).
- upper half (type 3): side columns from y = y_s + d_w/2 up to the box height; a flange at
  y = y_s + d_w/2 running L_f to the right of its right column, which covers the lower
  grains that the moving half carries past x = W.
- plate (type 4): a row of touching discs at y = (top of the highest grain) + d_w/2
  (resting on it), from x = g + d_w/2 to W - g - d_w/2, g (the plate's end gap) < d_min/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shearbox import paths

GRAIN, LOWER, UPPER, PLATE = 1, 2, 3, 4
N_TYPES = 4


@dataclass
class Atoms:
    """Discs of a 2D system, SI; ids are 1..n in array order."""

    type: np.ndarray
    diameter: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray | None = None
    vy: np.ndarray | None = None
    omegaz: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.x)

    @staticmethod
    def concat(parts: list["Atoms"]) -> "Atoms":
        def cat(name):
            arrays = [getattr(p, name) if getattr(p, name) is not None else np.zeros(len(p))
                      for p in parts]
            return np.concatenate(arrays)
        has_v = any(p.vx is not None for p in parts)
        return Atoms(
            type=np.concatenate([p.type for p in parts]).astype(int),
            diameter=cat("diameter"), x=cat("x"), y=cat("y"),
            vx=cat("vx") if has_v else None, vy=cat("vy") if has_v else None,
            omegaz=cat("omegaz") if has_v else None,
        )


def row(x0: float, y0: float, x1: float, y1: float, d: float, kind: int) -> Atoms:
    """Discs of diameter d from (x0, y0) to (x1, y1), both ends included, spacing <= d."""
    length = math.hypot(x1 - x0, y1 - y0)
    n = max(1, math.ceil(length / d - 1e-9)) + 1
    t = np.linspace(0.0, 1.0, n)
    return Atoms(type=np.full(n, kind), diameter=np.full(n, d),
                 x=x0 + t * (x1 - x0), y=y0 + t * (y1 - y0))


# --------------------------------------------------------------------------- the cloud
def draw_diameters(n: int, d_min: float, d_max: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform in [d_min, d_max] (the case's 'uniform' distribution)."""
    return rng.uniform(d_min, d_max, size=n)


def random_cloud(n: int, d_min: float, d_max: float, width: float, fill_fraction: float,
                 seed: int, clearance: float | None = None, max_tries: int = 2000) -> Atoms:
    """n grains at random without overlap in [0, W] x [0, H]; H is chosen so the grains
    cover ``fill_fraction`` of the area, and grows by d_max whenever a grain finds no
    room after ``max_tries`` tries. Grains keep ``clearance`` (default d_min/100) from
    each other and from the walls. Largest grains are placed first; ids follow placement."""
    rng = np.random.default_rng(seed)
    diam = np.sort(draw_diameters(n, d_min, d_max, rng))[::-1]
    gap = d_min / 100.0 if clearance is None else clearance
    height = float(np.sum(np.pi * diam**2 / 4.0) / (fill_fraction * width))
    cell = d_max + gap
    grid: dict[tuple[int, int], list[int]] = {}
    xs = np.empty(n)
    ys = np.empty(n)
    for i, d in enumerate(diam):
        r = d / 2.0
        if width - 2 * (r + gap) <= 0:
            raise ValueError(f"a grain of {d:g} m does not fit a {width:g} m wide container")
        tries = 0
        while True:
            x = rng.uniform(r + gap, width - r - gap)
            y = rng.uniform(r + gap, max(height - r - gap, r + gap))
            cx, cy = int(x // cell), int(y // cell)
            ok = True
            for gx in (cx - 1, cx, cx + 1):
                for gy in (cy - 1, cy, cy + 1):
                    for j in grid.get((gx, gy), ()):
                        if (x - xs[j]) ** 2 + (y - ys[j]) ** 2 < (r + diam[j] / 2 + gap) ** 2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                xs[i], ys[i] = x, y
                grid.setdefault((cx, cy), []).append(i)
                break
            tries += 1
            if tries >= max_tries:
                height += d_max
                tries = 0
    return Atoms(type=np.full(n, GRAIN), diameter=diam, x=xs, y=ys)


def column(x: float, k_from: int, k_to: int, d: float, kind: int) -> Atoms:
    """Wall discs at (x, -d/2 + k d) for k = k_from..k_to: every side wall (packing
    container and both box halves) uses this one lattice, so the box's side walls sit
    exactly where the container's were and the packed grains overlap none of them."""
    k = np.arange(k_from, k_to + 1)
    return Atoms(type=np.full(len(k), kind), diameter=np.full(len(k), d), x=np.full(len(k), x),
                 y=-d / 2 + k * d)


def lattice_index(y: float, d: float) -> int:
    """The smallest k with -d/2 + k d >= y."""
    return max(1, math.ceil((y + d / 2) / d - 1e-9))


def packing_container(width: float, height: float, d_w: float) -> Atoms:
    """Floor (type 2) and two side walls (type 3) up to ``height``."""
    r = d_w / 2
    floor = row(-r, -r, width + r, -r, d_w, LOWER)
    k_top = lattice_index(height, d_w)
    left = column(-r, 1, k_top, d_w, UPPER)
    right = column(width + r, 1, k_top, d_w, UPPER)
    return Atoms.concat([floor, left, right])


# --------------------------------------------------------------------------- shear box
@dataclass
class BoxLayout:
    """Where everything is after assembly (all SI); written into the test's files."""

    n_grains: int
    n_bottom: int
    n_plate: int
    bottom_ids: tuple[int, int]
    split_height_m: float
    specimen_height_m: float
    plate_y_m: float
    wall_top_m: float
    flange_length_m: float
    bounds: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def bottom_count(width: float, d_w: float) -> int:
    return len(row(-d_w / 2, 0, width + d_w / 2, 0, d_w, LOWER))


def plate_count(width: float, d_w: float, gap: float) -> int:
    return len(row(gap + d_w / 2, 0, width - gap - d_w / 2, 0, d_w, PLATE))


def box_bounds(width: float, top: float, d_w: float, d_max: float, flange: float,
               shear_distance: float) -> dict[str, float]:
    """A simulation box (boundary f f p) holding the walls at every shear displacement."""
    margin = 2 * d_max
    return {
        "xlo": -d_w - flange - margin,
        "xhi": width + d_w + max(flange, shear_distance) + shear_distance + margin,
        "ylo": -d_w - margin,
        "yhi": top + margin,
        "zlo": -0.5 * d_max,
        "zhi": 0.5 * d_max,
    }


def assemble_shear_box(grains: Atoms, width: float, box_height: float, d_w: float,
                       d_max: float, split_fraction: float, flange_length: float,
                       plate_gap: float, shear_distance: float) -> tuple[Atoms, BoxLayout]:
    """Put the shear box around packed grains (their velocities are set to zero).

    Order of atoms (ids): grains, the bottom row, the rest of the lower half, the upper
    half, the plate: the bottom row's ids are known before the specimen is packed."""
    r = d_w / 2
    n = len(grains)
    top = float(np.max(grains.y + grains.diameter / 2))
    # the split lies on the side walls' lattice: y_s = k d_w, nearest to the asked fraction
    k_lo = max(1, round(split_fraction * top / d_w))
    split = k_lo * d_w
    plate_y = top + r     # touching the highest grain: the plate does not fall onto it
    k_top = max(lattice_index(box_height, d_w), lattice_index(plate_y + 2 * d_max, d_w))
    wall_top = -r + k_top * d_w
    notes = []
    if wall_top > box_height + d_w:
        notes.append(f"the packed specimen ({top:.4g} m) leaves too little room under the "
                     f"box height {box_height:g} m: upper walls raised to {wall_top:.4g} m")
    y_lo, y_up = split - r, split + r
    bottom = row(-r, -r, width + r, -r, d_w, LOWER)
    lower_left = column(-r, 1, k_lo, d_w, LOWER)
    lower_right = column(width + r, 1, k_lo, d_w, LOWER)
    lower_flange = row(-r - d_w, y_lo, -r - flange_length, y_lo, d_w, LOWER)
    upper_left = column(-r, k_lo + 1, k_top, d_w, UPPER)
    upper_right = column(width + r, k_lo + 1, k_top, d_w, UPPER)
    upper_flange = row(width + r + d_w, y_up, width + r + flange_length, y_up, d_w, UPPER)
    plate = row(plate_gap + r, plate_y, width - plate_gap - r, plate_y, d_w, PLATE)
    g = Atoms(type=np.full(n, GRAIN), diameter=grains.diameter.copy(), x=grains.x.copy(),
              y=grains.y.copy())
    atoms = Atoms.concat([g, bottom, lower_left, lower_right, lower_flange, upper_left,
                          upper_right, upper_flange, plate])
    layout = BoxLayout(
        n_grains=n, n_bottom=len(bottom), n_plate=len(plate),
        bottom_ids=(n + 1, n + len(bottom)), split_height_m=split, specimen_height_m=top,
        plate_y_m=plate_y, wall_top_m=wall_top, flange_length_m=flange_length,
        bounds=box_bounds(width, wall_top, d_w, d_max, flange_length, shear_distance),
        notes=notes,
    )
    return atoms, layout


# --------------------------------------------------------------------------- data files
def write_data(path: str | Path, atoms: Atoms, bounds: dict[str, float],
               areal_density: dict[int, float], title: str = "shearbox") -> None:
    """A LAMMPS data file (atom_style sphere). The density column holds
    m / (4/3 pi r^3) with m = areal density x pi r^2, which is how this LAMMPS reads and
    writes masses even in 2D (decks also set the masses with ``set density/disc``)."""
    path = Path(path)
    lines = [f"# {title}", "", f"{len(atoms)} atoms", f"{N_TYPES} atom types", ""]
    for axis in "xyz":
        lines.append(f"{float(bounds[axis + 'lo'])!r} {float(bounds[axis + 'hi'])!r} {axis}lo {axis}hi")
    lines += ["", "Atoms # sphere", ""]
    for i in range(len(atoms)):
        r = atoms.diameter[i] / 2
        mass = areal_density[int(atoms.type[i])] * math.pi * r * r
        rho3 = mass / (4.0 / 3.0 * math.pi * r**3)
        lines.append(f"{i + 1} {int(atoms.type[i])} {float(atoms.diameter[i])!r} {float(rho3)!r} "
                     f"{float(atoms.x[i])!r} {float(atoms.y[i])!r} 0.0")
    if atoms.vx is not None:
        lines += ["", "Velocities", ""]
        for i in range(len(atoms)):
            lines.append(f"{i + 1} {float(atoms.vx[i])!r} {float(atoms.vy[i])!r} 0.0 0.0 0.0 "
                         f"{float(atoms.omegaz[i])!r}")
    paths.write_atomically(path, "\n".join(lines) + "\n")


def min_gap(atoms: Atoms, pairs_of_types: set[tuple[int, int]] | None = None) -> float:
    """Smallest surface gap (negative: overlap) between discs, optionally only between
    the given (type, type) pairs. O(n log n) via a k-d tree."""
    from scipy.spatial import cKDTree

    pts = np.column_stack([atoms.x, atoms.y])
    tree = cKDTree(pts)
    reach = float(np.max(atoms.diameter)) * 1.01
    best = math.inf
    for i, j in tree.query_pairs(reach, output_type="ndarray"):
        ti, tj = int(atoms.type[i]), int(atoms.type[j])
        if pairs_of_types is not None and (ti, tj) not in pairs_of_types and (tj, ti) not in pairs_of_types:
            continue
        gap = math.hypot(atoms.x[i] - atoms.x[j], atoms.y[i] - atoms.y[j]) - (atoms.diameter[i] + atoms.diameter[j]) / 2
        best = min(best, gap)
    return best
