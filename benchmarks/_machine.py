"""What a benchmark result belongs to: the machine, its load and the commit."""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine_record() -> dict:
    """``machine``, ``cpus``, ``load_average`` (1 min) and ``commit`` (short hash, or
    ``None`` outside a git checkout), for the head of a results file."""
    done = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=False)
    return {"machine": platform.platform(), "cpus": os.cpu_count(),
            "load_average": os.getloadavg()[0], "commit": done.stdout.strip() or None}


def rounds_main(doc: str, measure: Callable[[int], dict], results: Path, rounds: int) -> dict:
    """The command of a benchmark timed in rounds: ``--quick`` (5 rounds) or ``rounds``;
    writes ``{machine_record(), rounds, cases: measure(rounds)}`` to ``results``."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"5 rounds instead of {rounds}")
    args = parser.parse_args()
    n = 5 if args.quick else rounds
    record = {**machine_record(), "rounds": n, "cases": measure(n)}
    results.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(record["cases"], indent=1))
    print(f"wrote {results}")
    return record
