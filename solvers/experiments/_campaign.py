"""Monte Carlo campaigns: many closed-loop runs over seeds, on any executor, resumable.

Run ``i`` of a campaign with seed ``S`` uses seed ``S + i``; every controller of a
run sees the same disturbances (see :func:`solvers.experiments.simulate`). One
task is one (seed, controller) simulation, submitted to a
:class:`concurrent.futures.Executor`: a local process pool by default, or a Dask
``distributed`` cluster given its scheduler address. Results stream to
``DIR/runs.csv`` row by row as tasks finish, so an interrupted campaign keeps what
it finished; running it again in the same directory runs only the missing
(seed, controller) pairs. ``DIR/summary.json`` is computed from the rows of
``runs.csv`` alone, so a pool, a cluster and a resumed campaign report the same
numbers.

Files in ``DIR``:

* ``campaign.json`` — the full scenario (parameters and settings); a later campaign
  in the same directory must use the same scenario;
* ``runs.csv`` — :data:`RUN_COLUMNS` (headers with units), one row per run and
  controller;
* ``summary.json`` — ``{"scenario", "runs", "seed", "controllers": {name: M}}``,
  ``M`` from :func:`summarize`.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Generator, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import ExitStack, closing, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from setnmpc.errors import InvalidInputError, InvalidTypeError
from setnmpc.validation import as_bool

from . import _closed_loop
from ._closed_loop import simulate
from ._controllers import CONTROLLERS, controller_factory, controller_names, make_controller
from ._files import campaign_lock, write_atomic
from ._main_guard import broken_pool_error, check_main_guard
from ._metrics import METRIC_NAMES, OPTIONAL_METRICS
from ._presets import (
    CampaignScenario,
    factory_reference,
    given_scenario,
    load_scenario,
    resolve_factory,
)
from ._progress import Progress
from ._protocols import Scenario
from ._result import CampaignResult
from ._runs_csv import (
    IDENTITY_COLUMN,
    Row,
    _appender,
    campaign_identity,
    estimate_was_lost,
    read_runs,
)
from ._schema import (
    SCHEMA_VERSION,
    differences,
    record_fields,
    record_schema,
    upgrade_record,
)
from ._settings import ClosedLoopSettings

#: Summary entries that are wall-clock timings (differ between machines and executors).
TIMING_KEYS = ("mean_plan_seconds",)

@dataclass(frozen=True)
class CampaignTask:
    """One simulation of a campaign: a controller on a scenario with one seed."""

    scenario: CampaignScenario
    seed: int
    controller: str
    """The controller's name (its ``runs.csv`` rows)."""
    factory: object = None
    """Its factory, when the name is not a built-in one (workers need not know the name)."""
    scenario_factory: object = None
    """The scenario's factory resolved in the parent (pickled by reference: a worker
    imports the module the user imported, never one a file named)."""


def run_task(task: CampaignTask) -> Row:
    """Simulate ``task`` and return its ``runs.csv`` row (runs in a worker)."""
    spec = task.controller if task.factory is None else task.factory
    sc = task.scenario
    built = (sc.build() if task.scenario_factory is None
             else task.scenario_factory(**sc.parameters))  # type: ignore[operator]
    log = simulate(built, spec, task.seed, sc.settings)
    metrics = log.metrics()
    return {"scenario": task.scenario.name, "seed": task.seed, "controller": task.controller,
            **{name: metrics[name] for name in METRIC_NAMES}}


#: Steps of the dry run before a campaign writes anything (enough for a first update).
DRY_RUN_STEPS = 10


def _dry_run(sc: CampaignScenario, controllers: Sequence[str],
             factories: Mapping[str, object], seed: int) -> None:
    """A few steps of every controller before any file is written.

    Values that can only fail inside a run (an empty input set, a distance method
    that does not accept the walls, a NaN landmark) then fail here, naming the
    controller, instead of after ``campaign.json`` exists.
    """
    one_step = sc.with_steps(min(sc.settings.steps, DRY_RUN_STEPS))
    for name in controllers:
        spec = name if factories[name] is None else factories[name]
        try:
            # the closed loop itself, not this module's (patchable) ``simulate``
            metrics = _closed_loop.simulate(one_step.build(), spec, seed,
                                            one_step.settings).metrics()
        except Exception as exc:  # any failure: report it before anything is written
            raise InvalidInputError(f"controller {name!r} cannot run scenario {sc.name!r}: "
                                    f"{type(exc).__name__}: {exc}", argument='controller') from exc
        bad = [k for k in METRIC_NAMES
               if isinstance(metrics[k], float) and not np.isfinite(metrics[k])]  # type: ignore[arg-type]
        if bad:
            raise InvalidInputError(f"controller {name!r} on scenario {sc.name!r}: a first step "
                                    f"gives non-finite {bad}", argument='controller')


@contextmanager
def campaign_executor(workers: int | None = None, scheduler: str | None = None
                      ) -> Iterator[Executor]:
    """An executor for campaign tasks: a local process pool, or a Dask cluster.

    Parameters
    ----------
    workers : int, optional
        Processes of the local pool (default: the number of CPUs).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); Dask's
        ``distributed`` is imported only then (``pip install 'setnmpc[dask]'``).

    Raises
    ------
    ValueError
        For both arguments, or a bad ``workers``.
    ImportError
        For ``scheduler`` without Dask installed.
    OSError
        When the scheduler cannot be reached.
    CampaignError
        For a local pool started from the top level of a script, outside
        ``if __name__ == "__main__":`` (see Notes).

    Notes
    -----
    The local pool starts its workers with ``spawn``: each one imports the script
    that started the campaign again. A script must therefore call this under
    ``if __name__ == "__main__":``; without the guard the call is refused with a
    :class:`~setnmpc.errors.CampaignError` before the pool starts (or, if a worker
    repeats it anyway, when the pool breaks).
    """
    if workers is not None and scheduler is not None:
        raise InvalidInputError("give workers (a local pool) or scheduler (Dask), not both")
    if scheduler is not None:
        try:
            from distributed import Client
        except ImportError as exc:
            raise ImportError("a Dask scheduler needs the optional dependency: "
                              "pip install 'setnmpc[dask]' (from PyPI) or "
                              "pip install \".[dask]\" (in a clone)") from exc
        try:
            client = Client(scheduler)
        except OSError as exc:
            raise OSError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
        with client:
            # pure=False: never reuse a cached result of an equal task from earlier.
            yield client.get_executor(pure=False)
        return
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InvalidInputError(f"workers must be an integer >= 1, got {workers!r}",
                                argument='workers')
    check_main_guard("campaign_executor")
    # "spawn": forking a parent that may hold threads (Dask, BLAS) can deadlock.
    with ProcessPoolExecutor(max_workers=workers, initializer=die_with_parent,
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        yield pool


def die_with_parent() -> None:
    """Pool initializer: on Linux, the kernel sends SIGTERM when the parent dies.

    Without it a SIGKILLed campaign leaves its workers running (they wait on the
    call queue for ever). ``prctl(PR_SET_PDEATHSIG)``; a no-op on other systems.
    """
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    libc = ctypes.CDLL(None, use_errno=True)
    pr_set_pdeathsig = 1
    libc.prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() == 1:           # the parent died before the call
        os._exit(1)


def run_campaign(scenario: CampaignScenario | str | Path | Callable[..., Any], runs: int,
                 seed: int = 0, out_dir: str | Path = "out/campaign", *,
                 controllers: Sequence[object] | None = None, workers: int | None = None,
                 scheduler: str | None = None, executor: Executor | None = None,
                 progress: bool = True, stream: TextIO | None = None) -> CampaignResult:
    """Run (or resume) a Monte Carlo campaign and write its files to ``out_dir``.

    Parameters
    ----------
    scenario : CampaignScenario, Scenario, str, Path or callable
        The scenario; a Scenario object (pickled to the workers) or a factory
        ``(**parameters) -> Scenario`` (its module importable by the workers), both
        run with default settings; or a registered name, ``"module:function"`` or
        TOML file for :func:`load_scenario`.
    runs : int
        Number of runs; run ``i`` uses seed ``seed + i``.
    seed : int
        First seed (``>= 0``).
    out_dir : str or Path
        Campaign directory (created); finished rows found there are reused.
    controllers : sequence of str or callable, optional
        Controllers per run: registered names or factories ``(scenario, settings) ->
        Controller`` (importable by the workers); default the scenario's ``controllers``.
    workers : int, optional
        Local process pool size (default: the number of CPUs, at most one per task).
    scheduler : str, optional
        A Dask scheduler address instead of the local pool.
    executor : Executor, optional
        Any executor instead (not shut down here); tasks are ``run_task`` calls.
    progress : bool
        Show a progress line on ``stream``.
    stream : TextIO, optional
        Where the progress line goes (default ``sys.stderr``).

    Returns
    -------
    CampaignResult

    Raises
    ------
    ValueError
        For bad arguments, an unknown controller or scenario name (the message lists
        the known ones), a scenario whose dimensions disagree
        (:class:`DimensionMismatch`), or when ``out_dir`` holds a campaign of another
        scenario (nothing is written then).
    RuntimeError
        When a simulation fails; the rows finished until then are kept.
    CampaignError
        (a ``RuntimeError``) For a campaign on the local pool started from the top
        level of a script, outside ``if __name__ == "__main__":`` (before anything
        runs or is written), or when a worker of the pool dies (see Notes).

    Notes
    -----
    The local pool starts its workers with ``spawn``: each one imports the script
    that started the campaign again. A script must therefore call ``run_campaign`` under
    ``if __name__ == "__main__":``; without the guard the call is refused with a
    :class:`~setnmpc.errors.CampaignError` before the pool starts (or, if a worker
    repeats it anyway, when the pool breaks).

    Examples
    --------
    A script that runs a campaign (``python my_campaign.py``)::

        from solvers.experiments import run_campaign

        if __name__ == "__main__":
            run_campaign("paper", 100, seed=0, out_dir="out/campaign", workers=4)
    """
    if isinstance(scenario, CampaignScenario):
        sc = scenario
    elif isinstance(scenario, Scenario) and not isinstance(scenario, type):
        sc = CampaignScenario(str(scenario.name), {}, ClosedLoopSettings(),
                              given_scenario(scenario))
    elif callable(scenario):
        sc = CampaignScenario(getattr(scenario, "__name__", "custom"), {},
                              ClosedLoopSettings(), scenario)
    else:
        sc = load_scenario(scenario)
    _check_count(runs, "runs", 1)
    _check_count(seed, "seed", 0)
    runs, seed = int(runs), int(seed)
    if not isinstance(out_dir, (str, os.PathLike)):
        raise InvalidTypeError(f"out_dir must be a folder path, got {type(out_dir).__name__}",
                               argument="out_dir")
    progress = as_bool(progress, "progress")
    built = sc.check()
    specs = tuple(built.controllers if controllers is None else controllers)
    names = tuple(_controller_name(c, built, sc.settings) for c in specs)
    if not names or len(set(names)) != len(names):
        raise InvalidInputError(f"controllers must be distinct, got {list(names)}",
                                argument='controllers')
    factories = {n: (None if isinstance(c, str) and c in CONTROLLERS else controller_factory(c))
                 for n, c in zip(names, specs, strict=True)}
    controllers = names
    if executor is not None and (workers is not None or scheduler is not None):
        raise InvalidInputError("give executor, workers or scheduler, not several")
    if workers is not None and scheduler is not None:
        raise InvalidInputError("give workers (a local pool) or scheduler (Dask), not both")
    if workers is not None:
        _check_count(workers, "workers", 1)
    out = Path(out_dir)
    record = {"schema": SCHEMA_VERSION, **json.loads(json.dumps(sc.to_dict()))}
    csv_path = out / "runs.csv"
    stored = _check_directory(out, record)
    rows = read_runs(csv_path) if csv_path.exists() else []
    # A folder of an older schema keeps its campaign.json and the identity its rows carry.
    identity = campaign_identity(record if stored is None else stored)
    _check_rows(rows, csv_path, sc.name, {identity, campaign_identity(record)})
    seeds = range(seed, seed + runs)
    done = {(r["seed"], r["controller"]) for r in rows}
    scenario_factory = resolve_factory(sc.factory)
    todo = [CampaignTask(sc, s, c, factories[c], scenario_factory) for s in seeds
            for c in controllers if (s, c) not in done]
    if todo and executor is None and scheduler is None:
        check_main_guard("run_campaign")  # before the dry run: its workers would repeat it
    if todo:
        _dry_run(sc, controllers, factories, seed)
    with ExitStack() as stack:
        # Connect before writing anything: an unreachable scheduler leaves no files.
        ex = stack.enter_context(_executor(executor, workers, scheduler, len(todo))) \
            if todo else None
        out.mkdir(parents=True, exist_ok=True)
        stack.enter_context(campaign_lock(out))
        if stored is None:
            write_atomic(out / "campaign.json", json.dumps(record, indent=2) + "\n")
        bar = Progress(runs * len(controllers), runs * len(controllers) - len(todo),
                       label=f"{sc.name}: simulations", stream=stream, enabled=progress)
        stack.callback(bar.close)
        t0 = time.perf_counter()
        if ex is not None:
            append = stack.enter_context(_appender(csv_path, identity))
            # closing: cancel unstarted tasks before the executor waits for its work.
            for row in stack.enter_context(closing(_as_finished(ex, todo))):
                append(row)
                bar.advance()
    seconds = time.perf_counter() - t0
    summary = summarize(read_runs(csv_path), sc.name, runs, seed, controllers)
    write_atomic(out / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    return CampaignResult(out, summary, len(todo),
                          runs * len(controllers) - len(todo), seconds)


def _controller_name(spec: object, scenario: Any, settings: ClosedLoopSettings) -> str:
    """The name of a registered controller, or of the one a factory builds."""
    if isinstance(spec, str):
        controller_factory(spec)  # an unknown name lists the known ones
        return spec
    return str(make_controller(spec, scenario, settings).name)


def _check_count(value: object, name: str, least: int) -> None:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < least:
        raise InvalidInputError(f"{name} must be an integer >= {least}, got {value!r}",
                                argument=name)


def _check_rows(rows: Sequence[Row], path: Path, name: str, identities: set[str]) -> None:
    """Refuse rows of another campaign: another identity, or another scenario's name.

    ``identities``: that of the stored ``campaign.json`` and that of today's record
    (equal unless the folder is of an older schema).

    Nothing is written before this check, so a refused folder stays as it was.
    """
    for number, row in enumerate(rows, start=2):
        theirs = row.get(IDENTITY_COLUMN)
        if theirs is not None and theirs not in identities:
            raise InvalidInputError(f"{path}, line {number}: the row belongs to another campaign "
                                    f"(identity {theirs}, this campaign's "
                                    f"{' or '.join(sorted(identities))}); "
                                    "use another directory")
        if row["scenario"] != name:
            raise InvalidInputError(f"{path}, line {number}: a row of scenario {row['scenario']!r} "
                                    f"in a campaign of {name!r}; use another directory")


def _check_directory(out: Path, record: dict[str, object]) -> dict[str, object] | None:
    """Refuse a directory whose campaign was run with another scenario.

    A ``campaign.json`` of an older schema is upgraded first
    (:func:`~solvers.experiments._schema.upgrade_record`): a field it does not record
    reads as its legacy default, so a folder written before the field existed
    resumes when that default is today's value, and is refused naming the field
    when it is not.

    Returns
    -------
    dict or None
        The record as stored (its identity stamps the folder's rows), or ``None``
        when there is no ``campaign.json`` yet.
    """
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"out_dir {str(out)!r} exists and is not a directory",
                                argument='out_dir')
    path = out / "campaign.json"
    if not path.exists():
        if (out / "runs.csv").exists():
            raise InvalidInputError(f"{out} has runs.csv but no campaign.json; "
                                    "use another directory", argument="out_dir")
        return None
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"{path}: unreadable ({exc}); use another directory",
                                argument="out_dir") from None
    if not isinstance(stored, dict):
        raise InvalidInputError(f"{path}: not a campaign record; use another directory",
                                argument="out_dir")
    if record_schema(stored) > SCHEMA_VERSION or record_schema(stored) < 0:
        raise InvalidInputError(f"{path}: schema {stored.get('schema')!r} is not one this "
                                f"version reads (<= {SCHEMA_VERSION})", argument="out_dir")
    old = stored
    if "factory" not in old:
        # Campaigns written before scenarios had factories were all of the default one.
        old = {**old, "factory": factory_reference(CampaignScenario("old").factory)}
    old, unknown = upgrade_record(old, record_fields(record))
    if old != record:
        diff = differences(old, record)
        diff += [f"{f}: not recorded, no legacy default" for f in unknown
                 if not any(d.startswith(f + ":") for d in diff)]
        raise InvalidInputError(f"{out} holds a campaign of another scenario ({'; '.join(diff)}); "
                                "use another directory or the same scenario to resume it",
                                argument="out_dir")
    return stored


@contextmanager
def _executor(executor: Executor | None, workers: int | None, scheduler: str | None,
              tasks: int) -> Iterator[Executor]:
    if executor is not None:
        yield executor
        return
    if scheduler is None:
        workers = min((os.cpu_count() or 1) if workers is None else workers, tasks)
    with campaign_executor(workers, scheduler) as ex:
        yield ex


def _as_finished(executor: Executor, tasks: Iterable[CampaignTask]) -> Generator[Row, None, None]:
    """Rows in the order their simulations finish; on failure, cancel what is left."""
    pending: dict[Future, CampaignTask] = {executor.submit(run_task, t): t for t in tasks}
    tasks_of = dict(pending)
    order = {future: i for i, future in enumerate(pending)}  # report the first-submitted failure
    try:
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            # Keep every run that finished before reporting a failure among them.
            failed = sorted((f for f in finished if f.exception() is not None),
                            key=order.__getitem__)
            for future in finished:
                task = pending.pop(future)
                if future not in failed:
                    yield future.result()
            if failed:
                task = tasks_of[failed[0]]
                error = failed[0].exception()
                if isinstance(error, BrokenProcessPool):
                    raise broken_pool_error("run_campaign", error) from error
                raise RuntimeError(f"simulation of seed {task.seed}, controller "
                                   f"{task.controller!r} failed: {failed[0].exception()!r}"
                                   ) from failed[0].exception()
    finally:
        for future in pending:
            future.cancel()


def summarize(rows: Iterable[Row], scenario: str, runs: int, seed: int,
              controllers: Sequence[str] | None = None) -> dict[str, object]:
    """The campaign summary from the ``runs.csv`` rows of seeds ``seed`` to ``seed + runs − 1``.

    Per controller ``M``: ``runs``; ``crashes``, ``runs_with_violation``,
    ``deep_violation_runs``, ``estimates_lost`` (runs with any); ``violation_steps``,
    ``deep_violation_steps`` (summed over runs); ``min_distance`` (over all runs);
    ``mean_distance``, ``mean_min_distance``, ``containment_rate``,
    ``input_variation``, ``heading_variation``, ``mean_plan_seconds`` (means of
    the per-run values); ``crash_seeds`` and ``deep_violation_seeds`` (to rerun
    with ``setnmpc run --seed``); ``non_finite_values`` (metric cells that are empty
    or not finite, left out of the means; the optional ``goal_step`` not counted);
    for a scenario with a goal, ``goal_reached_runs`` and ``mean_goal_step`` (over
    the runs that reached it). Rows are sorted by seed first, so the numbers do
    not depend on the order runs finished in; a repeated (seed, controller) row
    counts once (the first). Means of no runs are ``None``. ``controllers``
    defaults to those in the rows (registered ones in registry order, then the rest
    in order of appearance).

    Parameters
    ----------
    rows : iterable of dict
        ``runs.csv`` rows (:func:`read_runs`); rows of other seeds are ignored.
    scenario : str
        The scenario's name, recorded in the summary.
    runs : int
        Number of runs of the campaign.
    seed : int
        Its first seed.
    controllers : sequence of str, optional
        The controllers summarized, in this order.

    Returns
    -------
    dict
        ``{"scenario", "runs", "seed", "controllers": {M: {...}}}``: what
        ``summary.json`` holds.

    Raises
    ------
    InvalidInputError
        If ``rows`` is not an iterable of row mappings or ``controllers`` not a
        sequence of names (an :class:`~setnmpc.InvalidTypeError`), or
        ``runs``/``seed`` are not integers.
    """
    _check_count(runs, "runs", 1)
    _check_count(seed, "seed", 0)
    if isinstance(rows, (str, bytes)) or not hasattr(rows, "__iter__"):
        raise InvalidTypeError(f"rows must be an iterable of runs.csv rows, got "
                               f"{type(rows).__name__}", argument="rows")
    rows = list(rows)
    if not all(isinstance(r, Mapping) for r in rows):
        raise InvalidTypeError("rows must hold mappings (read_runs rows)", argument="rows")
    if controllers is not None and (isinstance(controllers, (str, bytes)) or not all(
            isinstance(c, str) for c in controllers)):
        raise InvalidTypeError("controllers must be a sequence of controller names, got "
                               f"{controllers!r}", argument="controllers")
    seeds = range(seed, seed + runs)
    unique: dict[tuple[object, object], Row] = {}
    for r in rows:
        if r["seed"] in seeds:
            unique.setdefault((r["seed"], r["controller"]), r)
    if controllers is None:
        present = list(dict.fromkeys(str(c) for _, c in unique))
        known = [c for c in controller_names() if c in present]
        controllers = known + [c for c in present if c not in known]
    by_controller: dict[str, object] = {}
    for name in controllers:
        mine = sorted((r for (_, c), r in unique.items() if c == name),
                      key=lambda r: r["seed"])  # type: ignore[arg-type, return-value]
        by_controller[name] = _controller_summary(mine)
    return {"scenario": scenario, "runs": runs, "seed": seed, "controllers": by_controller}


def _missing(value: object) -> bool:
    """An empty cell or a non-finite number."""
    return value is None or (isinstance(value, float) and not np.isfinite(value))


def _controller_summary(rows: list[Row]) -> dict[str, object]:
    def values(key: str) -> np.ndarray:
        """The finite values of a metric (empty cells and NaN/inf left out)."""
        arr = np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)
        return arr[np.isfinite(arr)]

    def mean(key: str) -> float | None:
        vals = values(key)
        return float(vals.mean()) if vals.size else None

    non_finite = sum(1 for r in rows for k in METRIC_NAMES
                     if k not in OPTIONAL_METRICS and _missing(r[k]))
    # a scenario with a goal: how many runs reached it, and when (steps)
    goal = [r["goal_step"] for r in rows if r.get("goal_step") is not None]
    reached = np.array([g for g in goal if isinstance(g, int) and g >= 0], dtype=float)
    goal_keys: dict[str, object] = {} if not goal else {
        "goal_reached_runs": int(reached.size),
        "mean_goal_step": float(reached.mean()) if reached.size else None}

    return {
        "runs": len(rows),
        "crashes": sum(bool(r["crash"]) for r in rows),
        "runs_with_violation": sum(bool(r["violation"]) for r in rows),
        "deep_violation_runs": sum(bool(r["deep_violation"]) for r in rows),
        "estimates_lost": sum(estimate_was_lost(r) for r in rows),
        "violation_steps": int(values("violation_steps").sum()),
        "deep_violation_steps": int(values("deep_violation_steps").sum()),
        "min_distance": (float(values("min_distance").min())
                         if values("min_distance").size else None),
        "mean_distance": mean("mean_distance"),
        "mean_min_distance": mean("min_distance"),
        "containment_rate": mean("containment_rate"),
        "input_variation": mean("input_variation"),
        "heading_variation": mean("heading_variation"),
        "mean_plan_seconds": mean("mean_plan_seconds"),
        "crash_seeds": [r["seed"] for r in rows if r["crash"]],
        "deep_violation_seeds": [r["seed"] for r in rows if r["deep_violation"]],
        "non_finite_values": non_finite,
        **goal_keys,
    }
