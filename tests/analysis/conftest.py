"""Fixtures for the analysis tests; the synthetic run folders are built by synthetic.py."""

from __future__ import annotations

import pytest

from shearbox import cli

from .synthetic import make_run


@pytest.fixture(autouse=True)
def only_analysis_commands(monkeypatch):
    """cli.main builds every subcommand's parser; these tests need only analyze and report,
    so they do not depend on the build/run commands' modules."""
    monkeypatch.setattr(cli, "COMMANDS", {name: cli.COMMANDS[name] for name in ("analyze", "report")})


@pytest.fixture
def synthetic_run(tmp_path):
    """A builder: synthetic_run(**options) -> the run folder."""
    def build(**options):
        run_dir = tmp_path / "run"
        make_run(run_dir, **options)
        return run_dir
    return build
