"""The golden tests: the decks, initial data and test records of
every shipped case, and the quick case's shear series, stay what they were unless a change
regenerates them on purpose (tests/golden/regenerate.py, which records why)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pins  # noqa: E402

REGENERATE = "python tests/golden/regenerate.py --why '...'"


@pytest.mark.parametrize("case_file", pins.CASES, ids=lambda p: p.stem)
def test_decks_and_records_are_unchanged(case_file, tmp_path):
    golden = pins.golden_file(case_file)
    assert golden.exists(), f"no golden file for {case_file.name}: {REGENERATE}"
    expected = json.loads(golden.read_text())
    actual = pins.case_pins(case_file, tmp_path / "run")
    missing = sorted(set(expected) - set(actual))
    extra = sorted(set(actual) - set(expected))
    differ = sorted(k for k in set(expected) & set(actual) if expected[k] != actual[k])
    assert not (missing or extra or differ), (
        f"{case_file.name}: missing {missing[:5]}, new {extra[:5]}, changed {differ[:5]} "
        f"(of {len(expected)}); if on purpose: {REGENERATE}")


@pytest.mark.lammps
def test_quick_case_series_is_unchanged(tmp_path):
    from sim_helpers import engine_has_pair

    if not engine_has_pair("gran/distance"):
        pytest.skip("engine has no pair style gran/distance (build lmp_shearbox)")
    expected = pins.SERIES_FILE.read_text()
    actual = pins.run_series(tmp_path / "run")
    if actual != expected:
        old, new = expected.splitlines(), actual.splitlines()
        first = next((i for i, (a, b) in enumerate(zip(old, new)) if a != b), min(len(old), len(new)))
        pytest.fail(f"quick series differs from line {first + 1} "
                    f"({len(old)} golden lines, {len(new)} now): "
                    f"{old[first] if first < len(old) else '<end>'!r} vs "
                    f"{new[first] if first < len(new) else '<end>'!r}; if on purpose: {REGENERATE}")
