"""What the golden files pin, computed from the code as it stands.

For every shipped case file: the decks of every specimen and test (comment lines and blank
lines aside), the initial data files, and each test's record (test.json) — the physical
content of a study, which a change of structure must leave alone. For the quick case's
spring test at 100 kPa: its shear series (shear.csv), from a real run.

`python tests/golden/regenerate.py --why "..."` rewrites the golden files and appends the
reason to tests/golden/CHANGES.md; a change that alters them on purpose does that and says
why."""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent / "files"
CASES = sorted((REPO / "cases").glob("*.toml"))
SERIES_CASE = REPO / "cases" / "quick.toml"
SERIES_TEST = "n200-s1-spring-100kpa"


def normalised_deck(text: str) -> str:
    """A deck without its comment lines and blank lines (comments may change freely)."""
    lines = [line.rstrip() for line in text.splitlines()]
    return "\n".join(line for line in lines if line.strip() and not line.lstrip().startswith("#")) + "\n"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def case_pins(case_file: Path, out_dir: Path) -> dict[str, str]:
    """{file in the run folder: sha256 of its pinned content} for one case built afresh."""
    from shearbox.run import study
    from shearbox.run import local
    from shearbox.model.case import load_case

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        case = load_case(case_file)
    folder = study.build(case, out_dir)
    pins: dict[str, str] = {}
    for path in sorted(folder.rglob("*")):
        if not path.is_file():
            continue
        rel = path.relative_to(folder).as_posix()
        if path.name.startswith("in."):
            pins[rel] = _digest(normalised_deck(path.read_text()))
        elif path.name == "initial.data":
            pins[rel] = _digest(path.read_text())
        elif path.name == "test.json":
            pins[rel] = _digest(json.dumps(json.loads(path.read_text()), sort_keys=True))
    return pins


def golden_file(case_file: Path) -> Path:
    return GOLDEN / f"{case_file.stem}.json"


SERIES_FILE = GOLDEN / "quick_series.csv"


def run_series(out_dir: Path) -> str:
    """The shear series of the quick case's spring test at 100 kPa, run for real (serial)."""
    from shearbox.run import study
    from shearbox.run import local
    from shearbox.model.case import load_case

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        case = load_case(SERIES_CASE)
    study.build(case, out_dir)
    outcomes = local.run_study(case, out_dir, jobs=1, progress=False, log=lambda *_: None,
                               patterns=[SERIES_TEST])
    failed = [o for o in outcomes if not o.ok]
    if failed:
        raise RuntimeError(f"the golden series' run failed: {failed}")
    return (out_dir / "tests" / SERIES_TEST / "shear.csv").read_text()
