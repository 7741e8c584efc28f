"""The Python interface of docs/api.md: its example runs as written, and the interface
reads what the commands wrote.

The run folder is a synthetic one (tests/analysis/synthetic.py: two laws, two loads, two
specimens, curves of known peak), analysed and reported as `shearbox analyze` and
`shearbox report` do it, so no engine runs here; it stands where the example names it,
runs/quick, beside a copy of cases/quick.toml.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import shearbox
from analysis.synthetic import make_run, write_case
from shearbox.reduction import analysis
from shearbox.output import report
from shearbox.errors import MissingFileError

REPO = Path(__file__).resolve().parents[1]
API_DOC = REPO / "docs" / "api.md"


def example() -> str:
    (block,) = re.findall(r"```python\n(.*?)```", API_DOC.read_text(encoding="utf-8"),
                          flags=re.DOTALL)
    return block


def build_run(run_dir: Path, reported: bool = True) -> None:
    make_run(run_dir, sigmas_kpa=(100, 200), seeds=(1, 2))
    write_case(run_dir)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the synthetic specimens' notes
        report.write_tables(run_dir, analysis.analyze_run(run_dir), "shearbox analyze runs/quick")
        if reported:
            report.build_report(run_dir, "shearbox report runs/quick", snapshots="none")


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """A folder with what the example names: cases/quick.toml and runs/quick."""
    root = tmp_path_factory.mktemp("api")
    (root / "cases").mkdir()
    shutil.copy(REPO / "cases" / "quick.toml", root / "cases" / "quick.toml")
    build_run(root / "runs" / "quick")
    return root


def test_the_example_of_docs_api_runs_as_written(workdir, monkeypatch, capsys):
    monkeypatch.chdir(workdir)
    exec(compile(example(), str(API_DOC), "exec"), {"__name__": "__main__"})
    printed = capsys.readouterr().out
    run = shearbox.open_run(workdir / "runs" / "quick")
    assert run.tests[0] in printed
    assert "phi_cv_deg" in printed
    assert all(path.name in printed for path in run.figures)


def test_a_run_reads_what_the_commands_wrote(workdir):
    run = shearbox.open_run(workdir / "runs" / "quick")
    assert len(run.tests) == 8 and run.tests == sorted(run.tests)
    results = run.results()
    assert sorted(results["test_id"]) == run.tests
    assert set(run.phi()["law"]) == {"spring", "distance"}
    assert run.case.model.study.name == "quick"
    test_id = run.tests[0]
    assert run.test(test_id).test_id == test_id
    assert run.status(test_id).state("shear").value == "done"
    curve = run.curve(test_id)
    assert list(curve.columns) == ["disp_mm", "tau_kpa", "tau_smooth_kpa", "dh_mm",
                                   "dh_smooth_mm", "psi_deg"]
    # the curve is the analysis' own: its largest smoothed tau is results.csv's peak
    row = results.set_index("test_id").loc[test_id]
    assert curve["tau_smooth_kpa"].max() == pytest.approx(row["tau_peak_kpa"], rel=1e-6)
    names = {path.name for path in run.figures}
    assert {"tau_n1500_s100.png", "tau_n1500_s200.png", "mohr_coulomb_n1500.png",
            "dilatancy_n1500.png"} <= names
    assert all(path.is_file() for path in run.figures)
    assert run.report is not None and run.report.name == "report.md"


def test_what_is_missing_is_said_in_one_line(tmp_path, workdir):
    with pytest.raises(MissingFileError, match="not a shearbox run folder"):
        shearbox.open_run(tmp_path)
    run = shearbox.open_run(workdir / "runs" / "quick")
    with pytest.raises(MissingFileError, match="no test 'n9-s9-spring-1kpa'"):
        run.curve("n9-s9-spring-1kpa")
    unanalysed = tmp_path / "fresh"
    make_run(unanalysed, laws={"spring": 20.0}, sigmas_kpa=(100,), seeds=(1,), data_files=False)
    fresh = shearbox.open_run(unanalysed)
    with pytest.raises(MissingFileError, match="run `shearbox analyze .*fresh` first"):
        fresh.results()
    assert fresh.figures == [] and fresh.report is None


def test_the_interface_is_what_the_package_exports():
    assert {"load_case", "open_run", "Run", "window_mean", "WindowMean",
            "__version__"} == set(shearbox.__all__)
    assert all(hasattr(shearbox, name) for name in shearbox.__all__)
    with pytest.raises(AttributeError):
        shearbox.no_such_name  # noqa: B018


def test_importing_the_package_does_not_import_the_interface():
    """`import shearbox` stays what every command and window_mean pay for: the interface,
    with pandas and the run-folder stack, is loaded on first use."""
    code = ("import sys, shearbox; "
            "print(sorted(m for m in ('shearbox.api', 'pandas', 'pydantic') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=REPO, check=True)
    assert done.stdout.strip() == "[]"
