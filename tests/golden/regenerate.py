"""Rewrite the golden files from the code as it stands, saying why.

    .venv/bin/python tests/golden/regenerate.py --why "what changed on purpose"
    .venv/bin/python tests/golden/regenerate.py --why "..." --decks-only   # no real run

Appends the date, what changed and the reason to tests/golden/CHANGES.md."""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pins  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--why", required=True, help="why the pinned content changes")
    parser.add_argument("--decks-only", action="store_true", help="keep the golden series")
    args = parser.parse_args()
    pins.GOLDEN.mkdir(parents=True, exist_ok=True)
    changed = []
    with tempfile.TemporaryDirectory() as tmp:
        for case_file in pins.CASES:
            new = pins.case_pins(case_file, Path(tmp) / case_file.stem)
            target = pins.golden_file(case_file)
            old = json.loads(target.read_text()) if target.exists() else None
            if new != old:
                changed.append(case_file.name)
                target.write_text(json.dumps(new, indent=1, sort_keys=True) + "\n")
        if not args.decks_only:
            series = pins.run_series(Path(tmp) / "series")
            if not pins.SERIES_FILE.exists() or pins.SERIES_FILE.read_text() != series:
                changed.append("quick series")
                pins.SERIES_FILE.write_text(series)
    stamp = datetime.date.today().isoformat()
    with open(pins.GOLDEN.parent / "CHANGES.md", "a") as fh:
        fh.write(f"- {stamp}: {', '.join(changed) or 'nothing changed'} — {args.why}\n")
    print(f"golden files changed: {', '.join(changed) or 'none'}")


if __name__ == "__main__":
    main()
