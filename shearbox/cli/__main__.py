"""`python -m shearbox.cli ...`, the same as the `shearbox` command."""

import sys

from shearbox.cli import main

sys.exit(main())
