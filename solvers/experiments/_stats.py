"""Frontier statistics: 95 % intervals (Wilson, bootstrap), operating points, curve comparison.

The intervals come from :mod:`scipy.stats` (``binomtest(...).proportion_ci(method="wilson")``
and ``bootstrap`` with the BCa method), not from formulas written here.
:func:`operating_points` and :func:`curve_comparison` read a ``frontier.json``
record; the tables (:mod:`._tables`) and the frontier runner (:mod:`._frontier`) both
import them from here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

from setnmpc.errors import InvalidInputError

#: Confidence level of every interval.
LEVEL = 0.95
#: Bootstrap resamples, and the seed that makes the intervals reproducible.
RESAMPLES = 4000
BOOTSTRAP_SEED = 12345


def wilson_interval(successes: int, trials: int, level: float = LEVEL) -> tuple[float, float]:
    """Wilson score interval of a binomial rate ``k / n``.

    ``p̂ = k/n``, ``z = Φ⁻¹((1 + level)/2)``; the bounds are the roots of
    ``(p̂ − p)² = z² p (1 − p) / n``:

        (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n).

    Raises
    ------
    ValueError
        For ``trials < 1`` or ``successes`` outside ``0..trials``.
    """
    if (not isinstance(trials, (int, np.integer)) or not isinstance(successes, (int, np.integer))
            or trials < 1 or not 0 <= successes <= trials):
        raise InvalidInputError(f"need integers 0 <= successes <= trials, trials >= 1; got "
                                f"{successes!r} of {trials!r}", argument='successes')
    ci = stats.binomtest(int(successes), int(trials)).proportion_ci(
        confidence_level=level, method="wilson")
    return float(ci.low), float(ci.high)


def bootstrap_mean_interval(values: Sequence[float] | np.ndarray, level: float = LEVEL,
                            resamples: int = RESAMPLES, seed: int = BOOTSTRAP_SEED
                            ) -> tuple[float, float]:
    """Bias-corrected and accelerated (BCa) bootstrap interval of the mean of ``values``.

    Resamples ``values`` with replacement ``resamples`` times; the interval's ends
    are quantiles of the resampled means, shifted for their bias and skew. All
    values equal (no spread to resample) gives the point interval.

    Raises
    ------
    ValueError
        For fewer than two values or non-finite values.
    """
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size < 2 or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"need at least two finite values, got {arr.size}",
                                argument='values')
    if np.all(arr == arr[0]):
        return float(arr[0]), float(arr[0])
    res = stats.bootstrap((arr,), np.mean, confidence_level=level, n_resamples=resamples,
                          method="BCa", rng=np.random.default_rng(seed))
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    if not (np.isfinite(lo) and np.isfinite(hi)):  # BCa degenerate (e.g. one outlier)
        res = stats.bootstrap((arr,), np.mean, confidence_level=level, n_resamples=resamples,
                              method="percentile", rng=np.random.default_rng(seed))
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    return lo, hi


#: The safety level of :func:`operating_points`: at most this fraction of runs below ``s``.
TARGET_BELOW_S = 0.05


def operating_points(record: Mapping[str, Any], target: float = TARGET_BELOW_S
                     ) -> dict[str, Mapping[str, Any] | None]:
    """Per curve, the least conservative point that is safe enough.

    The point with the smallest mean distance among those with at most ``target``
    of their runs below ``s`` and at most ``target`` of them halted because the
    estimate was lost (a robot that stops has not done the task); point estimates.
    ``None`` for a curve none of whose points gets there. Comparing curves at one
    safety level reads the frontier the way a user picks a knob.
    """
    best: dict[str, Mapping[str, Any] | None] = {}
    for p in record["points"]:
        curve = str(p["curve"])
        best.setdefault(curve, None)
        if p["below_s"]["value"] > target or p["estimates_lost"] > target * p["runs"]:
            continue
        held = best[curve]
        if held is None or p["mean_distance"]["value"] < held["mean_distance"]["value"]:
            best[curve] = p
    return best


def curve_comparison(record: Mapping[str, Any], curve: str, against: str
                     ) -> list[dict[str, Any]]:
    """Each point of ``curve`` against ``against`` interpolated to the same mean distance.

    For a point at mean distance ``d`` inside the range of ``against``'s points, the
    other curve's rate of runs below ``s`` and its 95 % interval are interpolated
    linearly between its two points around ``d`` (``r(d) = r₀ + (d − d₀)/(d₁ − d₀)
    (r₁ − r₀)``, likewise for both interval ends). The verdict is ``"safer"`` when
    the point's upper bound lies below the interpolated lower bound, ``"less safe"``
    in the opposite case and ``"overlap"`` otherwise: safer at equal distance is what
    "the frontier lies below" means, and separated intervals are what makes it a
    finding. Points outside the other curve's distance range, or with more than
    :data:`TARGET_BELOW_S` of their runs halted, are not compared.

    Parameters
    ----------
    record : mapping
        The content of ``frontier.json``.
    curve, against : str
        Curve labels (a point's ``"curve"``), e.g.
        ``"sets-of-densities (filter_gain=combined)"`` and ``"ekf-margin"``.

    Returns
    -------
    list of dict
        Per compared point (by mean distance): ``knobs``, ``mean_distance``,
        ``below_s`` (its value and interval), ``against`` (the interpolated value
        and interval) and ``verdict``.

    Raises
    ------
    InvalidInputError
        If either curve has no points in ``record``.
    """
    mine = [p for p in record["points"] if p["curve"] == curve]
    other = sorted((p for p in record["points"] if p["curve"] == against),
                   key=lambda p: p["mean_distance"]["value"])
    for name, pts in ((curve, mine), (against, other)):
        if not pts:
            raise InvalidInputError(f"the frontier has no curve {name!r}", argument="curve")
    dist = np.array([p["mean_distance"]["value"] for p in other])
    out = []
    for p in sorted(mine, key=lambda p: p["mean_distance"]["value"]):
        d = p["mean_distance"]["value"]
        if p["estimates_lost"] > TARGET_BELOW_S * p["runs"] or not dist[0] <= d <= dist[-1]:
            continue
        k = int(min(np.searchsorted(dist, d, side="right"), len(dist) - 1))
        lo_p, hi_p = other[k - 1], other[k]
        t = 0.0 if dist[k] == dist[k - 1] else (d - dist[k - 1]) / (dist[k] - dist[k - 1])
        interp = {key: (1 - t) * lo_p["below_s"][key] + t * hi_p["below_s"][key]
                  for key in ("value", "low", "high")}
        mine_s = p["below_s"]
        verdict = ("safer" if mine_s["high"] < interp["low"]
                   else "less safe" if mine_s["low"] > interp["high"] else "overlap")
        out.append({"knobs": dict(p["knobs"]), "mean_distance": p["mean_distance"],
                    "below_s": mine_s, "against": interp, "verdict": verdict})
    return out
