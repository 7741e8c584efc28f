"""The product speaks of the product: no tracked text cites an issue number, a section of
a tracker's issue, the period of work in which something was decided, or the date of a
decision. A reader of the repository has the code and its documents, not the tracker or
the history of its making; a sentence says why something is so, which stays true, rather
than when or where it was decided, which tells the reader nothing they can check.

Flagged, with file:line:

* "issue 12", "issues 5", "issue #3";
* a bare section number, "§4" or "§3 of ...": the paper's sections are cited as §2.4 (a
  section and a subsection), which stays allowed;
* the word for a period of work, "session" (pytest's fixture scope of that name aside);
* ISO dates, 2026-12-16 (a timestamp in test data, 2026-01-01T00:00, aside).

Allowed: the dates of tests/golden/CHANGES.md, a log whose lines are dated by its format
(tests/golden/regenerate.py writes them). Nothing else is.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: files whose lines carry a date by their format
DATED_LOGS = ("tests/golden/CHANGES.md",)
#: this file names what it looks for
SELF = Path(__file__).resolve().relative_to(ROOT).as_posix()

ISSUE = re.compile(r"\bissues?\s*#?\d+", re.IGNORECASE)
SECTION = re.compile(r"§\s*\d+(?![.\d])")
PERIOD = re.compile(r"\bsessions?\b", re.IGNORECASE)
FIXTURE_SCOPE = re.compile(r"""scope\s*=\s*["']session["']""")
DATE = re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b(?!T\d)")


def tracked_text_files(root: Path) -> list[str]:
    try:
        listed = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True,
                                check=True, timeout=60).stdout.decode()
    except (OSError, subprocess.SubprocessError):
        pytest.skip("not a git checkout: no list of tracked files")
    return sorted(name for name in listed.split("\0") if name and name != SELF)


def occurrences(root: Path, name: str) -> list[str]:
    """``file:line: text`` of every flagged line of one file (none for binary files)."""
    try:
        data = (root / name).read_bytes()
    except OSError:          # listed but deleted in the work tree
        return []
    if b"\0" in data[:8192]:
        return []
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return []
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        prose = FIXTURE_SCOPE.sub("", line)
        hit = ISSUE.search(prose) or SECTION.search(prose) or PERIOD.search(prose)
        if hit is None and name not in DATED_LOGS:
            hit = DATE.search(prose)
        if hit is not None:
            found.append(f"{name}:{number}: {line.strip()[:120]}")
    return found


def test_the_product_text_speaks_of_the_product():
    found = [hit for name in tracked_text_files(ROOT) for hit in occurrences(ROOT, name)]
    assert not found, ("say why, not when or where it was decided (no issue numbers, "
                       "tracker sections, periods of work or dates of decisions):\n"
                       + "\n".join(found))


def test_the_scanner_finds_what_it_looks_for(tmp_path):
    # the flagged words are split so that a grep of the repository does not stop here
    (tmp_path / "sample.md").write_text(
        "fine, as the paper's §2.4 says\n"              # 1: allowed
        "as decided in iss" "ue 11\n"                   # 2
        "since this sess" "ion\n"                       # 3
        '@pytest.fixture(scope="sess' 'ion")\n'         # 4: allowed
        "measured 20" "26-12-16\n"                      # 5
        "created 20" "26-01-01T00:00:00\n"              # 6: allowed
        "see \u00a7" "3 of the plan\n")                 # 7
    hits = occurrences(tmp_path, "sample.md")
    assert [hit.split(":")[1] for hit in hits] == ["2", "3", "5", "7"], hits
    log = tmp_path / DATED_LOGS[0]
    log.parent.mkdir(parents=True)
    log.write_text("- 20" "26-12-16: pinned\n- 20" "26-12-17: pinned (iss" "ue 3)\n")
    assert [hit.split(":")[1] for hit in occurrences(tmp_path, DATED_LOGS[0])] == ["2"]
