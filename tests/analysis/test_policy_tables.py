"""The policy tables (shearbox.studies.pages.policy_tables, printed by bench/policy_tables.py) on
the committed tables: its headline figure for the study's spring series agrees with a hand
computation from maru2019_figures/specimens.csv, and the committed policy_tables.md is its
output."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
from scipy import stats

from shearbox.studies.pages import policy_tables

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ROOT / "docs" / "results" / "maru2019_figures"


def printed(capsys) -> str:
    assert policy_tables.main(["--root", str(ROOT)]) == 0
    return capsys.readouterr().out


def test_the_spring_headline_is_the_t_interval_over_the_critical_state_specimens(capsys):
    text = printed(capsys)
    specimens = pd.read_csv(FIGURES / "specimens.csv")
    phi = specimens[(specimens["series"] == "spring [maru2019_cs]")
                    & (specimens["admit"] == "critical_state")]["phi_cv_deg"].to_numpy(float)
    n = len(phi)
    mean = phi.mean()
    low, high = stats.t.interval(0.95, n - 1, loc=mean, scale=phi.std(ddof=1) / math.sqrt(n))
    row = next(line for line in text.splitlines()
               if line.startswith("| spring, 1500 discs, rough walls") and "headline" in line)
    cells = [cell.strip() for cell in row.strip("|").split("|")]
    assert cells[2] == str(n) == "2"
    assert cells[3] == f"{mean:.2f}"
    assert cells[4] == f"{low:.2f} to {high:.2f}"
    # the sensitivity line (flagged included) stands beside it, labelled
    assert any(line.startswith("| spring, 1500 discs, rough walls") and "flagged included" in line
               for line in text.splitlines())


def test_the_committed_page_is_the_scripts_output(capsys):
    assert printed(capsys) == (FIGURES / "policy_tables.md").read_text(encoding="utf-8")
