"""shearbox: the 2D direct shear test of sand with DEM on LAMMPS.

Data flow: case file -> Case (case.py) -> deck folder (deck.py, templates/) ->
lmp_shearbox (runner.py) -> raw output -> tidy tables (readers.py, analysis.py) ->
figures and report (plots.py, report.py).
"""

from shearbox.provenance import version as _version

#: from the package's metadata (pyproject.toml): bumped whenever a law's or a deck's numbers
#: change, and recorded in every manifest.json
__version__ = _version()

# the library function a user applies to any correlated series (numpy and scipy only)
from shearbox.window import WindowMean, window_mean  # noqa: E402

__all__ = ["WindowMean", "window_mean", "__version__"]
