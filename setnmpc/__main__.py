"""``python -m setnmpc``: hands over to the command in :mod:`solvers.experiments.cli`."""

import sys

from solvers.experiments.cli import main

sys.exit(main())
