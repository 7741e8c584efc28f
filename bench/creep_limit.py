"""Where a full-size loaded specimen stops coming to rest (docs/stability.md, "At full size").

The stability map (bench/stability_map.py, docs/stability.md) was made on 300 discs and
judges the shear stage. At full size a larger step shows a failure the map could not:
under the constant plate load a specimen of a law *with* static friction keeps sinking
(creep), which it must not. This script compacts the 1500-disc specimen of
cases/maru2019_cs.toml (seed 1) under 400 kPa, the worst load, at several time steps per
law, shears it a fixed 0.2 mm only (so that every stage and check runs), and reports the plate's
sinking speed over the last 5 ms of the compaction (shearbox.reduction.diagnostics.compaction_creep),
whether the compaction criterion was met, and the verdict of every check.

    .venv/bin/python bench/creep_limit.py --out runs/creep_limit --specimens-from runs/maru2019_cs

Resumable; ``--report`` only tabulates. Prints Markdown (docs/stability.md quotes it).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from shearbox.model import cost
from shearbox.storage import runfolder
from shearbox.reduction import diagnostics
from shearbox.studies import sweep
from shearbox.output.report import markdown_table
from shearbox.studies.sweep import Variant

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "cases" / "maru2019_cs.toml"
#: sqrt(m_min / kn) of the case: 2 mm discs, 1 cm thick, 2650 kg/m3, kn 1e8 N/m (9.12e-7 s),
#: computed where every dt ratio is (shearbox.model.cost)
UNIT_S = cost.case_contact_time_unit_s(sweep.variant_case(BASE, Variant("base")))
RATIOS = {"spring": [0.44, 0.5, 0.6, 0.7, 0.75, 0.8], "hertz_mindlin": [0.22, 0.3, 0.4]}


def variants() -> list[Variant]:
    out = []
    for law, ratios in RATIOS.items():
        for ratio in ratios:
            out.append(Variant(f"{law}_r{ratio:g}", {
                "study.laws": [law], "study.normal_stresses_pa": ["400 kPa"],
                "shear.distance_m": 0.0002, "shear.stop": "distance", "time.dt_s": float(f"{ratio * UNIT_S:.3g}")},
                f"{law}, dt ratio {ratio:g}, 400 kPa"))
    return out


def table(out_dir: Path) -> pd.DataFrame:
    rows = []
    for v in variants():
        for folder in sorted(runfolder.tests_dir(out_dir / v.name).glob("*")):
            meta = runfolder.read_test(folder).as_dict()
            status = runfolder.read_status(folder)
            if status.state("compact") != runfolder.StageState.done:
                rows.append({"law": meta["law"], "dt (s)": f"{meta['dt_s']:.3g}",
                             "dt ratio": f"{meta['dt_s'] / UNIT_S:.2f}",
                             "compaction": status.state("compact").value,
                             "plate creep (mm/s)": "–", "settled": "–", "stable": "**no**",
                             "failed checks": (status.error_text().splitlines() or [""])[0][:80]})
                continue
            diag = diagnostics.diagnose_folder(folder, write=False)
            failed = [w.split(":")[0] for w in diag["warnings"]]
            rows.append({
                "law": meta["law"], "dt (s)": f"{meta['dt_s']:.3g}",
                "dt ratio": f"{meta['dt_s'] / UNIT_S:.2f}", "compaction": "done",
                "plate creep (mm/s)": f"{diag['compaction_creep_mm_s']:+.3f}",
                "settled": "yes" if diag["compaction_settled"] else "no",
                "stable": "yes" if diag["stable"] else "**no**",
                "failed checks": ", ".join(failed) or "–"})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    args = sweep.variant_script_arguments(__doc__, "runs/creep_limit").parse_args(argv)
    every = variants()
    if not args.report:
        chosen = [v for v in every if not args.only or v.name in args.only]
        sweep.run_sweep(BASE, chosen, args.out, jobs=args.jobs, write_table=False,
                        specimens_from=args.specimens_from)
    result = table(args.out)
    text = markdown_table(result) + "\n"
    (args.out / "creep_limit.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
