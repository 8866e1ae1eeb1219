"""Numbers of the documentation pages, read back from their text and re-derived from the
raw result files with numpy and csv here, not with the renderers' functions.

A page's generated block ``<!-- table NAME --> … <!-- end NAME -->`` (or
``<!-- NAME:start --> … <!-- NAME:end -->``) is parsed as a markdown table; a cell such
as ``5 [3, 9]`` or ``11.74 [11.60, 11.89]`` is a value with its interval. A derived
number matches a printed one when they differ by at most half a unit of the printed
last digit (whatever the renderer's rounding mode).
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

#: the two-sided 95 % normal quantile of the Wilson score intervals
Z95 = 1.959963984540054
NUMBER = re.compile(r"[-+−]?\d+(?:,\d{3})*(?:\.\d+)?")


def block(page: str, name: str) -> str:
    """The text of the generated block ``name`` of ``page``."""
    for start, end in ((f"<!-- table {name} -->\n", f"\n<!-- end {name} -->"),
                       (f"<!-- {name}:start -->\n", f"\n<!-- {name}:end -->")):
        if start in page:
            return page.split(start, 1)[1].split(end, 1)[0]
    raise KeyError(f"no block {name!r} on the page")


def table(text: str) -> list[dict[str, str]]:
    """The rows of the first markdown table in ``text``, as header -> cell (stripped)."""
    lines = [line.strip() for line in text.splitlines() if line.strip().startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    return [dict(zip(header, (c.strip() for c in line.strip("|").split("|")), strict=True))
            for line in lines[2:]]


def tables(text: str) -> list[list[dict[str, str]]]:
    """Every markdown table in ``text`` (tables are separated by other lines)."""
    chunks, current = [], []
    for line in [*text.splitlines(), ""]:
        if line.strip().startswith("|"):
            current.append(line)
        elif current:
            chunks.append(table("\n".join(current)))
            current = []
    return chunks


def numbers(cell: str) -> list[float]:
    """Every number in a cell, in order (``−`` and thousands separators understood)."""
    return [float(m.replace("−", "-").replace(",", "")) for m in NUMBER.findall(cell)]


def decimals(cell: str) -> list[int]:
    """Decimal places of each number of ``cell``."""
    return [len(m.split(".")[1]) if "." in m else 0 for m in NUMBER.findall(cell)]


def same(cell: str, *derived: float) -> bool:
    """Whether the numbers printed in ``cell`` are ``derived``, each at its printed
    precision (half a unit of its last digit)."""
    printed = numbers(cell)
    if len(printed) != len(derived):
        return False
    return all(abs(p - d) <= 0.5 * 10.0 ** -k + 1e-9
               for p, d, k in zip(printed, derived, decimals(cell), strict=True))


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def runs(path: Path) -> list[dict[str, str]]:
    """The rows of a ``runs.csv``, units dropped from the header (``min_distance [m]``
    -> ``min_distance``)."""
    with path.open(newline="", encoding="utf-8") as handle:
        return [{k.split(" [")[0]: v for k, v in row.items()} for row in csv.DictReader(handle)]


def column(rows: list[dict[str, str]], name: str) -> np.ndarray:
    """One column as floats (``True``/``False`` as 1/0)."""
    return np.array([1.0 if r[name] == "True" else 0.0 if r[name] == "False"
                     else float(r[name]) for r in rows])


def counted(rows: list[dict[str, str]]) -> dict[str, object]:
    """What the pages print of a set of runs, from the rows alone."""
    n = len(rows)
    out: dict[str, object] = {"runs": n}
    for name, flag in (("below_s", "violation"), ("deep_violation", "deep_violation"),
                       ("crash", "crash")):
        k = int(column(rows, flag).sum())
        out[name] = (k, 100 * k / n, *(100 * v for v in wilson(k, n)))
    out["estimates_lost"] = int(np.sum(column(rows, "estimate_lost_step") >= 0))
    for name, col in (("mean_distance", "mean_distance"), ("mean_min_distance", "min_distance"),
                      ("containment", "containment_rate")):
        values = column(rows, col)
        out[name] = (float(values.mean()), float(values.std(ddof=1) / np.sqrt(n)))
    out["min_distance"] = float(column(rows, "min_distance").min())
    return out


def mean_interval_ok(cell: str, mean: float, se: float, scale: float = 100.0) -> bool:
    """``v [lo, hi]`` of a mean with a bootstrap 95 % interval: ``v`` is ``mean`` at the
    printed precision, and each end lies within 15 % of the normal interval's half-width
    (plus the rounding) of ``mean ± 1.96·se`` — a bootstrap cannot be re-drawn here."""
    v, lo, hi = numbers(cell)
    half = 0.5 * 10.0 ** -decimals(cell)[0] + 1e-9
    width = Z95 * se * scale
    return (abs(v - scale * mean) <= half
            and abs(lo - (scale * mean - width)) <= 0.15 * width + half
            and abs(hi - (scale * mean + width)) <= 0.15 * width + half)
