"""The stop rule replayed on synthetic shears (shearbox.studies.pages.stop_rule_simulation: the
command line and what it prints)."""

import os

# one thread, set before numpy loads: the BLAS dot products of short windows run slower on a
# loaded machine
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

from shearbox.studies.pages.stop_rule_simulation import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
