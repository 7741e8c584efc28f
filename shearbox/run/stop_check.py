"""Between two segments of a shear: the stop rule on the series so far.

shearbox.run.shear_stage reads the series after every segment (each segment is a LAMMPS process
of its own, templates/shear.lmp.j2) and hands it here with the test's record: :func:`check`
checks the rule (shearbox.reduction.strength.check_stop) and returns what it found: the step, whether
the rule is met, what is still missing. The stage records that in ``stop_check.json`` and
stops the shear only where the case's shear.stop is ``critical_state``.
"""

from __future__ import annotations

import pandas as pd

from shearbox.storage import runfolder
from shearbox.reduction import analysis, strength


def check(rows: list[list[float]], meta: dict) -> dict:
    """The stop rule on the tidy series' rows, for the test record ``meta`` (test.json's
    keys): {step, rule, met, reason}."""
    frame = pd.DataFrame(rows, columns=list(runfolder.SERIES_COLUMNS))
    result = strength.check_stop(analysis.shear_curve(frame), analysis.stop_rule_of(meta))
    return {"step": int(rows[-1][0]) if rows else 0, "rule": meta.get("shear_stop") or "distance",
            "met": result.met, "reason": result.reason()}
