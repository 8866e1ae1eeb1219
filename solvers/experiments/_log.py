"""What one closed-loop run produced: :class:`ClosedLoopLog`, saved and loaded without pickle."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from setnmpc import Ellipsoid, Ellipsotope, EstimateLost, GaussianSet
from setnmpc.errors import InvalidInputError, InvalidTypeError

_ARRAYS = ("true_states", "centers", "shapes", "covs", "inputs", "true_distances",
           "normal_sigmas", "contained", "true_bias", "plan_seconds", "measured_steps")


@dataclass(repr=False)
class ClosedLoopLog:
    """Everything one closed-loop run produced, step by step.

    Lists are indexed by time ``k = 0..K`` (states, estimates, distances) or
    ``k = 0..K−1`` (inputs, biases, plans); ``K`` is the number of steps run
    (fewer than asked after a crash). Units are the scenario's (metres, radians
    and seconds for the shipped ones).

    Attributes
    ----------
    controller, scenario : str
        Names of the controller and the scenario.
    seed : int
        The run's seed.
    safety_distance : float
        ``s`` of the scenario.
    position_indices : tuple of int
        State coordinates of the position.
    heading_index : int or None
        State coordinate of the heading.
    true_states, centers, shapes, covs : list of ndarray
        True state; the estimate's centre, mean-set shape and covariance.
    inputs, true_bias : list of ndarray
        ``u_k`` (shape ``(nu,)``) and the true systematic error ``d_k`` (``(nd,)``).
    true_distances, normal_sigmas : list of float
        True position's distance to the walls; the estimate's σ along the normal.
    contained : list of bool
        Whether the true position lies in the mean set ⊕ its 3σ ellipse.
    bias_estimates : list of (ndarray, ndarray)
        ``(d̂, half-width)`` of the controller's systematic-error estimate.
    plan_seconds, plan_stats, planned_sets
        Per plan: wall-clock seconds, the planner's stats, the predicted sets.
    measured_steps : list of int
        Times at which measurements arrived.
    predicted_before_update : list of GaussianSet
        The estimate at each of those times before its update.
    updated_after_measurement : list of GaussianSet
        The estimate at each of those times after its update, with its exact mean
        set (an :class:`~setnmpc.Ellipsotope` for a structured filter, which
        ``shapes`` only bounds by an ellipsoid).
    goal : tuple of float or None
        The scenario's goal position (``None``: the scenario has no goal).
    goal_radius : float
        The goal counts as reached within this distance of ``goal``.
    crashed : bool
        The true position reached a wall.
    estimate_lost : EstimateLost or None
        The estimator's :class:`setnmpc.EstimateLost` event, if any.
    """

    controller: str
    seed: int
    safety_distance: float
    scenario: str = ""
    position_indices: tuple[int, ...] = (0, 1)
    heading_index: int | None = None
    true_states: list[np.ndarray] = field(default_factory=list)
    centers: list[np.ndarray] = field(default_factory=list)
    shapes: list[np.ndarray] = field(default_factory=list)
    covs: list[np.ndarray] = field(default_factory=list)
    inputs: list[np.ndarray] = field(default_factory=list)
    true_distances: list[float] = field(default_factory=list)
    normal_sigmas: list[float] = field(default_factory=list)
    contained: list[bool] = field(default_factory=list)
    true_bias: list[np.ndarray] = field(default_factory=list)
    bias_estimates: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    plan_seconds: list[float] = field(default_factory=list)
    plan_stats: list[dict] = field(default_factory=list)
    planned_sets: list[list[GaussianSet]] = field(default_factory=list)
    measured_steps: list[int] = field(default_factory=list)
    predicted_before_update: list[GaussianSet] = field(default_factory=list)
    updated_after_measurement: list[GaussianSet] = field(default_factory=list)
    goal: tuple[float, ...] | None = None
    goal_radius: float = 0.0
    crashed: bool = False
    estimate_lost: EstimateLost | None = None

    def __repr__(self) -> str:
        steps = len(self.inputs)
        low = f", min_distance={min(self.true_distances):.4g}" if self.true_distances else ""
        return (f"ClosedLoopLog(controller={self.controller!r}, scenario={self.scenario!r}, "
                f"seed={self.seed}, steps={steps}, crashed={self.crashed}{low})")

    def metrics(self) -> dict[str, float | int | bool | None]:
        """Per-run metrics (see :func:`solvers.experiments.run_metrics`).

        Returns
        -------
        dict of str to float, int or bool
            ``run_metrics(self)`` with its default ``deep_kappa``.
        """
        from ._metrics import run_metrics

        return run_metrics(self)

    def plot(self, ax: Any = None) -> Any:
        """Draw the true path, the estimated centres and the mean sets at measurement times.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (default: the axes of a new figure).

        Returns
        -------
        matplotlib Axes
        """
        from ._plots import plot_log

        return plot_log(self, ax)

    def to_pandas(self) -> Any:
        """The run as a ``pandas.DataFrame``, one row per time ``k = 0..K``.

        Columns: ``state_i`` (true state), ``center_i``, ``sigma_i`` (``√C_ii``),
        ``half_width_i`` (``√X_ii``, the mean set's half-width along axis ``i``),
        ``input_j``, ``true_bias_j``, ``bias_estimate_j``, ``bias_half_width_j``,
        ``true_distance``, ``normal_sigma``, ``contained``, ``measured`` and
        ``plan_seconds``; a quantity not defined at a time (the input at ``K``) is
        NaN there. ``attrs`` holds the controller, scenario, seed, safety distance
        and whether the run crashed.

        Returns
        -------
        pandas.DataFrame
            Indexed by ``k``.

        Raises
        ------
        MissingDependencyError
            If pandas is not installed: ``pip install 'setnmpc[pandas]'`` (from
            PyPI) or ``pip install ".[pandas]"`` (in a clone of the repository).
        """
        from ._frames import log_frame

        return log_frame(self)

    # -- files -------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the log to ``path``: one ``.npz`` of arrays plus a JSON record ``meta``.

        Parameters
        ----------
        path : str or Path
            The file to write (overwritten).

        Returns
        -------
        Path
            ``path``.

        Notes
        -----
        Everything is kept but the planner's predicted sets when the plans differ in
        length; no array needs pickle to be read back.
        """
        path = Path(path)
        arrays: dict[str, np.ndarray] = {name: np.asarray(getattr(self, name))
                                         for name in _ARRAYS}
        if self.bias_estimates:
            arrays["bias_centers"] = np.array([c for c, _ in self.bias_estimates])
            arrays["bias_half_widths"] = np.array([h for _, h in self.bias_estimates])
        for prefix, sets in (("prior", self.predicted_before_update),
                             ("posterior", self.updated_after_measurement)):
            _pack_sets(arrays, prefix, sets)
        lengths = {len(p) for p in self.planned_sets}
        if len(lengths) == 1 and lengths != {0}:
            flat = [s for plan in self.planned_sets for s in plan]
            _pack_sets(arrays, "planned", flat)
            arrays["planned_length"] = np.array(lengths.pop())
        meta = {"controller": self.controller, "seed": int(self.seed),
                "safety_distance": float(self.safety_distance), "scenario": self.scenario,
                "position_indices": [int(i) for i in self.position_indices],
                "heading_index": self.heading_index, "crashed": bool(self.crashed),
                "goal": None if self.goal is None else [float(g) for g in self.goal],
                "goal_radius": float(self.goal_radius),
                "plan_stats": _jsonable(self.plan_stats),
                "estimate_lost": (None if self.estimate_lost is None
                                  else _jsonable(asdict(self.estimate_lost)))}
        arrays["meta"] = np.array(json.dumps(meta))
        with path.open("wb") as handle:
            np.savez_compressed(handle, **arrays)  # type: ignore[arg-type]
        return path

    @classmethod
    def load(cls, path: str | Path) -> ClosedLoopLog:
        """Read a log written by :meth:`save` (``allow_pickle=False``).

        Parameters
        ----------
        path : str or Path
            A file written by :meth:`save`.

        Returns
        -------
        ClosedLoopLog

        Raises
        ------
        InvalidInputError
            If ``path`` is not a readable log file (``argument="path"``).
        """
        if not isinstance(path, (str, os.PathLike)):
            raise InvalidTypeError(f"path must be a file path, got {type(path).__name__}",
                                   argument="path")
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
            meta = json.loads(str(arrays.pop("meta")))
        except (OSError, ValueError, KeyError) as exc:
            raise InvalidInputError(f"{path}: not a readable closed-loop log ({exc})",
                                    argument="path") from None
        log = cls(meta["controller"], meta["seed"], meta["safety_distance"], meta["scenario"],
                  tuple(meta["position_indices"]), meta["heading_index"],
                  crashed=meta["crashed"], plan_stats=meta["plan_stats"],
                  goal=None if meta.get("goal") is None else tuple(meta["goal"]),
                  goal_radius=float(meta.get("goal_radius", 0.0)),
                  estimate_lost=(None if meta.get("estimate_lost") is None
                                 else EstimateLost(**meta["estimate_lost"])))
        for name in _ARRAYS:
            values = arrays[name]
            kind = {"true_distances": float, "normal_sigmas": float, "plan_seconds": float,
                    "contained": bool, "measured_steps": int}.get(name)
            setattr(log, name, [kind(v) for v in values] if kind else list(values))
        if "bias_centers" in arrays:
            log.bias_estimates = list(zip(arrays["bias_centers"], arrays["bias_half_widths"],
                                          strict=True))
        log.predicted_before_update = _unpack_sets(arrays, "prior")
        log.updated_after_measurement = _unpack_sets(arrays, "posterior")
        if "planned_length" in arrays:
            flat, n = _unpack_sets(arrays, "planned"), int(arrays["planned_length"])
            log.planned_sets = [flat[i:i + n] for i in range(0, len(flat), n)]
        return log


def _pack_sets(arrays: dict[str, np.ndarray], prefix: str, sets: list[GaussianSet]) -> None:
    """Store sets as arrays; structured mean sets keep every generator and term.

    An :class:`~setnmpc.Ellipsotope` ``c + G ξ + Σ_j L_j v_j`` is stored exactly: the
    columns of every ``G`` side by side with their counts per set, and the columns of
    every ``L_j`` side by side with the widths of the terms and their counts per set.
    """
    if not sets:
        return
    arrays[f"{prefix}_centers"] = np.array([s.center for s in sets])
    arrays[f"{prefix}_shapes"] = np.array([s.mean_set.shape for s in sets])
    arrays[f"{prefix}_covs"] = np.array([s.cov for s in sets])
    topes: list[Ellipsotope] = []
    for s in sets:
        if not isinstance(s.mean_set, Ellipsotope):
            return
        topes.append(s.mean_set)
    n = sets[0].dim
    gens = [m.generators for m in topes]
    terms = [list(m.terms) for m in topes]
    flat_terms = [t for ts in terms for t in ts]
    arrays[f"{prefix}_generators"] = np.hstack([np.zeros((n, 0)), *gens])
    arrays[f"{prefix}_generator_counts"] = np.array([g.shape[1] for g in gens], dtype=int)
    arrays[f"{prefix}_terms"] = np.hstack([np.zeros((n, 0)), *flat_terms])
    arrays[f"{prefix}_term_widths"] = np.array([t.shape[1] for t in flat_terms], dtype=int)
    arrays[f"{prefix}_term_counts"] = np.array([len(ts) for ts in terms], dtype=int)


def _unpack_sets(arrays: dict[str, np.ndarray], prefix: str) -> list[GaussianSet]:
    if f"{prefix}_centers" not in arrays:
        return []
    centers, shapes, covs = (arrays[f"{prefix}_{k}"] for k in ("centers", "shapes", "covs"))
    if f"{prefix}_generators" not in arrays:
        return [GaussianSet(Ellipsoid(c, x), p) for c, x, p in
                zip(centers, shapes, covs, strict=True)]
    gens = np.split(arrays[f"{prefix}_generators"],
                    np.cumsum(arrays[f"{prefix}_generator_counts"])[:-1], axis=1)
    flat = np.split(arrays[f"{prefix}_terms"],
                    np.cumsum(arrays[f"{prefix}_term_widths"])[:-1], axis=1)
    bounds = np.concatenate([[0], np.cumsum(arrays[f"{prefix}_term_counts"])])
    return [GaussianSet(Ellipsotope(c, g, flat[bounds[i]:bounds[i + 1]]), p)
            for i, (c, g, p) in enumerate(zip(centers, gens, covs, strict=True))]


def _jsonable(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    return value
