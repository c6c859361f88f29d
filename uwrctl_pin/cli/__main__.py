"""``python -m uwrctl_pin.cli``: the command line."""

import sys

from . import main

sys.exit(main())
