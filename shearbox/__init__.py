"""shearbox: the 2D direct shear test of sand with DEM on LAMMPS.

Data flow: case file -> Case (case.py) -> deck folder (deck.py, templates/) ->
lmp_shearbox (runner.py) -> raw output -> tidy tables (readers.py, analysis.py) ->
figures and report (plots.py, report.py).
"""

__version__ = "0.1.0"

from shearbox.window import WindowMean, window_mean  # noqa: E402  (numpy and scipy only)

__all__ = ["WindowMean", "window_mean", "__version__"]
