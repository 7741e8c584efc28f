"""The one place that knows the 2D conventions and the units shearbox accepts.

Inside shearbox everything is SI (m, kg, s, N, Pa). A disc of diameter d and thickness
t made of a material of density rho (kg/m^3) has mass rho * t * pi d^2 / 4; LAMMPS's
``set density/disc`` wants the areal density rho * t (kg/m^2). A stress in 2D is a
force divided by (width x thickness).

Case files may give a quantity as a plain number (read in the SI unit that the field's
name carries, e.g. ``width_m = 0.2``) or as a string with a unit (``"20 cm"``); a unit of
the wrong kind (``"20 kPa"`` for a length) is refused.

Units are read exactly as SI writes them, case and all: ``mPa`` is the millipascal
(1e-3 Pa), ``MPa`` the megapascal, ``Mm`` the megametre and ``ms`` the millisecond. A
symbol that is known only in another case (``kpa``, ``MM``) is refused with the symbols
it may have meant, never guessed: a guess turned "100 mPa" into 100 MPa. The table is
written out here rather than taken from a units library because a case file needs eight
kinds of quantity, and an explicit table keeps what is accepted, and every message about
it, in one short place.
"""

from __future__ import annotations

import math
import re

#: SI prefixes a unit symbol may carry, as powers of ten (micro as "u" or the micro sign)
PREFIXES: dict[str, int] = {"n": -9, "u": -6, "µ": -6, "μ": -6, "m": -3, "c": -2, "d": -1,
                            "": 0, "k": 3, "M": 6, "G": 9}

#: each kind of quantity as the unit forms it is written in: (numerator symbol and the power
#: of ten of its SI factor, denominator symbol or "", the denominator's power); prefixes go
#: on both symbols (the factor is one power of ten, so "2.65 g/cm3" is 2650 exactly)
_FORMS: dict[str, list[tuple[str, int, str, int]]] = {
    "length": [("m", 0, "", 0)],
    "stress": [("Pa", 0, "", 0), ("N", 0, "m", 2)],
    "stiffness": [("N", 0, "m", 1)],
    "density": [("g", -3, "m", 3)],
    "time": [("s", 0, "", 0)],
    "velocity": [("m", 0, "s", 1)],
    "acceleration": [("m", 0, "s", 2)],
    "force": [("N", 0, "", 0)],
    "mass": [("g", -3, "", 0)],
}


def _table() -> dict[str, dict[str, float]]:
    table: dict[str, dict[str, float]] = {}
    for kind, forms in _FORMS.items():
        symbols: dict[str, float] = {}
        for top, top_factor, bottom, power in forms:
            for p, pf in PREFIXES.items():
                if not bottom:
                    symbols[p + top] = 10.0 ** (pf + top_factor)
                    continue
                for q, qf in PREFIXES.items():
                    for written in ((f"{power}", f"^{power}", "²" if power == 2 else "³")
                                    if power > 1 else ("",)):
                        symbols[f"{p}{top}/{q}{bottom}{written}"] = 10.0 ** (pf + top_factor - qf * power)
        table[kind] = symbols
    return table


#: factor to SI of every accepted symbol, by kind of quantity (case-sensitive)
UNITS: dict[str, dict[str, float]] = _table()

#: the symbols each kind is usually written in (for messages)
COMMON: dict[str, tuple[str, ...]] = {
    "length": ("m", "cm", "mm", "um"), "stress": ("Pa", "kPa", "MPa", "kN/m2"),
    "stiffness": ("N/m", "N/cm", "kN/m"), "density": ("kg/m3", "g/cm3"),
    "time": ("s", "ms", "us"), "velocity": ("m/s", "mm/s", "cm/s"),
    "acceleration": ("m/s2",), "force": ("N", "kN"), "mass": ("kg", "g")}

_QUANTITY = re.compile(
    r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-zµμ/0-9^²³]+)\s*$")


def _meant(unit: str, kind: str) -> list[str]:
    """The accepted symbols of a kind that differ from ``unit`` only in case."""
    return sorted(s for s in UNITS[kind] if s.lower() == unit.lower())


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
    number, unit = float(match.group(1)), match.group(2)
    if not math.isfinite(number):
        raise ValueError(f"{match.group(1)} is not a finite number")
    factors = UNITS[kind]
    common = ", ".join(COMMON[kind])
    if unit not in factors:
        for other_kind, other in UNITS.items():
            if unit in other:
                raise ValueError(f"unit {unit!r} is a {other_kind}, expected a {kind} ({common}, ...)")
        if meant := _meant(unit, kind):
            raise ValueError(f"unknown unit {unit!r}: units are case-sensitive, as SI writes "
                             f"them (did you mean {' or '.join(repr(s) for s in meant)}?)")
        raise ValueError(f"unknown unit {unit!r} for a {kind} ({common}, ...; case-sensitive)")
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
