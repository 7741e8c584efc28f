"""The one place that knows the 2D conventions and the units shearbox accepts.

Inside shearbox everything is SI (m, kg, s, N, Pa). A disc of diameter d and thickness
t made of a material of density rho (kg/m^3) has mass rho * t * pi d^2 / 4; LAMMPS's
``set density/disc`` wants the areal density rho * t (kg/m^2). A stress in 2D is a
force divided by (width x thickness).

Case files may give a quantity as a plain number (read in the SI unit that the field's
name carries, e.g. ``width_m = 0.2``) or as a string with a unit (``"20 cm"``); a unit of
the wrong kind (``"20 kPa"`` for a length) is refused.
"""

from __future__ import annotations

import math
import re

# factor to SI for each accepted unit, grouped by the kind of quantity
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6},
    "stress": {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "n/m2": 1.0, "kn/m2": 1e3},
    "stiffness": {"n/m": 1.0, "n/cm": 1e2, "n/mm": 1e3, "kn/m": 1e3},
    "density": {"kg/m3": 1.0, "g/cm3": 1e3, "kg/cm3": 1e6},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
    "velocity": {"m/s": 1.0, "mm/s": 1e-3, "cm/s": 1e-2},
    "acceleration": {"m/s2": 1.0},
    "force": {"n": 1.0, "kn": 1e3},
    "mass": {"kg": 1.0, "g": 1e-3},
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/0-9^]+)\s*$")


def parse_quantity(value: object, kind: str) -> float:
    """A number (already SI) or a string "<number> <unit>" of the given kind -> SI float.

    Raises ValueError with the reason (the caller adds field and file)."""
    if isinstance(value, bool):
        raise ValueError(f"expected a {kind} (a number or a string like '2 mm'), got a boolean")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected a {kind} (a number or a string like '2 mm'), got {type(value).__name__}")
    match = _QUANTITY.match(value)
    if not match:
        raise ValueError(f"cannot read {value!r} as a {kind}: expected '<number> <unit>'")
    number, unit = float(match.group(1)), match.group(2).lower().replace("^", "")
    factors = UNITS[kind]
    if unit not in factors:
        for other_kind, other in UNITS.items():
            if unit in other:
                raise ValueError(f"unit {match.group(2)!r} is a {other_kind}, expected a {kind} "
                                 f"({', '.join(factors)})")
        raise ValueError(f"unknown unit {match.group(2)!r} for a {kind} ({', '.join(factors)})")
    return number * factors[unit]


def disc_area(diameter_m: float) -> float:
    return math.pi * diameter_m**2 / 4.0


def areal_density(density_kg_m3: float, thickness_m: float) -> float:
    """kg/m^2, what ``set density/disc`` wants."""
    return density_kg_m3 * thickness_m


def disc_mass(diameter_m: float, density_kg_m3: float, thickness_m: float) -> float:
    return areal_density(density_kg_m3, thickness_m) * disc_area(diameter_m)


def stress_to_force(stress_pa: float, width_m: float, thickness_m: float) -> float:
    """The force that a stress exerts on a face width x thickness."""
    return stress_pa * width_m * thickness_m


def force_to_stress(force_n, width_m: float, thickness_m: float):
    """Works on numbers and on numpy/pandas arrays."""
    return force_n / (width_m * thickness_m)
