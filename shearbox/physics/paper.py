"""The paper's results as data, for side-by-side comparison.

Source: Maru, Y. and Yoshida, N. (2019), "Simulation for Compression Test of Sand by
Distinct Element Method", Hosei University Research Center for Computing and Multimedia
Studies, Research Report vol. 34, pp. 22-26, doi:10.15002/00022799 -- Tables 3 and 4, as
transcribed from the paper. Peak shear strength tau_f in kN/m² (= kPa) for the
spring conversion and the distance conversion; discs 0.2-0.4 cm, box 20 cm wide, vertical
loads 100-400 kPa; Table 3 for 1500 particles, Table 4 for 2000.

The paper's "spring conversion" is eq. (1); shearbox has two readings of it ("spring",
the accumulated spring, and "spring_literal", the increment^1.5 form), and both are set
beside the paper's spring column (so is spring_builtin). hertz_mindlin has no counterpart
in the paper. Which column a law is set beside is its record's ``paper_method``
(shearbox.physics.laws).
"""

from __future__ import annotations

import pandas as pd

from shearbox.physics import laws

SOURCE = ("Maru & Yoshida (2019), Hosei Univ. RCCMS Research Report 34:22-26, "
          "doi:10.15002/00022799, Tables 3-4")

# (n_particles, sigma_kpa) -> (spring, distance) peak shear strength, kPa
_TAU_PEAK_KPA = {
    (1500, 100): (46.2, 47.0),
    (1500, 200): (66.2, 66.4),
    (1500, 300): (90.0, 79.4),
    (1500, 400): (116.0, 115.9),
    (2000, 100): (63.8, 74.4),
    (2000, 200): (77.8, 82.5),
    (2000, 300): (145.4, 145.4),
    (2000, 400): (166.7, 154.8),
}
# n_particles -> (spring, distance) printed angle of shear resistance, degrees
_PHI_DEG = {1500: (16.7, 16.2), 2000: (23.3, 23.7)}
TABLE_OF = {1500: "Table 3", 2000: "Table 4"}

#: the paper's two methods, in the order of its tables' columns
METHODS = ("spring", "distance")


def method_of(law: str) -> str | None:
    """The paper's method a shearbox law is set beside (its record's paper_method), or
    None (no counterpart, or not a law shearbox knows)."""
    record = laws.LAWS.get(law)
    return record.paper_method if record is not None else None


def tau_peak_table() -> pd.DataFrame:
    """Long form: paper_method, n_particles, sigma_kpa, tau_peak_kpa, table."""
    rows = []
    for (n, sigma), values in _TAU_PEAK_KPA.items():
        for method, value in zip(METHODS, values):
            rows.append({"paper_method": method, "n_particles": n, "sigma_kpa": float(sigma),
                         "tau_peak_kpa": value, "table": TABLE_OF[n]})
    return pd.DataFrame(rows)


def phi_table() -> pd.DataFrame:
    """Long form: paper_method, n_particles, phi_deg (as printed), table."""
    rows = []
    for n, values in _PHI_DEG.items():
        for method, value in zip(METHODS, values):
            rows.append({"paper_method": method, "n_particles": n, "phi_deg": value,
                         "table": TABLE_OF[n]})
    return pd.DataFrame(rows)


def method_tau_peak(method: str | None, n_particles: int, sigma_kpa: float) -> float | None:
    """The paper's tau_f of one of its METHODS at a particle count and load, or None."""
    values = _TAU_PEAK_KPA.get((int(n_particles), int(round(sigma_kpa))))
    if method not in METHODS or values is None or abs(sigma_kpa - round(sigma_kpa)) > 1e-6:
        return None
    return values[METHODS.index(method)]


def paper_tau_peak(law: str, n_particles: int, sigma_kpa: float) -> float | None:
    """The paper's tau_f for the law's method, particle count and load, or None."""
    return method_tau_peak(method_of(law), n_particles, sigma_kpa)


def paper_phi(law: str, n_particles: int) -> float | None:
    """The paper's printed phi for the law's method and particle count, or None."""
    method = method_of(law)
    values = _PHI_DEG.get(int(n_particles))
    if method not in METHODS or values is None:
        return None
    return values[METHODS.index(method)]
