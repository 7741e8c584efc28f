"""The stability map along the stiffness and damping axes (docs/stability.md):
shearbox.studies.pages.stability_axes, its command line and what it writes."""

import sys

from shearbox.studies.pages.stability_axes import main

if __name__ == "__main__":
    sys.exit(main())
