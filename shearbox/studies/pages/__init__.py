"""The published pages' figures and tables (docs/results/, docs/distance_law.md), from run
folders, the committed tables or tiny engine runs: library code, so that the tests import
what a page shows and the bench scripts only call it."""

from pathlib import Path


def write_page(folder: Path | None, table_name: str, table, text_name: str, text: str) -> None:
    """A page's table (CSV) and text (Markdown) as ``table_name`` and ``text_name`` in
    ``folder`` (created); nothing where no folder is given (the page is only printed)."""
    if folder is None:
        return
    folder.mkdir(parents=True, exist_ok=True)
    table.to_csv(folder / table_name, index=False, float_format="%.6g")
    (folder / text_name).write_text(text)
