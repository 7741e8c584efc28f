"""The paper's whole study in one run, against the hour (docs/speed_accuracy.md, "The
hour, measured"): shearbox.studies.pages.hour_run does the work.

    python bench/hour_run.py runs/maru2019_fast -o docs/results/maru2019_fast

Reads the run folder and the study protocol's committed results.csv (maru2019_cs,
maru2019_cs_n2000, maru2019_cs_hertz) and writes ``hour.md`` and ``hour.csv``: per law and
size the tests' core seconds and atom-steps, and φ_cv beside the protocol's on the same
specimens. The wall time is the run's own last line (its console output, ``run.log``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox import paths
from shearbox.storage import runfolder
from shearbox.studies.pages import hour_run, write_page

PROTOCOL = [runfolder.results_path(paths.REPO_DIR / "docs" / "results" / name)
            for name in ("maru2019_cs", "maru2019_cs_n2000", "maru2019_cs_hertz")]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args()
    command = " ".join(["python bench/hour_run.py", str(args.run_dir)]
                       + ([f"-o {args.output}"] if args.output else []))
    table, text = hour_run.page(args.run_dir, PROTOCOL, command)
    print(text)
    write_page(args.output, "hour.csv", table, "hour.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
