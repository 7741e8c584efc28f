"""Between two segments of a shear (templates/shear.lmp.j2): read the series so far,
check the stop rule and tell LAMMPS whether to stop.

Run by LAMMPS's ``shell`` command as ``python -m shearbox.stop_check TEST_FOLDER``. It
converts shear.raw to shear.csv, checks the rule (shearbox.strength.check_stop), writes
``stop_check.json`` (the step, whether the rule is met, what is still missing) and
``stop.lmp`` (``variable stop_met equal 0|1``; 1 only where the case's shear.stop is
``critical_state``), and removes the restart files of earlier segments. It never fails the
run: an error is written to stop_check.json and the shear goes on.
"""

from __future__ import annotations

import sys
import traceback
from pathlib import Path

STOP_FILE = "stop.lmp"


def write_stop(folder: Path, met: bool) -> None:
    """stop.lmp, the one line the shear deck includes after each segment
    (templates/stop.lmp.j2)."""
    from shearbox import templating

    text = templating.environment().get_template("stop.lmp.j2").render(met=1 if met else 0)
    (folder / STOP_FILE).write_text(text)


def restart_files(folder: Path) -> list[tuple[int, Path]]:
    """The segment restarts (shear.restart.STEP) of a test folder, by step."""
    found = []
    for path in folder.glob("shear.restart.*"):
        suffix = path.name.rsplit(".", 1)[-1]
        if suffix.isdigit():
            found.append((int(suffix), path))
    return sorted(found)


def check(folder: Path) -> dict:
    from shearbox import analysis, runfolder, strength

    record = runfolder.read_test(folder)
    rows, _ = runfolder.raw_to_series(folder / "shear.raw", record,
                                      runfolder.sliding_source(folder, record, "shear"))
    runfolder.write_series(rows, folder / "shear.csv")
    import pandas as pd
    frame = pd.DataFrame(rows, columns=list(runfolder.SERIES_COLUMNS))
    result = strength.check_stop(analysis.shear_curve(frame), analysis.stop_rule_of(record.as_dict()))
    return {"step": int(rows[-1][0]) if rows else 0, "rule": record.shear_stop or "distance",
            "met": result.met, "reason": result.reason()}


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0] if args else ".")
    try:
        found = check(folder)
    except Exception as error:   # never stop the run for a failed check: record it
        found = {"step": None, "rule": None, "met": False,
                 "reason": f"stop check failed: {error}",
                 "traceback": traceback.format_exc()}
    stop = bool(found["met"]) and found.get("rule") == "critical_state"
    from shearbox import runfolder
    runfolder.write_stop_check(folder, found)
    write_stop(folder, stop)
    for _, path in restart_files(folder)[:-1]:
        path.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
