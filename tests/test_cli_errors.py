"""The command line prints only shearbox's own errors as one line.

A bad case file, a missing input or a bad option is a ShearboxError (shearbox.errors) and
reads as ``shearbox <command>: error: <message>`` with exit status 2; any other exception
is a bug and keeps its stack, even a ValueError."""

from __future__ import annotations

import argparse

import pytest

from shearbox import cli, errors
from shearbox.model.case import CaseError
from shearbox.cli import status as status_command


def one_line_error(capsys, command: str) -> str:
    """The one stderr line of a refused command (and nothing else on stderr)."""
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"shearbox {command}: error: "), err
    return err


def test_a_bad_case_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[box]\nwidth_m = '20 kPa'\n")
    assert cli.main(["build", str(bad), "-o", str(tmp_path / "out")]) == 2
    err = one_line_error(capsys, "build")
    assert "box.width_m" in err and "20 kPa" in err
    assert not (tmp_path / "out").exists()


def test_a_missing_case_file_is_one_line(tmp_path, capsys):
    assert cli.main(["build", str(tmp_path / "nope.toml")]) == 2
    assert "case file not found" in one_line_error(capsys, "build")


def test_a_missing_run_folder_is_one_line(tmp_path, capsys):
    assert cli.main(["analyze", str(tmp_path / "nowhere")]) == 2
    assert "nowhere: run folder not found" in one_line_error(capsys, "analyze")


def test_a_bad_option_is_one_line(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text("")
    # refused before the engine is looked for or anything is built
    assert cli.main(["run", str(case), "--jobs", "0", "-o", str(tmp_path / "out")]) == 2
    assert "--jobs" in one_line_error(capsys, "run")
    assert not (tmp_path / "out").exists()
    assert cli.main(["analyze", str(tmp_path), "--peak-window-mm", "-1"]) == 2
    assert "peak window" in one_line_error(capsys, "analyze")


def test_a_damping_ratio_pair_granular_cannot_give_is_refused_with_the_case(tmp_path, capsys):
    """Refused by the case file's checks, not as a ValueError of the deck writer."""
    case = tmp_path / "h.toml"
    case.write_text('[study]\nlaws = ["hertz_mindlin"]\n\n[shear]\ndamping_ratio = 1e-5\n')
    assert cli.main(["build", str(case), "-o", str(tmp_path / "out")]) == 2
    assert "shear.damping_ratio" in one_line_error(capsys, "build")


def test_an_unexpected_value_error_keeps_its_stack(tmp_path, monkeypatch, capsys):
    """A ValueError that is not a shearbox error is a bug: it propagates, unprinted."""
    def broken(args: argparse.Namespace) -> int:
        raise ValueError("a bug deep inside")

    monkeypatch.setattr(status_command, "main", broken)
    with pytest.raises(ValueError, match="a bug deep inside"):
        cli.main(["status", str(tmp_path)])
    assert "error:" not in capsys.readouterr().err


def test_traceback_re_raises_a_shearbox_error(tmp_path):
    with pytest.raises(errors.MissingFileError, match="case file not found"):
        cli.main(["--traceback", "build", str(tmp_path / "nope.toml")])


def test_the_project_errors_keep_their_built_in_bases():
    """Callers that catch ValueError or FileNotFoundError keep working."""
    from shearbox.studies.compare import CompareError
    from shearbox.run.deck import DeckError
    from shearbox.run.slurm import SlurmError
    from shearbox.storage.runfolder import RunFolderError
    from shearbox.run.study import StudyError
    from shearbox.studies.sweep import SweepError
    from shearbox.output.visual import NoFramesError

    for error, base in ((CaseError, ValueError), (DeckError, ValueError),
                        (StudyError, ValueError), (RunFolderError, ValueError),
                        (SweepError, ValueError), (CompareError, ValueError),
                        (SlurmError, RuntimeError), (NoFramesError, FileNotFoundError),
                        (errors.MissingFileError, FileNotFoundError)):
        assert issubclass(error, errors.ShearboxError) and issubclass(error, base), error
    assert str(errors.MissingFileError("x.toml: not found")) == "x.toml: not found"
