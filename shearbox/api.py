"""The package's Python interface, for notebooks and scripts (docs/api.md): a case file
read and checked, and a run folder opened with its case, its tests, the tables of
`shearbox analyze`, each test's τ–displacement curve and the report's figures.

Everything here reads through the modules that the commands use (shearbox.model.case,
shearbox.run.study, shearbox.storage.readers, shearbox.reduction.analysis, shearbox.storage.runfolder), so a notebook
sees what `shearbox analyze` and `shearbox report` see, and nothing is written. What is
public is what ``shearbox`` exports (:data:`shearbox.__all__`); every other module is
internal and may change.
"""

from __future__ import annotations

import functools
import shlex
from pathlib import Path

import pandas as pd

from shearbox.storage import readers, runfolder
from shearbox.reduction import analysis
from shearbox.output import report
from shearbox.run import study
from shearbox.model.case import Case
from shearbox.model.case import load_case as _load_case
from shearbox.errors import MissingFileError


def load_case(path: str | Path) -> Case:
    """A case file (TOML) read and checked as `shearbox build` reads it: a
    :class:`~shearbox.model.case.Case`, whose ``model`` holds every table with its defaults
    filled in (SI), ``specimens()`` and ``tests()`` the study's specimens and tests, and
    ``warnings`` what the checks warned about. A bad file raises one error naming the
    file, the field and the value."""
    return _load_case(path)


def open_run(path: str | Path) -> Run:
    """The run folder ``path`` (made by `shearbox run` or `build`); refused, naming the
    folder, where it is none."""
    runfolder.read_study(path)   # a folder without study.json is no run folder
    return Run(Path(path))


class Run:
    """A run folder, read on demand: the tables as `shearbox analyze` last wrote them,
    the curves and the test records as they are on disk now."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"shearbox.Run({str(self.path)!r})"

    @functools.cached_property
    def case(self) -> Case:
        """The resolved case the folder was built from (its case.json)."""
        return study.load_run_folder(self.path)

    @property
    def tests(self) -> list[str]:
        """The ids of the folder's tests, sorted (one folder each under DIR/tests/)."""
        return [folder.name for folder in readers.find_test_folders(self.path)]

    def test(self, test_id: str) -> runfolder.TestRecord:
        """One test's resolved parameters in SI (its test.json: law, n_particles, seed,
        sigma_pa, velocity_m_s, ...)."""
        return runfolder.read_test(self._test_folder(test_id))

    def status(self, test_id: str) -> runfolder.Status:
        """Where one test's stages stand (its status.json: ``stages``, ``error``,
        ``warnings``, ``wall_s``)."""
        return runfolder.read_status(self._test_folder(test_id), runfolder.TEST_STAGES)

    def results(self) -> pd.DataFrame:
        """results.csv: one row per test (τ_f, τ_cv, its state, the stability checks;
        the columns are docs/CONTRACTS.md's)."""
        return self._table(runfolder.results_path(self.path))

    def phi(self) -> pd.DataFrame:
        """phi.csv: φ per law and particle count, with its interval across specimens."""
        return self._table(runfolder.phi_path(self.path))

    def curve(self, test_id: str) -> pd.DataFrame:
        """One test's τ–displacement curve as the analysis reduces its shear.csv
        (shearbox.reduction.analysis.shear_curve, with the settings `shearbox analyze` used, else
        the defaults): disp_mm, tau_kpa, tau_smooth_kpa, dh_mm, dh_smooth_mm, psi_deg, a
        row per record, by displacement."""
        series = readers.read_series(runfolder.series_path(self._test_folder(test_id), "shear"))
        settings, _ = report.load_settings(self.path)
        return analysis.shear_curve(series.frame, settings)

    @property
    def figures(self) -> list[Path]:
        """The report's PNG figures in the folder (`shearbox report`), sorted by name;
        empty before the report is made."""
        return runfolder.figure_paths(self.path)

    @property
    def report(self) -> Path | None:
        """report.md, or None before `shearbox report` made it."""
        path = runfolder.report_path(self.path)
        return path if path.is_file() else None

    def _test_folder(self, test_id: str) -> Path:
        folder = runfolder.test_folder(self.path, test_id)
        if not (folder / runfolder.TEST_FILE).is_file():
            known = self.tests
            raise MissingFileError(f"no test {test_id!r} in {self.path} (tests: "
                                   f"{', '.join(known[:6])}{', …' if len(known) > 6 else ''})")
        return folder

    def _table(self, path: Path) -> pd.DataFrame:
        if not path.is_file():
            raise MissingFileError(f"{path} not found: run `shearbox analyze "
                                   f"{shlex.quote(str(self.path))}` first")
        return pd.read_csv(path)
