"""The ``setnmpc`` command line.

* ``setnmpc run`` — a scenario's controllers on one seed: a comparison table and
  the closed-loop figures;
* ``setnmpc compare`` — a Monte Carlo campaign over seeds (``runs.csv``,
  ``summary.json``, a table, ``min_distance.png``), on a local process pool or a
  Dask cluster;
* ``setnmpc frontier`` — every controller family along its conservatism knobs
  (one campaign per point, same seeds), ``frontier.json`` with 95 % intervals and
  ``frontier.png``;
* ``setnmpc reproduce FOLDER [--rows K]`` — re-run K sampled rows of a campaign or
  frontier folder from its own ``campaign.json`` and compare every metric (exit
  code 1 when one differs);
* ``setnmpc select FOLDER ...`` — one configuration per family, chosen by one rule
  (the least conservative point whose worst frontier stays within a target);
* ``setnmpc demo`` — predict a set of densities and save a figure.

``--scenario`` takes a registered name, a TOML file or ``module:function``;
``--controller`` (repeatable) a registered name or ``module:function``;
``--import MODULE`` (repeatable) imports user code first, so the names and the
functions it registers (:func:`register_scenario`, :func:`register_controller`) are
known; a ``module:function`` resolves only to a registered function of an imported
module (files are data: nothing is imported on their behalf).
Bad arguments and invalid scenario files end with a message on stderr and exit
code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ._blas import pin_blas_kernel

if TYPE_CHECKING:
    from ._presets import CampaignScenario

EXIT_USAGE = 2
"""Exit code for bad arguments or an invalid scenario file."""
EXIT_FAILED = 1
"""Exit code when a simulation failed."""
EXIT_INTERRUPTED = 130
"""Exit code after Ctrl-C."""


class UsageError(Exception):
    """A user mistake reported without a traceback (exit code 2)."""


def _count(least: int) -> Callable[[str], int]:
    """An argparse type: an integer ``>= least``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < least:
            raise argparse.ArgumentTypeError(f"must be >= {least}, got {value}")
        return value
    return parse


def _scenario(args: argparse.Namespace) -> CampaignScenario:
    """The ``--scenario`` (name, file or factory) with ``--steps`` applied."""
    from ._presets import load_scenario

    _scenario_imports(args.imports)
    try:
        scenario = load_scenario(args.scenario)
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    return scenario if args.steps is None else scenario.with_steps(args.steps)


def _scenario_imports(modules: Sequence[str]) -> None:
    """Import the ``--import`` modules: the only user code a file may then name."""
    import importlib
    import os

    # User modules next to the command are importable, as with ``python -m``; a
    # local pool's worker processes inherit this path (a Dask worker does not).
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.insert(0, os.getcwd())
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise UsageError(f"--import {module}: {exc}") from None


def _stopped(command: str, kept: Path, error: Exception | None = None) -> int:
    """Report a campaign cut short (Ctrl-C, or a failed simulation); the exit code."""
    where = f"in {kept}" if kept.suffix else f"under {kept}"
    if error is None:
        print(f"\ninterrupted: finished runs are kept {where}; run the same command again "
              "to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"setnmpc {command}: {error}\nfinished runs are kept {where}", file=sys.stderr)
    return EXIT_FAILED


def _cmd_demo(args: argparse.Namespace) -> int:
    from setnmpc.demo import run_demo

    run_demo(args.out)
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from ._check import DimensionMismatch
    from ._closed_loop import simulate
    from ._controllers import UnknownNameError
    from ._plots import plot_closed_loop
    from ._tables import runs_table

    campaign_scenario = _scenario(args)
    try:
        scenario = campaign_scenario.check()
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    logs = {}
    for spec in args.controllers or scenario.controllers:
        print(f"simulating {spec} on {campaign_scenario.name}, seed {args.seed}, "
              f"{campaign_scenario.settings.steps} steps ...", file=sys.stderr, flush=True)
        try:
            log = simulate(scenario, spec, args.seed, campaign_scenario.settings)
        except (UnknownNameError, DimensionMismatch) as exc:
            raise UsageError(str(exc)) from None
        logs[log.controller] = log
    print(f"scenario {campaign_scenario.name}, seed {args.seed}\n")
    print(runs_table({name: log.metrics() for name, log in logs.items()}))
    for path in plot_closed_loop(logs, scenario, args.out):
        print(f"wrote {path}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from ._campaign import run_campaign

    scenario = _scenario(args)
    out = Path(args.out or f"out/compare-{scenario.name}")
    t0 = time.perf_counter()
    try:
        result = run_campaign(scenario, args.runs, args.seed, out, workers=args.workers,
                              scheduler=args.scheduler, controllers=args.controllers or None)
    except (ValueError, TypeError, ImportError, OSError) as exc:
        raise UsageError(str(exc)) from None
    except KeyboardInterrupt:
        return _stopped("compare", out / "runs.csv")
    except RuntimeError as exc:
        return _stopped("compare", out / "runs.csv", exc)
    print(f"scenario {scenario.name}: {args.runs} runs from seed {args.seed}, "
          f"{scenario.settings.steps} steps\n")
    print(result.table())
    print()
    if result.resumed:
        print(f"resumed {result.resumed} finished simulations from {out / 'runs.csv'}")
    if result.simulated:
        print(f"{result.simulated} simulations in {result.seconds:.1f} s "
              f"({result.seconds / result.simulated:.2f} s each, wall clock)")
    from ._frontier_plots import plot_min_distances
    from ._runs_csv import read_runs

    figure = plot_min_distances(
        read_runs(out / "runs.csv"), float(scenario.build().safety_distance),
        out / "min_distance.png",
        title=f"{scenario.name}: {args.runs} runs from seed {args.seed}")
    print(f"wrote {out / 'runs.csv'}, {out / 'summary.json'}, {figure} "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0


def _cmd_frontier(args: argparse.Namespace) -> int:
    from ._frontier import run_frontier
    from ._sweep import load_sweep, sweep_points

    scenario = _scenario(args)
    try:
        sweep = None if args.sweep is None else load_sweep(args.sweep)
        if sweep is not None:
            sweep_points(sweep, scenario.settings)  # a bad spec fails before anything runs
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    out = Path(args.out or f"out/frontier-{scenario.name}")
    try:
        record = run_frontier(scenario, args.runs, args.seed, out, sweep,
                              workers=args.workers, scheduler=args.scheduler)
    except (ValueError, TypeError, ImportError, OSError) as exc:
        raise UsageError(str(exc)) from None
    except KeyboardInterrupt:
        return _stopped("frontier", out)
    except RuntimeError as exc:
        return _stopped("frontier", out, exc)
    from ._tables import frontier_table

    print(f"scenario {scenario.name}: {args.runs} runs per point from seed {args.seed}\n")
    print(frontier_table(record))
    print(f"\nwrote {out / 'frontier.json'}, {out / 'frontier.png'}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ._reproduce import main_reproduce

    _scenario_imports(args.imports)
    try:
        return main_reproduce(args.folders, args.rows, args.seed, args.rtol)
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None


def _cmd_select(args: argparse.Namespace) -> int:
    from ._select import check_rule, load_frontiers, select_configurations, selection_table

    try:
        metric, cost, target = check_rule(args.metric, args.cost, args.target)
        chosen = select_configurations(load_frontiers(args.folders), metric=metric,
                                       target=target, cost=cost)
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    print(f"per family: the smallest worst-frontier {cost} with {metric} <= "
          f"{100 * target:g} % (and halted <= {100 * target:g} %) on every frontier\n")
    print(selection_table(chosen, metric, cost))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``setnmpc``."""
    parser = argparse.ArgumentParser(
        prog="setnmpc", description="NMPC with sets of densities")
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="predict a set of densities and save a figure")
    demo.add_argument("--out", default="out/demo.png", help="figure path")
    demo.set_defaults(func=_cmd_demo)

    from formulations.scenarios import DEFAULT_PRESET

    from ._presets import scenario_names

    scenario_help = (f"a registered scenario ({', '.join(scenario_names())}), a TOML file or "
                     f"module:function (default: {DEFAULT_PRESET})")
    steps_help = "control steps per run (default: the scenario's)"

    def common(cmd: argparse.ArgumentParser) -> None:
        cmd.add_argument("--scenario", default=DEFAULT_PRESET, help=scenario_help)
        cmd.add_argument("--steps", type=_count(1), help=steps_help)
        cmd.add_argument("--controller", dest="controllers", action="append", metavar="NAME",
                         help="a registered controller or module:function; repeat for several "
                              "(default: the scenario's controllers)")
        cmd.add_argument("--import", dest="imports", action="append", default=[],
                         metavar="MODULE", help="import MODULE first (user code that "
                                                "registers scenarios or controllers)")

    run = sub.add_parser("run", help="a scenario's controllers on one seed: a table and figures")
    common(run)
    run.add_argument("--seed", type=_count(0), default=0, help="the run's seed (default 0)")
    run.add_argument("--out", default="out", help="folder for the figures (default out/)")
    run.set_defaults(func=_cmd_run)

    compare = sub.add_parser(
        "compare", help="a Monte Carlo campaign over seeds: runs.csv, summary.json, a table",
        description="Run i uses seed S + i. Rows stream to DIR/runs.csv as runs finish; "
                    "rerunning the same command resumes an interrupted campaign.")
    compare.add_argument("--runs", type=_count(1), required=True, help="number of runs N")
    compare.add_argument("--seed", type=_count(0), default=0, help="first seed S (default 0)")
    compare.add_argument("--out", help="campaign folder DIR (default out/compare-SCENARIO)")
    common(compare)
    where = compare.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count(1),
                       help="processes of the local pool (default: the number of CPUs)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a Dask scheduler address, e.g. tcp://host:8786 "
                            "(needs setnmpc[dask])")
    compare.set_defaults(func=_cmd_compare)

    frontier = sub.add_parser(
        "frontier", help="each controller family along its conservatism knobs: frontier.json, "
                         "frontier.png",
        description="One campaign per sweep point (DIR/<controller>/<knobs>/), all on seeds "
                    "S .. S+N-1; rerunning the same command resumes. The default sweep: "
                    "sets-of-densities set_kappa x filter_gain, ekf-margin margin_kappa, "
                    "multi-stage multistage_kappa.")
    frontier.add_argument("--runs", type=_count(1), required=True, help="runs per point N")
    frontier.add_argument("--seed", type=_count(0), default=0, help="first seed S (default 0)")
    frontier.add_argument("--out", help="frontier folder DIR (default out/frontier-SCENARIO)")
    frontier.add_argument("--sweep", metavar="FILE",
                          help="a TOML sweep: [controller] knob = [values] (default: the "
                               "built-in grid)")
    frontier.add_argument("--scenario", default=DEFAULT_PRESET, help=scenario_help)
    frontier.add_argument("--steps", type=_count(1), help=steps_help)
    frontier.add_argument("--import", dest="imports", action="append", default=[],
                          metavar="MODULE", help="import MODULE first")
    where = frontier.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count(1),
                       help="processes of the local pool (default: the number of CPUs)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler address")
    frontier.set_defaults(func=_cmd_frontier)

    reproduce = sub.add_parser(
        "reproduce", help="re-run sampled rows of results folders and compare every metric",
        description="Each FOLDER is a campaign folder (campaign.json, runs.csv) or a frontier "
                    "folder (frontier.json and its points). K rows drawn from it are simulated "
                    "again from its own campaign.json; every metric but the wall-clock "
                    "planning time is compared. Exit code 1 when a row differs.")
    reproduce.add_argument("folders", nargs="+", metavar="FOLDER")
    reproduce.add_argument("--rows", type=_count(1), default=1,
                           help="rows drawn per folder (default 1)")
    reproduce.add_argument("--seed", type=_count(0), default=0,
                           help="seed of the draw (default 0)")
    reproduce.add_argument("--rtol", type=float, default=1e-9,
                           help="relative tolerance of float metrics (default 1e-9)")
    reproduce.add_argument("--import", dest="imports", action="append", default=[],
                           metavar="MODULE", help="import MODULE first (user code the "
                                                  "folders name)")
    reproduce.set_defaults(func=_cmd_reproduce)

    select = sub.add_parser(
        "select", help="one configuration per family, chosen by one rule over frontiers",
        description="Per family, among the points every FOLDER's frontier ran, the least "
                    "conservative one (smallest worst-frontier COST) whose worst frontier has "
                    "at most TARGET of its runs flagged by METRIC and halted.")
    select.add_argument("folders", nargs="+", metavar="FOLDER", help="frontier folders")
    select.add_argument("--metric", default="below_s",
                        help="below_s, deep_violation or crash (default below_s)")
    select.add_argument("--target", type=float, default=0.05,
                        help="largest admitted fraction of runs (default 0.05)")
    select.add_argument("--cost", default="mean_distance",
                        help="mean_distance or mean_min_distance (default mean_distance)")
    select.set_defaults(func=_cmd_select)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``setnmpc`` console script; returns the exit code.

    Run as a command (``argv`` is ``None``), the process first pins OpenBLAS to its
    generic x86-64 kernel (:func:`~solvers.experiments._blas.pin_blas_kernel`), so
    that a campaign gives the same numbers on every x86-64 CPU.
    """
    if argv is None:
        pin_blas_kernel()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed usage and the error
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        return int(args.func(args))
    except UsageError as exc:
        print(f"setnmpc {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
