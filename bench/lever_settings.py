"""The levers' settings before they run: their dimensionless numbers and cost
(shearbox.studies.pages.lever_settings: the command line and what it writes)."""

import sys

from shearbox.studies.pages.lever_settings import main

if __name__ == "__main__":
    sys.exit(main())
