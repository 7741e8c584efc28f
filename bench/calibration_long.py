"""The long shears that calibrate the critical-state answer (cases/calibration_long.toml)
(shearbox.studies.pages.calibration_long: the command line and what it writes)."""

import sys

from shearbox.studies.pages.calibration_long import main

if __name__ == "__main__":
    sys.exit(main())
