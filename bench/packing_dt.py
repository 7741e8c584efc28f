"""Can the pouring run at a larger time step? Packs one specimen of a case at each given
packing.dt_s (everything else as the case says) and prints whether it settled, the
simulated time and the wall time.

    python bench/packing_dt.py cases/maru2019_cs.toml --seed 2 --dt 2e-7 3e-7 4e-7 -o /tmp/packing_dt

Pouring uses the paper's damping ratio h = 1 (Table 1), and a damped contact under
velocity Verlet is stable only for ω Δt < 2(sqrt(1 + h²) - h) = 0.83 at h = 1
(docs/method.md); this shows what that means for a whole pour."""

from __future__ import annotations

import argparse
import sys
import time
import tomllib
import warnings
from pathlib import Path

from shearbox.run import study
from shearbox.model.case import parse_case


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", type=Path)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--dt", type=float, nargs="+", required=True)
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    base = tomllib.loads(args.case.read_text())
    for dt in args.dt:
        raw = {table: dict(values) if isinstance(values, dict) else values
               for table, values in base.items()}
        raw["study"] = {**raw["study"], "name": f"packing_dt{dt:g}", "seeds": [args.seed],
                        "sizes": raw["study"]["sizes"][:1], "laws": [raw["study"]["laws"][0]],
                        "normal_stresses_pa": raw["study"]["normal_stresses_pa"][:1]}
        raw["packing"] = {**raw.get("packing", {}), "dt_s": dt}
        raw["output"] = {**raw.get("output", {}), "visual_tests": []}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            case = parse_case(raw, str(args.case))
        out = args.output / f"dt{dt:g}"
        study.build(case, out)
        (spec,) = case.specimens()
        start = time.monotonic()
        outcome = study.pack_specimen(case, spec, out)
        first_line = outcome.message.splitlines()[0]
        print(f"packing.dt_s = {dt:g}: {'settled' if outcome.ok else 'FAILED'} in "
              f"{time.monotonic() - start:.0f} s wall: {first_line}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
