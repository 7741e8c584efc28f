"""Ordinary mistakes, each as a user makes it, end in one line naming the path and what to
do, exit status 2, and leave the output folder as it was (docs/CONTRACTS.md, "Errors and
the command line"). Each of these once ended in a traceback, or in a study silently built
wrong; a traceback is now only for shearbox's own bugs."""

from __future__ import annotations

import errno
import json
import os
import shlex
import shutil
import warnings
from pathlib import Path

import pytest

from shearbox import cli, paths
from shearbox.model import cost
from shearbox.storage import runfolder
from shearbox.run import study
from shearbox.model.case import TimeStepWarning, load_case

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "cases" / "quick.toml"
FAKE_ENGINE = ROOT / "tests" / "executors" / "fake_engine.py"


def one_line(capsys, command: str) -> str:
    """The one stderr line of a refused command (and nothing else on stderr)."""
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"shearbox {command}: error: "), err
    return err


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` and its bytes (a folder left as it was has the same)."""
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else b"<dir>")
            for p in sorted(folder.rglob("*"))}


@pytest.fixture
def case_file(tmp_path):
    """A copy of the quick case, to change."""
    def write(text: str | bytes | None = None, name: str = "quick.toml") -> Path:
        path = tmp_path / name
        if text is None:
            shutil.copy(QUICK, path)
        elif isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)
        return path
    return write


@pytest.fixture
def no_engine(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEARBOX_LMP", str(tmp_path / "no-engine"))


# --------------------------------------------------------------------------- encoding
def test_a_byte_of_another_encoding_in_a_comment_is_one_line(tmp_path, case_file, capsys):
    path = case_file(b"# caf\xe9 (Latin-1)\n" + QUICK.read_bytes())
    assert cli.main(["build", str(path), "-o", str(tmp_path / "out")]) == 2
    err = one_line(capsys, "build")
    assert str(path) in err and "0xe9" in err and "line 1, column 6" in err and "UTF-8" in err
    assert not (tmp_path / "out").exists()


def test_a_sweep_whose_base_is_not_utf8_is_one_line(tmp_path, case_file, capsys):
    base = case_file(b"# \xff\n" + QUICK.read_bytes(), name="base.toml")
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(f'[sweep]\nbase = "{base}"\n\n[variants.a]\n')
    assert cli.main(["sweep", str(sweep_file), "--check"]) == 2
    assert str(base) in one_line(capsys, "sweep")


# --------------------------------------------------------------------------- folders and files
def test_sweep_given_a_folder_is_one_line(tmp_path, capsys):
    assert cli.main(["sweep", str(tmp_path)]) == 2
    assert "is a folder, not a sweep file" in one_line(capsys, "sweep")


def test_analyze_given_a_file_is_one_line_saying_so(tmp_path, capsys):
    path = tmp_path / "results.csv"
    path.write_text("x\n")
    assert cli.main(["analyze", str(path)]) == 2
    assert f"{path} is a file, not a run folder" in one_line(capsys, "analyze")


def test_build_given_a_folder_that_is_no_run_folder_is_one_line(tmp_path, capsys):
    assert cli.main(["build", str(tmp_path)]) == 2
    assert "is a folder" in one_line(capsys, "build")


@pytest.mark.parametrize("command", ["build", "run"])
def test_an_existing_file_as_output_is_one_line(tmp_path, case_file, command, capsys, no_engine):
    target = tmp_path / "results.txt"
    target.write_text("keep me")
    assert cli.main([command, str(case_file()), "-o", str(target)]) == 2
    assert f"{target} is a file, not a folder" in one_line(capsys, command)
    assert target.read_text() == "keep me"


def test_sweep_and_compare_refuse_an_existing_file_as_output(tmp_path, capsys):
    target = tmp_path / "results.txt"
    target.write_text("keep me")
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(f'[sweep]\nbase = "{QUICK}"\n\n[variants.a]\n')
    assert cli.main(["sweep", str(sweep_file), "-o", str(target)]) == 2
    assert "is a file, not a folder" in one_line(capsys, "sweep")
    assert cli.main(["compare", str(tmp_path), str(tmp_path), "-o", str(target)]) == 2
    assert "is a file, not a folder" in one_line(capsys, "compare")
    assert target.read_text() == "keep me"


@pytest.mark.parametrize("where", ["tests", "specimens", "specimens/n200-s1",
                                   "tests/n200-s1-spring-100kpa"])
def test_a_file_where_the_study_needs_a_folder_is_one_line(tmp_path, case_file, where, capsys):
    out = tmp_path / "out"
    (out / where).parent.mkdir(parents=True, exist_ok=True)
    (out / where).write_text("not a folder")
    before = tree(out)
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 2
    assert f"{out / where} is a file where" in one_line(capsys, "build")
    assert tree(out) == before


def test_a_folder_where_the_study_writes_a_file_is_one_line(tmp_path, case_file, capsys):
    out = tmp_path / "out"
    (out / "case.json").mkdir(parents=True)
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 2
    assert "is a folder where the study writes a file" in one_line(capsys, "build")


@pytest.mark.parametrize("where", ["/proc", "/proc/self/shearbox-out", "/proc/shearbox-out"])
def test_a_pseudo_file_system_is_one_line(case_file, where, capsys):
    assert cli.main(["build", str(case_file()), "-o", where]) == 2
    err = one_line(capsys, "build")
    assert "cannot write in /proc" in err and "choose a folder" in err


@pytest.mark.parametrize("code, hint", [(errno.EROFS, "read-only"),
                                         (errno.EACCES, "permission")])
def test_a_read_only_or_unwritable_folder_is_one_line(tmp_path, case_file, monkeypatch, capsys,
                                                     code, hint):
    """What the file system says when asked to create a file there: the tests run as root,
    whom permission bits do not stop, so the refusal is given by the file system call."""
    def refuse(*args, **kwargs):
        raise OSError(code, os.strerror(code), str(kwargs.get("dir", "")))

    monkeypatch.setattr(paths.tempfile, "mkstemp", refuse)
    out = tmp_path / "ro" / "out"
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 2
    err = one_line(capsys, "build")
    assert f"cannot write in {tmp_path}" in err and hint in err
    assert not (tmp_path / "ro").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes a folder without write permission")
def test_a_folder_without_write_permission_is_one_line(tmp_path, case_file, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    assert cli.main(["build", str(case_file()), "-o", str(locked / "out")]) == 2
    assert "Permission denied" in one_line(capsys, "build")


def test_a_full_disk_is_one_line_and_leaves_no_folder_behind(tmp_path, case_file, monkeypatch,
                                                           capsys):
    """The disk fills up half-way through the build: one line, the new folder taken away,
    no temporary file left; with space again the same build succeeds."""
    real = Path.write_text
    written = []

    def fill_up(self, *args, **kwargs):
        written.append(self)
        if len(written) > 4:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", fill_up)
    out = tmp_path / "out"
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 2
    err = one_line(capsys, "build")
    assert "No space left on device" in err and "free some space" in err and str(tmp_path) in err
    assert not out.exists()
    monkeypatch.setattr(Path, "write_text", real)
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 0


def test_a_full_disk_during_a_run_is_one_line(tmp_path, monkeypatch, capsys):
    """An ENOSPC out of any command (a record written while running) is one line naming the
    file; other OSErrors stay a bug's traceback."""
    from shearbox.cli import status as status_command

    def full(args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp_path / "status.json"))

    monkeypatch.setattr(status_command, "main", full)
    assert cli.main(["status", str(tmp_path)]) == 2
    assert f"{tmp_path / 'status.json'}: No space left on device" in one_line(capsys, "status")

    def bug(args):
        raise OSError(errno.EBADF, "Bad file descriptor")

    monkeypatch.setattr(status_command, "main", bug)
    with pytest.raises(OSError):
        cli.main(["status", str(tmp_path)])


def test_write_atomically_leaves_no_temporary_file_on_a_full_disk(tmp_path, monkeypatch):
    def full(self, *args, **kwargs):
        self.touch()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OSError):
        paths.write_atomically(tmp_path / "status.json", "{}")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- refused before writing
def test_an_infinite_plate_mass_is_refused_before_anything_is_written(tmp_path, case_file,
                                                                     capsys):
    """It once failed after study.json was written, and the corrected case was then refused
    as "another study" until the folder was deleted by hand."""
    path = case_file(QUICK.read_text().replace("[box]\n", "[box]\nplate_mass_kg = inf\n", 1))
    out = tmp_path / "out"
    assert cli.main(["build", str(path), "-o", str(out)]) == 2
    assert "box.plate_mass_kg = inf" in one_line(capsys, "build")
    assert not out.exists()
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 0


def test_a_refused_case_leaves_a_run_folder_as_it_was(tmp_path, case_file, capsys):
    out = tmp_path / "out"
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 0
    before = tree(out)
    capsys.readouterr()
    bad = case_file(QUICK.read_text().replace("[box]\n", "[box]\nplate_mass_kg = inf\n", 1),
                    name="bad.toml")
    assert cli.main(["build", str(bad), "-o", str(out)]) == 2
    other = case_file(QUICK.read_text().replace("seeds = [1, 2, 3, 4, 5]", "seeds = [1, 2, 3, 4, 6]"),
                      name="other.toml")
    assert cli.main(["build", str(other), "-o", str(out)]) == 2
    assert "holds another study" in capsys.readouterr().err
    assert tree(out) == before


def test_a_build_that_fails_half_way_takes_its_new_folder_away(tmp_path, monkeypatch):
    """Whatever the checks could not know (here a deck writer that fails on the third
    test) leaves no half-built folder a corrected case would be refused from."""
    from shearbox.run import deck

    real, calls = deck.write_test_decks, []

    def fails(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise deck.DeckError("<deck>", "x", 1, "refused")
        return real(*args, **kwargs)

    monkeypatch.setattr(deck, "write_test_decks", fails)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = load_case(QUICK)
    with pytest.raises(deck.DeckError):
        study.build(case, tmp_path / "new" / "out")
    assert not (tmp_path / "new").exists()


# --------------------------------------------------------------------------- the engine
@pytest.mark.parametrize("engine, said", [
    ("/tmp", "is a folder, not an executable"),
    ("missing", "not found"),
    ("data", "is not a program"),
    ("not-executable", "no execute permission"),
])
def test_a_missing_or_wrong_engine_is_one_line_before_anything_is_built(
        tmp_path, case_file, monkeypatch, capsys, engine, said):
    """SHEARBOX_LMP=/tmp was diagnosed as "killed, out of memory, or MPI failure" after the
    study was built."""
    path = {"/tmp": Path("/tmp"), "missing": tmp_path / "lmp"}.get(engine, tmp_path / engine)
    if engine == "data":
        path.write_text("not a program")
        path.chmod(0o755)
    elif engine == "not-executable":
        path.write_bytes(b"\x7fELF....")
        path.chmod(0o644)
    monkeypatch.setenv("SHEARBOX_LMP", str(path))
    out = tmp_path / "out"
    assert cli.main(["run", str(case_file()), "-o", str(out), "--no-progress"]) == 2
    err = one_line(capsys, "run")
    assert str(path) in err and said in err and "SHEARBOX_LMP" in err
    assert not out.exists()


def test_run_deck_refuses_an_engine_that_is_a_folder(tmp_path):
    from shearbox.run import runner
    from shearbox.errors import MissingFileError

    with pytest.raises(MissingFileError, match="is a folder"):
        runner.run_deck(tmp_path, "in.x", "log.x", engine=tmp_path)


def test_a_specimen_source_that_is_no_run_folder_is_refused_before_building(
        tmp_path, case_file, monkeypatch, capsys):
    monkeypatch.setenv("SHEARBOX_LMP", str(FAKE_ENGINE))
    out = tmp_path / "out"
    assert cli.main(["run", str(case_file()), "-o", str(out), "--specimens-from",
                     str(tmp_path / "nowhere")]) == 2
    assert "--specimens-from" in one_line(capsys, "run")
    assert not out.exists()


# --------------------------------------------------------------------------- cost
def test_build_prints_the_cost_estimate(tmp_path, case_file, capsys):
    assert cli.main(["build", str(case_file()), "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "estimated cost: at most 0.4" in out and "core-hours" in out


def test_a_study_above_the_cost_limit_is_refused_unless_accepted(tmp_path, case_file, capsys):
    """The largest shipped study with twelve seeds (about 305 core-hours): refused,
    nothing written; the limit and the way past it are in the line."""
    path = case_file((ROOT / "cases" / "maru2019_cs_n6000.toml").read_text()
                     .replace("seeds = [1, 2, 3]", "seeds = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]"))
    out = tmp_path / "out"
    assert cli.main(["build", str(path), "-o", str(out)]) == 2
    err = one_line(capsys, "build")
    assert "above the limit of 250" in err and "--accept-cost" in err and str(path) in err
    assert not out.exists()


def test_accept_cost_builds_a_study_above_the_limit(tmp_path, case_file, monkeypatch, capsys):
    monkeypatch.setattr(cost, "COST_LIMIT_CORE_HOURS", 0.1)    # the quick case: 0.46
    out = tmp_path / "out"
    assert cli.main(["build", str(case_file()), "-o", str(out)]) == 2
    assert "--accept-cost" in one_line(capsys, "build")
    assert not out.exists()
    assert cli.main(["build", str(case_file()), "-o", str(out), "--accept-cost"]) == 0
    assert runfolder.is_run_folder(out)


def test_every_shipped_case_and_sweep_is_within_the_cost_limit_or_accepted_by_make(repo):
    """The limit is set above every shipped study; a Makefile target that runs one above
    it passes --accept-cost."""
    from shearbox.studies import sweep

    makefile = (repo / "Makefile").read_text()
    for path in sorted((repo / "cases").glob("*.toml")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TimeStepWarning)
            hours = cost.study_estimate(load_case(path)).core_hours
        if hours > cost.COST_LIMIT_CORE_HOURS:
            assert path.stem in makefile and "--accept-cost" in makefile, path
    for path in sorted((repo / "sweeps").glob("*.toml")):
        found = sweep.load_sweep(path)
        hours = sum(cost.study_estimate(sweep.variant_case(found.base, v)).core_hours
                    for v in found.variants)
        assert hours <= cost.COST_LIMIT_CORE_HOURS, path


# --------------------------------------------------------------------------- what is named
def test_compare_names_the_folders_case_json_not_the_file_it_was_built_from(tmp_path, capsys):
    """A folder whose case.json is refused: the line names that case.json, the file that
    was checked, not the case file the folder was once built from (which may have changed
    since, or be gone)."""
    out, good = tmp_path / "run", tmp_path / "good"
    for folder in (out, good):
        assert cli.main(["build", str(QUICK), "-o", str(folder)]) == 0
    data = json.loads((out / "case.json").read_text())
    data["contact"]["mu"] = 51.0
    (out / "case.json").write_text(json.dumps(data))
    capsys.readouterr()
    assert cli.main(["compare", str(good), str(out)]) == 2
    err = one_line(capsys, "compare")
    assert f"{out / 'case.json'}: contact.mu" in err and str(QUICK) not in err


def test_the_rerun_hint_is_shell_quoted(tmp_path, case_file, monkeypatch, capsys):
    from shearbox.run import local

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setenv("SHEARBOX_LMP", str(FAKE_ENGINE))
    monkeypatch.setattr(local, "run_study", interrupted)
    out = tmp_path / "my runs" / "quick; rm -rf x"
    assert cli.main(["run", str(case_file()), "-o", str(out), "--no-progress"]) == 130
    hint = capsys.readouterr().out
    assert f"`shearbox run {shlex.quote(str(out))}`" in hint
    assert shlex.split(hint.split("`")[-2]) == ["shearbox", "run", str(out)]


def test_the_reports_run_command_is_shell_quoted(tmp_path):
    from shearbox.output import report

    run = tmp_path / "a run"
    run.mkdir()
    runfolder.write_study(run, {"case_file": "my cases/quick.toml"})
    assert shlex.split(report.run_command(run)) == ["shearbox", "run", "my cases/quick.toml",
                                                    "-o", str(run)]
