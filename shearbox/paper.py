"""The paper's results as data, for side-by-side comparison.

Source: Maru, Y. and Yoshida, N. (2019), "Simulation for Compression Test of Sand by
Distinct Element Method", Hosei University Research Center for Computing and Multimedia
Studies, Research Report vol. 34, pp. 22-26, doi:10.15002/00022799 -- Tables 3 and 4, as
transcribed in shared/paper/SUMMARY.md. Peak shear strength tau_f in kN/m² (= kPa) for the
spring conversion and the distance conversion; discs 0.2-0.4 cm, box 20 cm wide, vertical
loads 100-400 kPa; Table 3 for 1500 particles, Table 4 for 2000.

The paper's "spring conversion" is eq. (1); shearbox has two readings of it ("spring",
the accumulated spring, and "spring_literal", the increment^1.5 form), and both are set
beside the paper's spring column. hertz_mindlin has no counterpart in the paper.
"""

from __future__ import annotations

import pandas as pd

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

# shearbox law name -> the paper's method
PAPER_METHOD = {"spring": "spring", "spring_builtin": "spring", "spring_literal": "spring",
                "distance": "distance"}


def tau_peak_table() -> pd.DataFrame:
    """Long form: paper_method, n_particles, sigma_kpa, tau_peak_kpa, table."""
    rows = []
    for (n, sigma), values in _TAU_PEAK_KPA.items():
        for method, value in zip(("spring", "distance"), values):
            rows.append({"paper_method": method, "n_particles": n, "sigma_kpa": float(sigma),
                         "tau_peak_kpa": value, "table": TABLE_OF[n]})
    return pd.DataFrame(rows)


def phi_table() -> pd.DataFrame:
    """Long form: paper_method, n_particles, phi_deg (as printed), table."""
    rows = []
    for n, values in _PHI_DEG.items():
        for method, value in zip(("spring", "distance"), values):
            rows.append({"paper_method": method, "n_particles": n, "phi_deg": value,
                         "table": TABLE_OF[n]})
    return pd.DataFrame(rows)


def paper_tau_peak(law: str, n_particles: int, sigma_kpa: float) -> float | None:
    """The paper's tau_f for the same method, particle count and load, or None."""
    method = PAPER_METHOD.get(law)
    values = _TAU_PEAK_KPA.get((int(n_particles), int(round(sigma_kpa))))
    if method is None or values is None or abs(sigma_kpa - round(sigma_kpa)) > 1e-6:
        return None
    return values[0 if method == "spring" else 1]


def paper_phi(law: str, n_particles: int) -> float | None:
    """The paper's printed phi for the same method and particle count, or None."""
    method = PAPER_METHOD.get(law)
    values = _PHI_DEG.get(int(n_particles))
    if method is None or values is None:
        return None
    return values[0 if method == "spring" else 1]
