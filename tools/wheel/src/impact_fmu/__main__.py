"""`python -m impact_fmu` is the `impact-fmu` command."""

import sys

from impact_fmu.cli import main

sys.exit(main())
