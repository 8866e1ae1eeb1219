"""``runs.csv``: one row per (seed, controller), streamed as runs finish, read back typed.

The header names each metric with its unit, ``min_distance [m]``; the rows hold
the numbers in the scenario's units (metres, radians, seconds for the shipped
scenarios). A header without units (older campaigns) reads the same.

The last column, ``campaign``, is the campaign's identity: the first 16 hex digits
of the SHA-256 of its ``campaign.json`` record (:func:`campaign_identity`), so a row
copied from another campaign is recognised. Files written before the column
existed read with ``campaign = None`` (and keep being appended to without it).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from setnmpc.errors import InvalidInputError

from ._metrics import METRIC_NAMES, METRIC_UNITS, OPTIONAL_METRICS

#: Columns of ``runs.csv`` (the keys of a row).
RUN_COLUMNS = ("scenario", "seed", "controller", *METRIC_NAMES)
#: The columns of campaigns made before the optional metrics existed (read as empty).
LEGACY_COLUMNS = tuple(c for c in RUN_COLUMNS if c not in OPTIONAL_METRICS)
#: The identity column (last), absent from files of older campaigns.
IDENTITY_COLUMN = "campaign"
#: The header line of ``runs.csv``: the columns with their units, then the identity.
RUN_HEADER = (*(f"{c} [{METRIC_UNITS[c]}]" if c in METRIC_UNITS else c for c in RUN_COLUMNS),
              IDENTITY_COLUMN)


def estimate_was_lost(row: Row) -> bool:
    """Whether the run's estimator reported ``EstimateLost`` (``estimate_lost_step >= 0``)."""
    step = row["estimate_lost_step"]
    return isinstance(step, int) and step >= 0


def campaign_identity(record: object) -> str:
    """The first 16 hex digits of the SHA-256 of ``record`` as canonical JSON."""
    import hashlib
    import json

    text = json.dumps(record, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]

Row = dict[str, object]


def _format(value: object) -> str:
    if value is None:  # a metric the scenario does not have: an empty cell
        return ""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        # a non-finite metric is an empty cell: read back as None and counted apart
        return repr(float(value)) if np.isfinite(value) else ""
    return str(value)


def _parse(value: str) -> object:
    if value in ("True", "False"):
        return value == "True"
    if value == "":
        return None
    try:
        return int(value)
    except ValueError:
        number = float(value)
    return number if np.isfinite(number) else None


@contextmanager
def _appender(path: Path, identity: str | None = None) -> Iterator:
    """``append(row)`` writes one ``runs.csv`` row (with ``identity``) and flushes it.

    A last line cut short by an interruption is removed first (its simulation is
    missing from the rows, so the campaign runs it again). A file of an older
    campaign, without the identity column, is continued in its own format.
    """
    legacy = False
    columns: tuple[str, ...] = RUN_COLUMNS
    if path.exists():
        text = path.read_text(encoding="utf-8")
        if text and not text.endswith("\n"):
            text = text[:text.rfind("\n") + 1]
            path.write_text(text, encoding="utf-8")
        first = text.split("\n", 1)[0]
        legacy = bool(first) and not first.rstrip("\r").endswith("," + IDENTITY_COLUMN)
        if first and f",{OPTIONAL_METRICS[0]}," not in f",{first},":
            columns = LEGACY_COLUMNS  # continued in its own columns
    new = not path.exists() or path.stat().st_size == 0
    with path.open("a", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        if new:
            writer.writerow(RUN_HEADER)
            handle.flush()

        def append(row: Row) -> None:
            cells = [_format(row[c]) for c in columns]
            writer.writerow(cells if legacy else [*cells, identity or ""])
            handle.flush()

        yield append


def read_runs(path: str | Path) -> list[Row]:
    """The rows of a ``runs.csv``, typed (bools, ints, floats; seed an int).

    A last line cut short by an interruption is left out (the file is not
    changed; the campaign's appender removes it before it appends).

    Parameters
    ----------
    path : str or Path
        The ``runs.csv`` of a campaign folder.

    Returns
    -------
    list of dict
        One dict per complete row, keyed by column name without units; empty for
        an empty file.

    Raises
    ------
    ValueError
        When ``path`` is not a file, the header is not ``RUN_HEADER`` (units
        optional) or a complete row does not parse.
    """
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"{path}: no such runs file"
                                f"{' (it is a directory)' if path.is_dir() else ''}",
                                argument="path")
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return []
    names = tuple(h.split(" [", 1)[0] for h in header)
    columns = names[:-1] if names and names[-1] == IDENTITY_COLUMN else names
    if columns not in (RUN_COLUMNS, LEGACY_COLUMNS):
        raise InvalidInputError(f"{path}: columns {header} are not {list(RUN_HEADER)}; "
                                "use another directory")
    rows = []
    for number, values in enumerate(reader, start=2):
        if len(values) != len(names):
            raise InvalidInputError(f"{path}, line {number}: {len(values)} fields, "
                                    f"expected {len(names)}")
        try:
            row: Row = {c: (v if c in ("scenario", "controller") else _parse(v))
                        for c, v in zip(columns, values, strict=False)}
            for c in OPTIONAL_METRICS:
                row.setdefault(c, None)
        except ValueError as exc:
            raise InvalidInputError(f"{path}, line {number}: {exc}") from None
        row[IDENTITY_COLUMN] = values[-1] or None if len(names) > len(columns) else None
        rows.append(row)
    return rows
