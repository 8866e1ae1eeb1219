"""Test-session defaults: the planner kernel runs interpreted unless a test asks.

Compiling a kernel takes a C compiler run per problem structure; the tests of the
compiled path request it explicitly (``kernel="compiled"``), everything else uses
the interpreted kernel, which evaluates the same CasADi graph.
"""

import os

os.environ.setdefault("SETNMPC_COMPILE", "0")
