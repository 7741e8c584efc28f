"""The variance budget of phi_cv: the specimen's share and the window's
(shearbox.studies.pages.variance_budget: the command line and what it writes)."""

import sys

from shearbox.studies.pages.variance_budget import main

if __name__ == "__main__":
    sys.exit(main())
