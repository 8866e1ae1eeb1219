"""Row-by-row comparison of committed campaign folders with a rerun of the same commands.

Run from the repository root::

    python docs/compare_reruns.py RERUN_ROOT [--out docs/results/rerun-check.json]

``RERUN_ROOT`` holds folders named like those under ``docs/results`` (a frontier's
``CONTROLLER/POINT/runs.csv`` or a campaign's ``runs.csv``). A row is identical when
every column but the campaign stamp and the wall-clock planning time is equal as
text. The result names, per folder, how many rerun rows exist and how many equal
the committed ones (seeds the committed folder does not have are not counted).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Columns that differ between runs of the same code (identity, timings).
IGNORED = ("campaign", "mean_plan_seconds", "mean_plan_seconds [s]")


def _rows(path: Path) -> dict[tuple[str, str], dict[str, str]]:
    with path.open(encoding="utf-8") as handle:
        return {(r["seed"], r["controller"]): {k: v for k, v in r.items() if k not in IGNORED}
                for r in csv.DictReader(handle)}


def compare(rerun_root: Path) -> dict:
    """Per rerun folder: ``{"rows": n, "compared": m, "identical": k}``."""
    out = {}
    for path in sorted(rerun_root.rglob("runs.csv")):
        rel = path.relative_to(rerun_root)
        committed = ROOT / "docs" / "results" / rel
        if not committed.exists():
            continue
        old, new = _rows(committed), _rows(path)
        shared = [k for k in new if k in old]
        out[str(rel.parent)] = {"rows": len(new), "compared": len(shared),
                                "identical": sum(old[k] == new[k] for k in shared)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rerun_root", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    folders = compare(args.rerun_root)
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True, check=False).stdout.strip()
    total = {key: sum(f[key] for f in folders.values()) for key in ("compared", "identical")}
    result = {"commit": commit, "total": total, "folders": folders}
    text = json.dumps(result, indent=2) + "\n"
    if args.out is None:
        print(text)
    else:
        args.out.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
