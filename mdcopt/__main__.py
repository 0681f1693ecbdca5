"""``python -m mdcopt``: the command line."""

import sys

from mdcopt.cli import main

sys.exit(main())
