"""Between two segments of a shear: read the series so far and check the stop rule.

shearbox.study.run_shear calls :func:`check` after every segment (each segment is a LAMMPS
process of its own, templates/shear.lmp.j2). It converts shear.raw to shear.csv, checks the
rule (shearbox.strength.check_stop) and returns what it found: the step, whether the rule
is met, what is still missing. run_shear records that in ``stop_check.json`` and stops the
shear only where the case's shear.stop is ``critical_state``.
"""

from __future__ import annotations

from pathlib import Path

from shearbox import rawfiles


def restart_files(folder: Path) -> list[tuple[int, Path]]:
    """The segment restarts (shear.restart.STEP) of a test folder, by step."""
    found = []
    for path in Path(folder).glob(rawfiles.shear_restart("*")):
        suffix = path.name.rsplit(".", 1)[-1]
        if suffix.isdigit():
            found.append((int(suffix), path))
    return sorted(found)


def check(folder: Path) -> dict:
    """shear.raw -> shear.csv, and the stop rule on it: {step, rule, met, reason}."""
    import pandas as pd

    from shearbox import analysis, runfolder, strength

    record = runfolder.read_test(folder)
    rows, _ = runfolder.raw_to_series(folder / rawfiles.RAW_FILES["shear"], record,
                                      runfolder.sliding_source(folder, record, "shear"))
    runfolder.write_series(rows, runfolder.series_path(folder, "shear"))
    frame = pd.DataFrame(rows, columns=list(runfolder.SERIES_COLUMNS))
    result = strength.check_stop(analysis.shear_curve(frame), analysis.stop_rule_of(record.as_dict()))
    return {"step": int(rows[-1][0]) if rows else 0, "rule": record.shear_stop or "distance",
            "met": result.met, "reason": result.reason()}
