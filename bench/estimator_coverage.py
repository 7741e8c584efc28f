"""The coverage of every interval of a critical-state window's mean (docs/analysis.md)
(shearbox.studies.pages.estimator_coverage: the command line and what it writes)."""

import sys

from shearbox.studies.pages.estimator_coverage import main

if __name__ == "__main__":
    sys.exit(main())
