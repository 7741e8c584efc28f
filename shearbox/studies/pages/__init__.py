"""The published pages' figures and tables (docs/results/, docs/distance_law.md), from run
folders, the committed tables or tiny engine runs: library code, so that the tests import
what a page shows and the bench scripts only call it."""

from pathlib import Path


def write_page(folder: Path | None, stem: str, table, text: str) -> None:
    """A page's table and text, ``stem.csv`` and ``stem.md`` in ``folder`` (created);
    nothing where no folder is given (the page is only printed)."""
    if folder is None:
        return
    folder.mkdir(parents=True, exist_ok=True)
    table.to_csv(folder / f"{stem}.csv", index=False, float_format="%.6g")
    (folder / f"{stem}.md").write_text(text)
