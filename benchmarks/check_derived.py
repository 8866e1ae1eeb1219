"""Recompute the derived filter results and compare them with the committed JSON files.

``python benchmarks/check_derived.py`` reruns, with the scripts that made them,

* ``docs/results/filter-growth.json`` (``filter_growth.decompose``, both variants),
* ``docs/results/long-widths.json`` (``long_widths.measure``),
* the ``after`` entry of ``docs/results/filter-tightness.json``
  (``filter_tightness.measure``; ``before`` was measured on an older checkout),

and exits with 1, naming the first differing entries, when a number differs by more
than ``--rtol`` (default 1e-6 relative, 1e-12 absolute: repeated runs on one machine
agree to 1e-13; a change of the method moves them by far more). About 100 s of CPU.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"


def differences(committed: object, rerun: object, rtol: float, where: str = "") -> list[str]:
    """Paths (``a.b[3]``) at which two JSON values differ beyond ``rtol``."""
    if isinstance(committed, dict) and isinstance(rerun, dict):
        keys = sorted(set(committed) | set(rerun))
        return [d for k in keys for d in (
            differences(committed.get(k), rerun.get(k), rtol, f"{where}.{k}")
            if k in committed and k in rerun else [f"{where}.{k}: only in one"])]
    if isinstance(committed, list) and isinstance(rerun, list):
        if len(committed) != len(rerun):
            return [f"{where}: {len(committed)} entries -> {len(rerun)}"]
        return [d for i, (a, b) in enumerate(zip(committed, rerun, strict=True))
                for d in differences(a, b, rtol, f"{where}[{i}]")]
    numbers = (int, float)
    if (isinstance(committed, numbers) and isinstance(rerun, numbers)
            and not isinstance(committed, bool) and not isinstance(rerun, bool)):
        if math.isclose(committed, rerun, rel_tol=rtol, abs_tol=1e-12):
            return []
    elif committed == rerun:
        return []
    return [f"{where}: {committed!r} -> {rerun!r}"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rtol", type=float, default=1e-6)
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import filter_growth
    import filter_tightness
    import long_widths

    from solvers.experiments import ClosedLoopSettings

    def load(name: str) -> dict:
        return json.loads((RESULTS / name).read_text(encoding="utf-8"))

    tight = load("filter-tightness.json")["after"]
    seeds = range(tight["seeds"][0], tight["seeds"][1] + 1)
    # The configuration the entry was measured at is stored with it (the defaults have
    # moved since: round three made the Kalman gain at set_kappa 2.5 the default).
    rerun_tight = filter_tightness.measure(seeds, ClosedLoopSettings(steps=300,
                                                                     **tight["settings"]))
    checks = {
        "filter-growth.json": (load("filter-growth.json"),
                               {v: filter_growth.decompose(v) for v in ("before", "after")}),
        "long-widths.json": (load("long-widths.json"), json.loads(json.dumps(
            long_widths.measure()))),
        "filter-tightness.json after": ({k: tight[k] for k in rerun_tight}, rerun_tight),
    }
    failed = False
    for name, (committed, rerun) in checks.items():
        diff = differences(committed, json.loads(json.dumps(rerun)), args.rtol)
        print(f"{name}: {'reproduced' if not diff else 'DIFFERS: ' + '; '.join(diff[:5])}")
        failed |= bool(diff)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
