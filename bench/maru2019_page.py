"""The figures and tables of docs/results/maru2019.md (shearbox.studies.pages.maru2019: the
command line and what it writes)."""

import sys

from shearbox.studies.pages.maru2019 import main

if __name__ == "__main__":
    sys.exit(main())
