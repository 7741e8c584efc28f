"""The cross-engine check of docs/engines.md (shearbox.studies.pages.engines: the command line
and what it writes)."""

import sys

from shearbox.studies.pages.engines import main

if __name__ == "__main__":
    sys.exit(main())
