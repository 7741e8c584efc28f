"""shearbox on a real SLURM: a single-node cluster of Debian's slurmctld, slurmd and munge
started by the suite (tests/executors/testcluster.py). It does not set the site option
kill_invalid_depend: a failed stage's dependents end only because each job asks for it.

Skipped, with the reason, where the SLURM binaries are absent; `make setup` installs them."""

from __future__ import annotations

import json
import time
import tomllib
import warnings
from pathlib import Path

import pytest

from executor_helpers import tiny_case_dict
from shearbox import cli
from shearbox.run import study
from shearbox.model.case import TimeStepWarning, parse_case
from shearbox.run import jobs, local, overview, slurm

pytestmark = pytest.mark.slurm


def wait_finished(out: Path, timeout: float, cluster) -> list[overview.StageRow]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        rows = overview.stage_rows(out)
        if overview.finished(rows):
            return rows
        time.sleep(0.5)
    raise AssertionError(f"still queued/running after {timeout} s:\n"
                         f"{overview.format_table(overview.stage_rows(out))}\n{cluster.log_tail()}")


def by_stage(rows):
    return {(r.ident, r.stage): r for r in rows}


def test_failed_stage_cancels_its_dependents_resubmit_and_cancel(
        built, fake_engine, slurm_cluster, no_site_settings, monkeypatch, capsys):
    case, out = built                 # one specimen, two tests (fake engine)
    monkeypatch.setenv("FAKE_ENGINE_FAIL", "1")
    monkeypatch.setenv("FAKE_ENGINE_SECONDS", "0.2")
    settings = slurm.load_settings(None)
    first = slurm.submit_study(case, out, settings, log=lambda *_: None)
    assert len(first) == 5 and all(s.new for s in first)
    pack_job = next(s.job_id for s in first if s.key.endswith("/pack"))
    compact_jobs = [s for s in first if s.key.endswith("/compact")]
    assert all(s.depends_on == [pack_job] for s in compact_jobs)
    rows = by_stage(wait_finished(out, 120, slurm_cluster))
    spec = case.specimens()[0].specimen_id
    assert rows[(spec, "pack")].state == "failed"
    assert "fake failure" in rows[(spec, "pack")].diagnosis
    for test in case.tests():
        for stage in ("compact", "shear"):
            row = rows[(test.test_id, stage)]
            assert row.state == "failed" and "earlier stage failed" in row.diagnosis, row
    assert len(fake_engine.read_text().splitlines()) == 1

    # resubmitting submits again what is not done; submitting once more, nothing new
    monkeypatch.delenv("FAKE_ENGINE_FAIL")
    monkeypatch.setenv("FAKE_ENGINE_SECONDS", "60")
    second = slurm.submit_study(case, out, settings, log=lambda *_: None)
    assert len(second) == 5 and all(s.new for s in second)
    assert jobs.job_of(out, f"specimens/{spec}/pack")["previous"] == [pack_job]
    deadline = time.monotonic() + 60      # the packing runs (its lock held), the rest waits
    while time.monotonic() < deadline:
        rows = by_stage(overview.stage_rows(out))
        if rows[(spec, "pack")].state == "running" and rows[(spec, "pack")].job:
            break
        time.sleep(0.2)
    pack_row = rows[(spec, "pack")]
    assert pack_row.state == "running" and pack_row.job == second[0].job_id, pack_row
    compact_row = rows[(case.tests()[0].test_id, "compact")]
    assert compact_row.state == "queued" and "Dependency" in compact_row.diagnosis, compact_row
    capsys.readouterr()
    assert cli.main(["run", str(out), "--executor", "slurm"]) == 0
    text = capsys.readouterr().out
    assert "5 stage(s) already queued or running" in text and "submitted" not in text, text

    assert cli.main(["cancel", str(out)]) == 0
    assert "cancelled 5 job(s)" in capsys.readouterr().out
    rows = by_stage(wait_finished(out, 120, slurm_cluster))
    assert all(r.state == "failed" for r in rows.values()), rows
    assert "cancelled" in rows[(case.tests()[0].test_id, "shear")].diagnosis
    assert not (out / "specimens" / spec / "packed.data").exists()


@pytest.mark.lammps
@pytest.mark.slow
def test_quick_case_through_slurm_is_the_local_run(tmp_path, slurm_cluster, no_site_settings, capsys):
    """The quick case (cut down) through SLURM, end to end, against the local executor
    on the same machine: serial runs of the same specimen give the same bytes."""
    from sim_helpers import engine_styles

    if engine_styles()[0] is None:
        pytest.skip("no LAMMPS engine (set SHEARBOX_LMP or build lmp_shearbox)")
    raw = tiny_case_dict()
    case_file = tmp_path / "tiny.toml"
    case_file.write_text(_toml(raw))
    on_slurm, here = tmp_path / "slurm", tmp_path / "local"
    assert cli.main(["run", str(case_file), "-o", str(on_slurm), "--executor", "slurm"]) == 0
    text = capsys.readouterr().out
    ids = [e["job_id"] for e in jobs.read_jobs(on_slurm)["jobs"].values()]
    assert len(ids) == 5 and all(i in text for i in ids), text
    # while SLURM runs it, the local executor runs the same study (serial)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(raw, str(case_file))
    study.build(case, here)
    outcomes = local.run_study(case, here, jobs=1, np_ranks=1, progress=False, log=lambda *_: None)
    assert all(o.ok for o in outcomes), [o.message for o in outcomes]
    rows = wait_finished(on_slurm, 600, slurm_cluster)
    assert all(r.state == "done" for r in rows), overview.format_table(rows)
    assert {r.job for r in rows} == set(ids)
    spec = case.specimens()[0].specimen_id
    assert (on_slurm / "specimens" / spec / "packed.data").read_bytes() == \
        (here / "specimens" / spec / "packed.data").read_bytes()
    for test in case.tests():
        for name in ("compact.csv", "shear.csv"):
            assert (on_slurm / "tests" / test.test_id / name).read_bytes() == \
                (here / "tests" / test.test_id / name).read_bytes(), (test.test_id, name)
    # each job left its output beside the stage; nothing is left to submit
    assert list((on_slurm / "tests" / case.tests()[0].test_id).glob("slurm-shear-*.out"))
    capsys.readouterr()
    assert cli.main(["status", str(on_slurm)]) == 0
    assert "5 stages: 5 done" in capsys.readouterr().out
    assert cli.main(["run", str(on_slurm), "--executor", "slurm"]) == 0
    assert "nothing to submit" in capsys.readouterr().out


def _toml(raw: dict) -> str:
    """A case dict as TOML (flat tables of numbers, strings and lists)."""
    def value(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)
    lines = []
    for table, body in raw.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {value(v)}" for k, v in body.items()]
        lines.append("")
    text = "\n".join(lines)
    assert tomllib.loads(text) == raw
    return text
