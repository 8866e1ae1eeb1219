"""What a campaign found: :class:`CampaignResult`, read back from its folder, drawn."""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from setnmpc.errors import InvalidInputError

from ._runs_csv import Row, read_runs
from ._tables import summary_table

#: The files of a campaign folder.
CAMPAIGN_FILES = ("campaign.json", "runs.csv", "summary.json")


@dataclass(frozen=True, repr=False)
class CampaignResult:
    """What :func:`run_campaign` did and found.

    :meth:`CampaignResult.load` reads a finished campaign.
    """

    out_dir: Path
    """The campaign directory."""
    summary: dict[str, object]
    """The content of ``summary.json``."""
    simulated: int = 0
    """Simulations run by this call."""
    resumed: int = 0
    """(seed, controller) rows taken from an earlier, interrupted campaign."""
    seconds: float = 0.0
    """Wall-clock time of this call's simulations."""

    def __repr__(self) -> str:
        controllers = list(self.summary.get("controllers", {}))  # type: ignore[call-overload]
        return (f"CampaignResult(scenario={self.summary.get('scenario')!r}, "
                f"runs={self.summary.get('runs')}, seed={self.summary.get('seed')}, "
                f"controllers={controllers}, out_dir={str(self.out_dir)!r})")

    def table(self) -> str:
        """The summary as a markdown table.

        Returns
        -------
        str
            A GitHub markdown table, one row per controller
            (:func:`~solvers.experiments.summary_table`).
        """
        return summary_table(self.summary)

    @property
    def rows(self) -> list[Row]:
        """The ``runs.csv`` rows of the campaign's seeds, typed."""
        seed, runs = int(self.summary["seed"]), int(self.summary["runs"])  # type: ignore[call-overload]
        return [r for r in read_runs(self.out_dir / "runs.csv")
                if seed <= int(r["seed"]) < seed + runs]  # type: ignore[call-overload]

    def to_pandas(self) -> Any:
        """The ``runs.csv`` rows of the campaign's seeds as a ``pandas.DataFrame``.

        Returns
        -------
        pandas.DataFrame
            One row per run, indexed by ``(seed, controller)``, a column per metric
            (the names of ``runs.csv`` without their units); ``attrs`` holds the
            scenario, the number of runs and the first seed.

        Raises
        ------
        MissingDependencyError
            If pandas is not installed: ``pip install 'setnmpc[pandas]'`` (from
            PyPI) or ``pip install ".[pandas]"`` (in a clone of the repository).
        """
        from ._frames import campaign_frame

        return campaign_frame(self)

    def save(self, path: str | Path) -> Path:
        """Copy the campaign folder's files (``CAMPAIGN_FILES``) to folder ``path``.

        Files the campaign folder lacks are skipped; a file is not copied onto itself.

        Parameters
        ----------
        path : str or Path
            The destination folder, created if missing.

        Returns
        -------
        Path
            The destination folder.
        """
        dest = Path(path)
        dest.mkdir(parents=True, exist_ok=True)
        for name in CAMPAIGN_FILES:
            src = self.out_dir / name
            if src.exists() and src.resolve() != (dest / name).resolve():
                shutil.copyfile(src, dest / name)
        return dest

    @classmethod
    def load(cls, path: str | Path) -> CampaignResult:
        """The result of the campaign in folder ``path`` (its ``summary.json``).

        Parameters
        ----------
        path : str or Path
            The campaign folder.

        Returns
        -------
        CampaignResult
            With ``out_dir=path`` and the summary read back; ``simulated``,
            ``resumed`` and ``seconds`` are zero.

        Raises
        ------
        ValueError
            When ``path`` holds no readable ``summary.json`` (``argument="path"``).
        """
        folder = Path(path)
        file = folder / "summary.json"
        if not file.is_file():
            raise InvalidInputError(f"{folder} holds no summary.json (not a finished campaign)",
                                    argument="path")
        try:
            summary = json.loads(file.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise InvalidInputError(f"{file}: unreadable ({exc})", argument="path") from None
        if not isinstance(summary, dict):
            raise InvalidInputError(f"{file}: not a campaign summary", argument="path")
        return cls(folder, summary)

    def plot(self, ax: Any = None, metric: str = "min_distance") -> Any:
        """Each run's ``metric`` per controller, one dot per seed.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new 7 × 3.5 in figure, not shown).
        metric : str, optional
            A column of ``runs.csv`` (default ``"min_distance"``).

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.

        Raises
        ------
        InvalidInputError
            When ``metric`` is not a numeric column of ``runs.csv`` (one of
            :data:`~solvers.experiments.METRIC_NAMES`; ``argument="metric"``).
        """
        from ._metrics import METRIC_NAMES

        if not isinstance(metric, str) or metric not in METRIC_NAMES:
            raise InvalidInputError(f"metric must be one of {list(METRIC_NAMES)}, got {metric!r}",
                                    argument="metric")
        if ax is None:
            from matplotlib.figure import Figure

            ax = Figure(figsize=(7.0, 3.5), layout="constrained").subplots()
        rows = self.rows
        names = list(self.summary["controllers"])  # type: ignore[call-overload]
        for i, name in enumerate(names):
            values = np.array([float(r[metric]) for r in rows if r["controller"] == name])  # type: ignore[arg-type]
            ax.plot(np.full(values.size, i, dtype=float), values, "o", alpha=0.6, label=name)
        ax.set_xticks(range(len(names)), names)
        ax.set_ylabel(metric)
        ax.set_title(f"{self.summary['scenario']}: {metric} per run", loc="left",
                     fontsize="medium")
        return ax
