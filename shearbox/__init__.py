"""shearbox: the 2D direct shear test of sand with DEM on LAMMPS.

Data flow, one folder each (docs/CONTRACTS.md, "The folders"): case file -> Case
(model/) -> deck folder (run/deck.py, templates/) -> lmp_shearbox (run/runner.py, engines/)
-> raw output in the run folder (storage/) -> tidy tables (reduction/) -> figures and
report (output/).

The public interface is what this package exports (``__all__``; docs/api.md): the case
file and the run folder for notebooks (:func:`load_case`, :func:`open_run`, :class:`Run`),
the window mean of a correlated series, and the version. Every module is internal and may
change.
"""

from shearbox.provenance import version as _version

#: from the package's metadata (pyproject.toml): bumped whenever a law's or a deck's numbers
#: change, and recorded in every manifest.json
__version__ = _version()

# the library function a user applies to any correlated series (numpy and scipy only)
from shearbox.reduction.window import WindowMean, window_mean  # noqa: E402

#: the notebook interface (shearbox.api), imported on first use: it brings in pandas,
#: pydantic and the whole case and run-folder stack, which `import shearbox` (the window
#: mean, every command's start) does not need
_API = ("Run", "load_case", "open_run")

__all__ = ["Run", "WindowMean", "load_case", "open_run", "window_mean", "__version__"]


def __getattr__(name: str):
    if name in _API:
        # lazy (see _API): shearbox.api brings pandas and pydantic into `import shearbox`
        from shearbox import api
        return getattr(api, name)
    raise AttributeError(f"module 'shearbox' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
