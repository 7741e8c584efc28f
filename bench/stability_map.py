"""The stability map (docs/stability.md): where each contact law fails as the time step grows
(shearbox.studies.pages.stability_map: the command line and what it writes)."""

import sys

from shearbox.studies.pages.stability_map import main

if __name__ == "__main__":
    sys.exit(main())
