"""``python -m setnmpc``: hands over to the command in :mod:`solvers.experiments.cli`."""

import sys

from solvers.experiments.cli import main

# Guarded: a campaign's spawned workers import this module again (as ``__mp_main__``)
# and must not start the command a second time.
if __name__ == "__main__":
    sys.exit(main())
