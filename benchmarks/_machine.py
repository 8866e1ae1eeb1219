"""What a benchmark result belongs to: the machine, its load and the commit."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine_record() -> dict:
    """``machine``, ``cpus``, ``load_average`` (1 min) and ``commit`` (short hash, or
    ``None`` outside a git checkout), for the head of a results file."""
    done = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=False)
    return {"machine": platform.platform(), "cpus": os.cpu_count(),
            "load_average": os.getloadavg()[0], "commit": done.stdout.strip() or None}
