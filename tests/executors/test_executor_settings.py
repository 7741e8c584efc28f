"""The executors' settings without a cluster: --jobs default, SLURM site settings,
the sbatch command and job script, the MPI launcher inside an allocation."""

from __future__ import annotations

import pytest

from shearbox.run import runner
from shearbox.run import jobs, local, slurm


def test_jobs_default_to_cores_over_np(monkeypatch):
    monkeypatch.setattr(local, "cores", lambda: 8)
    assert [local.default_jobs(n) for n in (1, 2, 3, 8, 16)] == [8, 4, 2, 1, 1]


def test_settings_file_then_options(tmp_path, monkeypatch):
    monkeypatch.delenv(slurm.SETTINGS_ENV, raising=False)
    path = tmp_path / "slurm.toml"
    path.write_text('partition = "compute"\naccount = "p1"\ntime = "02:00:00"\n'
                    'setup = ["module load openmpi/4.1"]\nsbatch_args = ["--mem-per-cpu=2G"]\n'
                    'launcher = "srun"\n[stage_time]\nshear = "12:00:00"\n')
    s = slurm.load_settings(path, account="p2", setup=["source /opt/env"], time=None)
    assert (s.partition, s.account, s.time_of("pack"), s.time_of("shear")) == (
        "compute", "p2", "02:00:00", "12:00:00")
    assert s.setup == ["module load openmpi/4.1", "source /opt/env"]
    cmd = slurm.sbatch_command(s, "sb-x-shear-t1", 4, "shear", tmp_path / "o-%j.out", tmp_path,
                               tmp_path / "job.sh", ["12"])
    for part in ("--ntasks=4", "--kill-on-invalid-dep=yes", "--dependency=afterok:12",
                 "--partition=compute", "--account=p2", "--time=12:00:00", "--mem-per-cpu=2G"):
        assert part in cmd, cmd
    assert cmd[-1] == str(tmp_path / "job.sh")
    script = slurm.job_script(s, ["/r", "--test", "t1", "--stage", "shear"], 4, "t")
    lines = script.splitlines()
    assert lines[0] == "#!/bin/bash" and "module load openmpi/4.1" in lines
    assert "export SHEARBOX_MPIEXEC='srun --mpi=pmix -n {np}'" in lines
    assert lines[-1].startswith("exec ") and lines[-1].endswith("--stage shear --np 4")
    assert "-m shearbox.cli.stage /r --test t1" in lines[-1]
    s2 = slurm.load_settings(None, shearbox=["/opt/venv/bin/shearbox"])
    assert slurm.job_script(s2, ["/r", "--specimen", "n1"], 1, "t").splitlines()[-1] == \
        "exec /opt/venv/bin/shearbox stage /r --specimen n1 --np 1"


def test_settings_refuse_unknown_keys_and_launchers(tmp_path):
    path = tmp_path / "slurm.toml"
    path.write_text('partion = "compute"\n')
    with pytest.raises(slurm.SlurmError, match="partion"):
        slurm.load_settings(path)
    with pytest.raises(slurm.SlurmError, match="launcher"):
        slurm.load_settings(None, launcher="aprun")
    with pytest.raises(slurm.SlurmError, match="not found"):
        slurm.load_settings(tmp_path / "none.toml")


def test_no_settings_file_is_no_site_option(tmp_path, monkeypatch):
    monkeypatch.delenv(slurm.SETTINGS_ENV, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    s = slurm.load_settings(None)
    cmd = slurm.sbatch_command(s, "n", 1, "pack", tmp_path / "o", tmp_path, tmp_path / "j", [])
    assert not any(c.startswith(("--partition", "--account", "--time", "--dependency")) for c in cmd)


def test_mpi_launcher_from_the_environment(monkeypatch):
    monkeypatch.delenv("SHEARBOX_MPIEXEC", raising=False)
    assert runner.command("in.x", "log.x", np=2, engine="lmp")[0] == "mpirun"
    monkeypatch.setenv("SHEARBOX_MPIEXEC", "srun --mpi=pmix -n {np}")
    assert runner.command("in.x", "log.x", np=3, engine="lmp")[:5] == [
        "srun", "--mpi=pmix", "-n", "3", "lmp"]
    assert runner.command("in.x", "log.x", np=1, engine="lmp")[0] == "lmp"


def test_job_records_keep_earlier_ids(tmp_path):
    key = jobs.stage_key("tests", "t1", "shear")
    jobs.record_job(tmp_path, key, "7", stage="shear")
    jobs.record_job(tmp_path, key, "12", stage="shear")
    entry = jobs.job_of(tmp_path, key)
    assert entry["job_id"] == "12" and entry["previous"] == ["7"]
    jobs.record_cancelled(tmp_path, ["12", "9"])
    assert jobs.read_jobs(tmp_path)["cancelled"] == ["9", "12"]
    with pytest.raises(ValueError):
        jobs.stage_key("test", "t1", "shear")


def test_the_documented_settings_file_is_valid():
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "docs" / "slurm.example.toml"
    s = slurm.load_settings(example)
    assert s.partition and s.account and s.setup and s.time_of("shear") != s.time_of("compact")
