"""A built run folder of a small study and a fake engine that counts its runs."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from shearbox.run import study
from executor_helpers import small_case_dict
from shearbox.model.case import TimeStepWarning, parse_case

FAKE = Path(__file__).with_name("fake_engine.py")


@pytest.fixture
def fake_engine(tmp_path, monkeypatch):
    runs = tmp_path / "engine-runs.txt"
    runs.touch()
    monkeypatch.setenv("SHEARBOX_LMP", str(FAKE))
    monkeypatch.setenv("FAKE_ENGINE_RUNS", str(runs))
    return runs


@pytest.fixture
def built(tmp_path, fake_engine):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = parse_case(small_case_dict(laws=("spring", "distance")), str(tmp_path / "small.toml"))
    out = study.build(case, tmp_path / "run")
    return case, out


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory):
    """A single-node SLURM cluster of Debian's slurmctld, slurmd and munge, started once
    for the whole test run; stopped at its end (only the daemons it started)."""
    import testcluster

    reason = testcluster.missing()
    if reason:
        pytest.skip(reason)
    cluster = testcluster.LocalCluster(tmp_path_factory.mktemp("slurm"), cpus=2)
    try:
        cluster.start()
    except Exception as error:   # noqa: BLE001 - report the daemons' logs
        cluster.stop()
        raise RuntimeError(f"the test cluster did not start: {error}\n{cluster.log_tail()}") from error
    yield cluster
    cluster.stop()


@pytest.fixture
def no_site_settings(tmp_path, monkeypatch):
    """No user's or site's SLURM settings file leaks into a test."""
    from shearbox.run import slurm

    monkeypatch.delenv(slurm.SETTINGS_ENV, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
