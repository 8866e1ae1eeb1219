"""Frontier statistics against values worked out by hand or by full enumeration.

Wilson's interval is checked against Newcombe's published table and the curve
comparison against a hand interpolation in ``test_frontier.py`` and
``test_frontier_docs.py``; here: the BCa bootstrap against the exact bootstrap
distribution (every resample enumerated), the operating points and a point's
statistics on records small enough to read.
"""

import itertools
import math

import numpy as np
import pytest
from scipy.special import ndtr, ndtri

from solvers.experiments._frontier import point_statistics
from solvers.experiments._stats import bootstrap_mean_interval, operating_points, wilson_interval

#: A small skewed sample: its BCa interval is far from the percentile interval.
SAMPLE = np.array([0.0, 0.0, 0.2, 0.5, 1.1, 4.0])


def _exact_bootstrap(x):
    """The bootstrap distribution of the mean, every one of the nⁿ resamples counted.

    A resample is a count vector ``c`` (``Σc = n``) of probability
    ``n!/(∏cᵢ!)/nⁿ`` and mean ``cᵀx/n``.
    """
    n = len(x)
    means, probs = [], []
    for c in itertools.product(range(n + 1), repeat=n):
        if sum(c) == n:
            probs.append(math.factorial(n) / math.prod(math.factorial(k) for k in c) / n**n)
            means.append(float(np.dot(c, x)) / n)
    order = np.argsort(means)
    return np.array(means)[order], np.cumsum(np.array(probs)[order])


def _exact_bca(x, level=0.95):
    """Efron's BCa interval from the exact bootstrap distribution.

    ``z₀ = Φ⁻¹(P(θ* < θ̂) + P(θ* = θ̂)/2)``; ``a = Σdᵢ³ / (6 (Σdᵢ²)^{3/2})`` with
    ``dᵢ = θ̄₍·₎ − θ₍ᵢ₎`` the jackknife deviations; the ends are the quantiles at
    ``Φ(z₀ + (z₀ + z_α)/(1 − a(z₀ + z_α)))`` for ``z_α = Φ⁻¹(0.025), Φ⁻¹(0.975)``.
    """
    means, cdf = _exact_bootstrap(x)
    probs = np.diff(cdf, prepend=0.0)
    theta = x.mean()
    below = probs[means < theta - 1e-12].sum() + probs[np.abs(means - theta) <= 1e-12].sum() / 2
    z0 = ndtri(below)
    jack = (x.sum() - x) / (len(x) - 1)
    d = jack.mean() - jack
    a = (d**3).sum() / (6 * (d**2).sum() ** 1.5)
    z = ndtri([(1 - level) / 2, (1 + level) / 2])
    alphas = ndtr(z0 + (z0 + z) / (1 - a * (z0 + z)))
    bca = tuple(float(means[np.searchsorted(cdf, p)]) for p in alphas)
    percentile = tuple(float(means[np.searchsorted(cdf, p)]) for p in ((1 - level) / 2,
                                                                       (1 + level) / 2))
    return bca, percentile


def test_bootstrap_interval_is_the_bca_interval_of_the_exact_bootstrap_distribution():
    (lo, hi), (p_lo, p_hi) = _exact_bca(SAMPLE)
    # the atoms of the exact distribution near the ends are 1/60 .. 1/30 apart; with
    # 200,000 resamples the sampled quantiles land on a neighbouring atom at most
    got = bootstrap_mean_interval(SAMPLE, resamples=200_000)
    assert got == pytest.approx((lo, hi), abs=0.035)
    # the check can tell BCa from the plain percentile interval
    assert abs(p_lo - lo) > 0.1 and abs(p_hi - hi) > 0.5
    # the default 4,000 resamples: the 0.26 % upper tail is sampled by ~10 values
    assert bootstrap_mean_interval(SAMPLE) == pytest.approx((lo, hi), abs=0.1)


def test_wilson_interval_worked_by_hand():
    """5 of 10 at 95 %: p̂ = 1/2, z = 1.959964, z² = 3.841459:
    ``(5 + z²/2 ± z √(5·5/10 + z²/4)) / (10 + z²) = (6.920729 ± 3.645972) / 13.841459``."""
    lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.236593, 0.763407), abs=2e-6)
    # 0 of 10: the lower end is 0, the upper z²/(n + z²) = 3.841459/13.841459
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.277533), abs=2e-6)


def _point(curve, kappa, below, distance, lost=0, runs=100):
    return {"curve": curve, "knobs": {"kappa": kappa}, "runs": runs, "estimates_lost": lost,
            "below_s": {"value": below}, "mean_distance": {"value": distance}}


def test_operating_points_worked_by_hand():
    """At 5 %: A's safe points are κ=2 (4 %, 9 cm) and κ=3 (0 %, 11 cm) -> κ=2; κ=1 is
    closer (7 cm) but 6 % of its runs go below s. B's only point under 5 % halted in
    6 of 100 runs (more than 5 %): none. C has one point, exactly at 5 %: kept."""
    record = {"points": [
        _point("A", 1, 0.06, 0.07), _point("A", 2, 0.04, 0.09), _point("A", 3, 0.0, 0.11),
        _point("B", 1, 0.20, 0.05), _point("B", 2, 0.01, 0.08, lost=6),
        _point("C", 1, 0.05, 0.10, lost=5)]}
    best = operating_points(record)
    assert best["A"]["knobs"] == {"kappa": 2}
    assert best["B"] is None
    assert best["C"]["knobs"] == {"kappa": 1}
    # a stricter target: A needs κ=3; at 1 % nobody halts more than once, B fails still
    strict = operating_points(record, target=0.01)
    assert strict["A"]["knobs"] == {"kappa": 3} and strict["C"] is None


def _row(violation, deep, crash, mean_distance, min_distance, lost_step=-1):
    return {"violation": violation, "deep_violation": deep, "crash": crash,
            "mean_distance": mean_distance, "min_distance": min_distance,
            "estimate_lost_step": lost_step}


def test_point_statistics_worked_by_hand():
    """Four runs: 2 below s, 1 deep, 0 crashes, 1 halted; mean distances 1, 2, 3, 6
    (mean 3), minima 0.5, 0.5, 1, 2 (mean 1), one missing mean left out of nothing."""
    rows = [_row(True, True, False, 1.0, 0.5), _row(True, False, False, 2.0, 0.5, 40),
            _row(False, False, False, 3.0, 1.0), _row(False, False, False, 6.0, 2.0)]
    stats = point_statistics(rows)
    assert stats["runs"] == 4 and stats["estimates_lost"] == 1
    assert (stats["below_s"]["count"], stats["below_s"]["value"]) == (2, 0.5)
    assert (stats["deep_violation"]["count"], stats["crash"]["count"]) == (1, 0)
    assert (stats["below_s"]["low"], stats["below_s"]["high"]) == wilson_interval(2, 4)
    assert stats["mean_distance"]["value"] == pytest.approx(3.0)
    assert stats["mean_min_distance"]["value"] == pytest.approx(1.0)
    lo, hi = stats["mean_distance"]["low"], stats["mean_distance"]["high"]
    assert 1.0 <= lo < 3.0 < hi <= 6.0   # inside the range of the data, around the mean
