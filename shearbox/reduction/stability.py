"""Stability diagnostics of a run: pure functions on tables, testable without LAMMPS.

A DEM run can fail loudly (LAMMPS stops: lost atoms, NaN) or quietly (it finishes, but
the contacts are not resolved). The quiet failures are what these checks are for:

- energy growth without input: the grains' kinetic energy climbs far above what the
  driving (the moving box half, the falling plate) can explain;
- overlaps beyond a stated share of the smaller disc's diameter: the spring is too soft
  for the load, or the time step misses the contact;
- tangential-force chatter: the share of contacts whose tangential force changes sign at
  every step over a window of consecutive steps. An explicit velocity-only law like the
  distance conversion can overshoot (it reverses the relative velocity instead of
  stopping it), and then the force flips between +mu|fn| and -mu|fn| every step.

Each check returns plain numbers; `assess` turns them into warnings with the thresholds
stated, so a report can say why a run was flagged.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

# Thresholds: the defaults used by every run's diagnostics (docs/stability.md says why).
OVERLAP_LIMIT_SHARE = 0.05  # largest overlap / diameter of the smaller disc
CHATTER_LIMIT_SHARE = 0.05  # share of persistent contacts flipping sign every step
# grain kinetic energy / kinetic energy of the driving motion. Every run's diagnostics
# (shearbox.reduction.diagnostics) give it the sustained ratio (median over the last quarter of the
# shear): the stable runs of the stability map measured 1.5-14, the paper's dt (whose
# loaded packing never comes to rest, docs/method.md) 88-600 (docs/stability.md).
ENERGY_GROWTH_LIMIT = 20.0


@dataclass(frozen=True)
class Diagnosis:
    """The figures of the checks and the warnings they raise."""

    max_overlap_share: float = float("nan")
    chatter_share: float = float("nan")
    energy_ratio: float = float("nan")
    lost_atoms: bool = False
    warnings: tuple[str, ...] = field(default_factory=tuple)

    @property
    def stable(self) -> bool:
        return not self.warnings


def signed_tangential_force(pairs: pd.DataFrame) -> np.ndarray:
    """The scalar tangential force on disc i along s, the paper's Fig. 1 frame.

    `pairs` holds the tangential force on i (`fs_x`, `fs_y`) and the vector from j to i
    (`dx`, `dy`, i.e. x_i - x_j, as LAMMPS's granular single() reports it). The unit
    normal n points from i to j, s is n turned 90 degrees counter-clockwise.
    """
    dist = np.hypot(pairs["dx"].to_numpy(), pairs["dy"].to_numpy())
    n_x = -pairs["dx"].to_numpy() / dist
    n_y = -pairs["dy"].to_numpy() / dist
    s_x, s_y = -n_y, n_x
    return pairs["fs_x"].to_numpy() * s_x + pairs["fs_y"].to_numpy() * s_y


def chatter_share(frames: list[pd.DataFrame], min_force: float = 0.0) -> float:
    """Share of contacts whose tangential force flips sign at every consecutive step.

    `frames`: one table per consecutive time step with columns `id_i`, `id_j` and `fs`
    (the signed tangential force). Only contacts present in every frame count (a
    contact that opens or closes in the window is not chatter), and only forces above
    `min_force` in magnitude (a zero force has no sign). Returns NaN when no contact
    persists through the window.
    """
    if len(frames) < 3:
        raise ValueError(f"chatter needs at least 3 consecutive frames, got {len(frames)}")
    keyed = []
    for frame in frames:
        low = np.minimum(frame["id_i"].to_numpy(), frame["id_j"].to_numpy())
        high = np.maximum(frame["id_i"].to_numpy(), frame["id_j"].to_numpy())
        # A pair listed as (j, i) reports the force on j: flip it to the force on i=low.
        sign_of_order = np.where(frame["id_i"].to_numpy() == low, 1.0, -1.0)
        keyed.append(pd.Series(frame["fs"].to_numpy() * sign_of_order,
                               index=pd.MultiIndex.from_arrays([low, high])))
    table = pd.concat(keyed, axis=1, join="inner")
    if table.empty:
        return float("nan")
    forces = table.to_numpy()
    large = np.all(np.abs(forces) > min_force, axis=1)
    flips = np.all(forces[:, 1:] * forces[:, :-1] < 0.0, axis=1)
    if not large.any():
        return float("nan")
    return float(np.count_nonzero(flips & large) / np.count_nonzero(large))


def overlap_shares(dist: np.ndarray, radius_i: np.ndarray, radius_j: np.ndarray) -> np.ndarray:
    """Overlap of each contact as a share of the smaller disc's diameter (0 if apart)."""
    overlap = np.clip(radius_i + radius_j - dist, 0.0, None)
    return overlap / (2.0 * np.minimum(radius_i, radius_j))


def energy_ratio(kinetic_energy_j: np.ndarray, grain_mass_kg: float, drive_speed_m_s: float) -> float:
    """Largest grain kinetic energy over that of the whole specimen moving at the drive
    speed. A quasi-static shear keeps this near or below 1; growth by orders of
    magnitude without a matching input is a numerical instability."""
    reference = 0.5 * grain_mass_kg * drive_speed_m_s**2
    if reference <= 0:
        raise ValueError(f"reference kinetic energy must be positive, got {reference}")
    finite = np.asarray(kinetic_energy_j, dtype=float)
    if not np.all(np.isfinite(finite)):
        return float("inf")
    return float(np.max(finite) / reference)


def sustained_energy_ratio(kinetic_energy_j: np.ndarray, grain_mass_kg: float,
                           drive_speed_m_s: float, tail: float = 0.25,
                           floor_j: float = 0.0) -> float:
    """Median grain kinetic energy over the last ``tail`` share of the samples, over that
    of the whole specimen moving at the drive speed, or over ``floor_j`` where that is
    larger. Unlike :func:`energy_ratio` (the largest sample), a burst of a slip event does
    not move it; an instability that keeps feeding energy in (chatter heating, a growing
    oscillation) does. The floor (the kinetic energy a packing is taken to be at rest
    with) keeps a slow shear, whose ½ M V² is tiny, from being judged by its rattlers."""
    if not 0 < tail <= 1:
        raise ValueError(f"tail must be in (0, 1], got {tail}")
    values = np.asarray(kinetic_energy_j, dtype=float)
    if len(values) == 0:
        return float("nan")
    if not np.all(np.isfinite(values)):
        return float("inf")
    reference = max(0.5 * grain_mass_kg * drive_speed_m_s**2, floor_j)
    if reference <= 0:
        raise ValueError(f"reference kinetic energy must be positive, got {reference}")
    start = min(len(values) - 1, int(np.floor((1 - tail) * len(values))))
    return float(np.median(values[start:]) / reference)


def assess(
    *,
    max_overlap_share: float = float("nan"),
    chatter: float = float("nan"),
    energy: float = float("nan"),
    lost_atoms: bool = False,
    overlap_limit: float = OVERLAP_LIMIT_SHARE,
    chatter_limit: float = CHATTER_LIMIT_SHARE,
    energy_limit: float = ENERGY_GROWTH_LIMIT,
) -> Diagnosis:
    """Turn the figures into a Diagnosis with one warning per failed check (NaN = not
    measured, never a failure)."""
    warnings = []
    if lost_atoms:
        warnings.append("lost atoms: grains left the simulation box")
    if energy > energy_limit:
        warnings.append(
            f"energy growth: grain kinetic energy reached {energy:.3g} x that of the specimen "
            f"moving at the drive speed (or of a packing at rest, if larger; limit "
            f"{energy_limit:g})"
        )
    if max_overlap_share > overlap_limit:
        warnings.append(
            f"overlap: largest overlap {100 * max_overlap_share:.2g}% of the smaller diameter "
            f"(limit {100 * overlap_limit:g}%)"
        )
    if chatter > chatter_limit:
        warnings.append(
            f"tangential chatter: {100 * chatter:.3g}% of persistent contacts flip their "
            f"tangential force every step (limit {100 * chatter_limit:g}%)"
        )
    return Diagnosis(
        max_overlap_share=max_overlap_share,
        chatter_share=chatter,
        energy_ratio=energy,
        lost_atoms=lost_atoms,
        warnings=tuple(warnings),
    )
