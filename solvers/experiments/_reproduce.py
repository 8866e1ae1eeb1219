"""Re-run sampled rows of a results folder from its own records and compare every metric.

``setnmpc reproduce FOLDER [--rows K]``: ``FOLDER`` is a campaign folder
(``campaign.json`` and ``runs.csv``) or a frontier folder (``frontier.json`` and one
campaign folder per point). ``K`` rows are drawn without replacement from all rows
of the folder (a frontier's rows pooled over its points) with a fixed seed (and the
folder's name); each is
simulated again from what its folder recorded — the scenario's factory, every
parameter and every setting of ``campaign.json`` (fields the folder predates read
as their legacy defaults, :mod:`solvers.experiments._schema`), the row's seed and
controller — and every metric but the wall-clock ones (:data:`TIMING_METRICS`) is
compared with the committed row. A factory or controller the folder names goes
through the registry (:mod:`solvers.experiments._registry`): a folder cannot run
code the user did not import.

Integers and flags must be equal; a float ``a`` committed and ``b`` rerun agree
when ``|a − b| ≤ rtol · max(|a|, |b|)`` (default ``rtol = 1e-9``: any change of the
method moves a closed-loop metric by far more, while a different BLAS build moves
it by round-off only as long as no decision of the planner flips).
"""

from __future__ import annotations

import json
import sys
import zlib
from collections.abc import Sequence
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from setnmpc.errors import InvalidInputError

from ._blas import PINNED, VARIABLE, blas_kernel
from ._metrics import METRIC_NAMES, OPTIONAL_METRICS
from ._presets import CampaignScenario, factory_reference, resolve_factory
from ._runs_csv import Row, read_runs
from ._schema import SCHEMA_VERSION, differences, record_schema, upgrade_record
from ._settings import ClosedLoopSettings

#: Metrics that are wall-clock timings: not compared.
TIMING_METRICS = ("mean_plan_seconds",)
#: The metrics compared.
COMPARED_METRICS = tuple(m for m in METRIC_NAMES if m not in TIMING_METRICS)
#: Default relative tolerance of a float metric.
DEFAULT_RTOL = 1e-9


def campaign_folders(folder: str | Path) -> list[Path]:
    """The campaign folders of a results folder: itself, or a frontier's points.

    Raises
    ------
    InvalidInputError
        For a folder with neither ``campaign.json`` nor ``frontier.json``, or a
        frontier point whose folder is missing.
    """
    root = Path(folder)
    if not root.is_dir():
        raise InvalidInputError(f"{root} is not a folder", argument="folder")
    if (root / "campaign.json").is_file():
        return [root]
    if not (root / "frontier.json").is_file():
        raise InvalidInputError(f"{root} has neither campaign.json nor frontier.json",
                                argument="folder")
    record = _read_json(root / "frontier.json")
    points = record.get("points") if isinstance(record, dict) else None
    if not isinstance(points, list) or not points:
        raise InvalidInputError(f"{root / 'frontier.json'}: no points", argument="folder")
    out = []
    for point in points:
        sub = root / str(point.get("folder", "")) if isinstance(point, dict) else root
        if sub == root or not (sub / "campaign.json").is_file():
            raise InvalidInputError(f"{root / 'frontier.json'}: point folder {sub} has no "
                                    "campaign.json", argument="folder")
        out.append(sub)
    return out


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InvalidInputError(f"{path}: unreadable ({exc})", argument="folder") from None


def scenario_of(folder: str | Path) -> CampaignScenario:
    """The campaign scenario a folder's ``campaign.json`` records, as it was run.

    The factory is resolved through the registry first (``"os:system"`` is refused
    before anything runs); fields the record predates take their legacy defaults.

    Raises
    ------
    UnregisteredReferenceError
        For a factory that is not registered by an imported module.
    InvalidInputError
        For a record of an unknown schema, a field it lacks that has no legacy
        default, a field the factory no longer has, or a scenario that does not
        rebuild to the recorded parameters (each named).
    """
    path = Path(folder) / "campaign.json"
    record = _read_json(path)
    if not isinstance(record, dict) or not isinstance(record.get("name"), str):
        raise InvalidInputError(f"{path}: not a campaign record", argument="folder")
    if not 0 <= record_schema(record) <= SCHEMA_VERSION:
        raise InvalidInputError(f"{path}: schema {record.get('schema')!r} is not one this "
                                f"version reads (<= {SCHEMA_VERSION})", argument="folder")
    if "factory" not in record:   # before factories were recorded: the default one
        record = {**record, "factory": factory_reference(CampaignScenario("old").factory)}
    factory = record["factory"]
    ptype = getattr(resolve_factory(factory), "parameter_type", None)
    pfields = ([f.name for f in fields(ptype)] if isinstance(ptype, type) and is_dataclass(ptype)
               else list(record.get("parameters") or {}))
    sfields = [f.name for f in fields(ClosedLoopSettings)]
    upgraded, unknown = upgrade_record(record, {"parameters": pfields, "settings": sfields})
    if unknown:
        raise InvalidInputError(f"{path} does not record {unknown} and they have no legacy "
                                "default (solvers/experiments/_schema.py)", argument="folder")
    gone = [f"{section}.{k}" for section, names in (("parameters", pfields),
                                                   ("settings", sfields))
            for k in upgraded[section] if k not in names]
    if gone:
        raise InvalidInputError(f"{path} records {gone}, which no longer exist",
                                argument="folder")
    try:
        sc = CampaignScenario(record["name"], dict(upgraded["parameters"]),
                              ClosedLoopSettings(**upgraded["settings"]), factory)
        rebuilt = {"schema": SCHEMA_VERSION, **json.loads(json.dumps(sc.to_dict()))}
    except (ValueError, TypeError) as exc:
        raise InvalidInputError(f"{path}: the recorded scenario does not build: {exc}",
                                argument="folder") from None
    if rebuilt != upgraded:
        raise InvalidInputError(f"{path}: the scenario rebuilt from the record differs from it "
                                f"({'; '.join(differences(upgraded, rebuilt))})",
                                argument="folder")
    return sc


def sample_rows(folder: str | Path, rows: int, seed: int = 0) -> list[tuple[Path, Row]]:
    """``rows`` rows of a results folder drawn without replacement (all when fewer).

    The draw is seeded by ``seed`` and the folder's name (CRC-32), so one command
    over many folders checks different points and seeds in each.

    A repeated (seed, controller) row counts once (the first), as in summaries.
    """
    pool: list[tuple[Path, Row]] = []
    for sub in campaign_folders(folder):
        first: dict[tuple[object, object], Row] = {}
        for row in read_runs(sub / "runs.csv"):
            first.setdefault((row["seed"], row["controller"]), row)
        pool.extend((sub, row) for row in first.values())
    if not pool:
        raise InvalidInputError(f"{folder} holds no rows", argument="folder")
    # the folder's name joins the seed: one draw per folder, different across folders
    stream = np.random.default_rng([seed, zlib.crc32(Path(folder).resolve().name.encode())])
    picked = stream.choice(len(pool), size=min(rows, len(pool)), replace=False)
    return [pool[i] for i in sorted(int(i) for i in picked)]


def compare_rows(committed: Row, rerun: Row, rtol: float = DEFAULT_RTOL) -> dict[str, Any]:
    """``{metric: [committed, rerun]}`` for each compared metric that disagrees.

    Integers and flags (and empty cells) must be equal; floats agree within ``rtol``
    relative to the larger magnitude.
    """
    diff = {}
    for name in COMPARED_METRICS:
        # an optional metric (goal_step) may be absent from a row: an empty cell
        a, b = ((committed.get(name), rerun.get(name)) if name in OPTIONAL_METRICS
                else (committed[name], rerun[name]))
        if isinstance(a, float) and isinstance(b, float) and not isinstance(a, bool):
            same = abs(a - b) <= rtol * max(abs(a), abs(b))
        else:
            same = a == b and type(a) is type(b)
        if not same:
            diff[name] = [a, b]
    return diff


def reproduce(folder: str | Path, rows: int = 1, *, seed: int = 0, rtol: float = DEFAULT_RTOL,
              stream: TextIO | None = sys.stderr) -> dict[str, Any]:
    """Re-run ``rows`` sampled rows of a results folder and compare them with its files.

    Parameters
    ----------
    folder : str or Path
        A campaign or frontier folder.
    rows : int
        Rows drawn (:func:`sample_rows`).
    seed : int
        Seed of the draw.
    rtol : float
        Relative tolerance of float metrics (:func:`compare_rows`).
    stream : TextIO or None
        Where a line per row goes (``None``: quiet).

    Returns
    -------
    dict
        ``{"folder", "rows": [{"folder", "seed", "controller", "differences"}],
        "reproduced": bool}``.

    Raises
    ------
    InvalidInputError
        For a bad folder or arguments (nothing is written to the folder either way).
    UnregisteredReferenceError
        When the folder names a factory or controller that is not registered.
    """
    from ._campaign import CampaignTask, _check_count, run_task
    from ._controllers import CONTROLLERS, controller_factory

    _check_count(rows, "rows", 1)
    _check_count(seed, "seed", 0)
    if not isinstance(rtol, (int, float)) or not 0 <= rtol < 1:
        raise InvalidInputError(f"rtol must be a number in [0, 1), got {rtol!r}",
                                argument="rtol")
    for sub in campaign_folders(folder):   # what the folder names, before anything runs
        record = _read_json(sub / "campaign.json")
        if isinstance(record, dict) and "factory" in record:
            resolve_factory(record["factory"])
    picked = sample_rows(folder, int(rows), int(seed))
    scenarios = {sub: scenario_of(sub) for sub in dict.fromkeys(sub for sub, _ in picked)}
    factories = {str(row["controller"]): (None if row["controller"] in CONTROLLERS
                                          else controller_factory(row["controller"]))
                 for _, row in picked}
    report = []
    for sub, row in picked:
        name = str(row["controller"])
        task = CampaignTask(scenarios[sub], int(str(row["seed"])), name,
                            factories[name])
        diff = compare_rows(row, run_task(task), rtol)
        report.append({"folder": str(sub), "seed": row["seed"], "controller": name,
                       "differences": diff})
        if stream is not None:
            verdict = "reproduced" if not diff else f"DIFFERS: {diff}"
            print(f"{sub} seed {row['seed']} {name}: {verdict}", file=stream, flush=True)
    return {"folder": str(folder), "rows": report,
            "reproduced": all(not r["differences"] for r in report)}


def main_reproduce(folders: Sequence[str], rows: int, seed: int, rtol: float,
                   stream: TextIO = sys.stdout) -> int:
    """Reproduce each folder; ``0`` when every sampled row agrees, else ``1``."""
    ok = True
    for folder in folders:
        ok = reproduce(folder, rows, seed=seed, rtol=rtol, stream=stream)["reproduced"] and ok
    kernel = blas_kernel()
    if not ok and kernel is not None and kernel.lower() != PINNED.lower():
        # the folders were made with the pinned kernel; a rerun on another one may
        # take other inputs where two plans' rewards tie to the last bit
        print(f"note: OpenBLAS runs its {kernel} kernel here; the committed folders were made "
              f"with {VARIABLE}={PINNED} (the setnmpc command sets it unless you did)",
              file=stream)
    return 0 if ok else 1
