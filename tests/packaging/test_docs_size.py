"""docs/ stays small enough to clone and browse.

Budgets, and why these numbers:

* **a figure: 300 kB** (``shearbox.output.report.FIGURE_BUDGET_BYTES``, the figure the report
  code saves under). A report folder holds dozens of figures (snapshots, force networks
  and rotation maps per test), so their size is what makes a repository slow to clone.
  ``report.save_png`` writes 256-colour PNGs, a third the size of matplotlib's RGBA ones
  at the same pixels (a 2000-disc force network: 165 kB against 508 kB), and the densest
  figure the code draws stays under the budget with room to spare
  (tests/visual/test_force_network.py); a committed figure over it was saved another way.
* **docs/ in all: 30 MB.** After the superseded 3 mm study left and the figures over
  300 kB were re-saved with a palette, docs/ holds about 21 MB, of which a full-size
  study's report folder is 1–4 MB. 30 MB leaves room for a few more such studies (a
  third of that size, saved by today's code) before anyone has to decide what goes; past
  it, move finished material out (a tag keeps it, as `study-3mm` keeps the 3 mm study)
  rather than raise the budget.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from shearbox.output.report import FIGURE_BUDGET_BYTES

ROOT = Path(__file__).resolve().parents[2]
DOCS_BUDGET_BYTES = 30_000_000
FIGURE_SUFFIXES = {".png", ".jpg", ".jpeg", ".gif", ".svg"}


def docs_files() -> list[Path]:
    """The files of docs/ that a commit would hold: tracked and not ignored, or, outside a
    git checkout, every file."""
    try:
        listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard",
                                 "-z", "docs"], cwd=ROOT, capture_output=True, check=True,
                                timeout=60).stdout.decode()
        paths = [ROOT / name for name in listed.split("\0") if name]
    except (OSError, subprocess.SubprocessError):
        paths = list((ROOT / "docs").rglob("*"))
    return sorted(p for p in paths if p.is_file())


def test_every_figure_is_under_its_budget():
    over = [f"{p.relative_to(ROOT)}: {p.stat().st_size / 1e3:.0f} kB" for p in docs_files()
            if p.suffix.lower() in FIGURE_SUFFIXES and p.stat().st_size > FIGURE_BUDGET_BYTES]
    assert not over, (f"figures over {FIGURE_BUDGET_BYTES / 1e3:.0f} kB (save them with "
                      "shearbox.output.report.save_png): " + "; ".join(over))


def test_docs_in_all_is_under_its_budget():
    files = docs_files()
    total = sum(p.stat().st_size for p in files)
    largest = sorted(files, key=lambda p: p.stat().st_size, reverse=True)[:5]
    assert total <= DOCS_BUDGET_BYTES, (
        f"docs/ holds {total / 1e6:.1f} MB, over its {DOCS_BUDGET_BYTES / 1e6:.0f} MB; largest: "
        + ", ".join(f"{p.relative_to(ROOT)} ({p.stat().st_size / 1e3:.0f} kB)" for p in largest))
