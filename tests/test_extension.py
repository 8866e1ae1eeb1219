"""Extension points by capability: user walls and user distance backends.

After cvxpy's custom-solver test: a user's wall type works through
``exact_distance(..., method="auto")`` and the planners as soon as it declares what
it provides (:attr:`formulations.Wall.capabilities`), and a user's backend is ranked
by ``"auto"`` with the built-in ones, or passed as an instance. The references are
independent of the code under test: dense boundary sampling with a hand-written
projection, and the built-in wall of the same set.
"""

from __future__ import annotations

import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane, Polygon, Wall
from formulations.planning import PlanningProblem
from formulations.rewards import WallFollowingReward
from formulations.scenarios import paper_scenario
from solvers import ContinuousPlanner, DiscreteMaxMinPlanner
from solvers.distance import (
    DistanceBackend,
    approximate_distance,
    backend_names,
    exact_backends_for,
    exact_distance,
    exact_distance_batch,
    register_backend,
)
from solvers.distance._backends import _REGISTRY, RawResult


class Box(Wall):
    """A user's axis-aligned box ``{lo ≤ y ≤ hi}``: inequalities, projection, support."""

    def __init__(self, lo, hi):
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.dim = self.lo.size

    @property
    def inequalities(self):
        eye = np.eye(self.dim)
        return np.vstack([eye, -eye]), np.concatenate([self.hi, -self.lo])

    def project(self, points):
        return np.clip(np.asarray(points, dtype=float), self.lo, self.hi)

    def min_dot(self, directions):
        a = np.asarray(directions, dtype=float)
        val = np.minimum(a * self.lo, a * self.hi).sum(axis=-1)
        return val


class Disc(Wall):
    """A user's round obstacle ``{‖y − p‖ ≤ r}``: not polyhedral; capability ``"disc"``."""

    capabilities = frozenset({"disc"})

    def __init__(self, center, radius):
        self.center, self.radius, self.dim = np.asarray(center, dtype=float), float(radius), 2

    def project(self, points):
        p = np.asarray(points, dtype=float)
        off = p - self.center
        norm = np.linalg.norm(off, axis=-1, keepdims=True)
        return np.where(norm > self.radius, self.center + off * self.radius / np.maximum(
            norm, 1e-300), p)

    def min_dot(self, directions):
        a = np.asarray(directions, dtype=float)
        return a @ self.center - self.radius * np.linalg.norm(a, axis=-1)


class DiscBackend(DistanceBackend):
    """``d(E, disc) = max(0, d(E, p) − r)``, with ``d(E, p)`` from a bisection on μ.

    The nearest point of ``E`` to ``p`` is ``c + X(X + μI)⁻¹(p − c)`` for the μ ≥ 0
    putting it on the boundary (written out here, independent of the toolkit).
    """

    name = "user_disc"
    requires = frozenset({"disc"})
    cost = 5.0
    calls = 0

    def compute(self, batch, wall, **options):
        type(self).calls += 1
        n = len(batch.centers)
        d, x, y = np.empty(n), np.empty((n, 2)), np.empty((n, 2))
        for i in range(n):
            c, shape = batch.centers[i], batch.shapes[i]
            r = wall.center - c
            inside = r @ np.linalg.pinv(shape) @ r <= 1.0 and np.allclose(
                shape @ np.linalg.pinv(shape) @ r, r)
            if inside:
                xi = wall.center.copy()
            else:
                lo, hi = 0.0, 1e6
                for _ in range(200):
                    mu = 0.5 * (lo + hi)
                    v = np.linalg.solve(shape + mu * np.eye(2), r)
                    if v @ shape @ v > 1.0:
                        lo = mu
                    else:
                        hi = mu
                xi = c + shape @ np.linalg.solve(shape + hi * np.eye(2), r)
            gap = np.linalg.norm(wall.center - xi)
            d[i] = max(0.0, gap - wall.radius)
            x[i], y[i] = xi, wall.project(xi)
        return RawResult(d, x, y, np.full(n, "optimal", dtype=object))


@pytest.fixture
def disc_backend():
    register_backend(DiscBackend)
    yield DiscBackend
    _REGISTRY.pop(DiscBackend.name)


def sampled_distance(center, shape, wall, n=200_000):
    """Dense boundary sampling with the wall's own projection (≥ the exact value)."""
    val, vec = np.linalg.eigh(shape)
    root = vec * np.sqrt(np.clip(val, 0.0, None))
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    pts = center + np.column_stack([np.cos(t), np.sin(t)]) @ root.T
    return float(np.min(np.linalg.norm(pts - wall.project(pts), axis=1)))


ELLIPSE = sn.Ellipsoid([0.3, 2.4], [[0.5, 0.2], [0.2, 0.3]])


def test_a_user_wall_with_inequalities_gets_the_exact_methods():
    box = Box([-1.0, -1.0], [1.0, 1.0])
    assert box.capabilities == {"inequalities"}
    assert exact_backends_for(box) == ["edges", "dual", "socp"]
    ref = sampled_distance(ELLIPSE.center, ELLIPSE.shape, box)
    for method in ("auto", "edges", "dual", "socp"):
        assert exact_distance(ELLIPSE, box, method=method) == pytest.approx(ref, abs=1e-6)
    # the same set as a built-in polygon, through the same "auto"
    square = Polygon([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    assert exact_distance(ELLIPSE, box) == pytest.approx(exact_distance(ELLIPSE, square),
                                                         rel=1e-12)


def test_a_3d_user_wall_gets_the_socp():
    box = Box([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0])
    assert exact_backends_for(box) == ["socp"]
    e = sn.Ellipsoid([2.0, 2.0, 0.5], np.diag([0.2, 0.1, 0.05]))
    ref = exact_distance(e, Polygon.from_inequalities(*box.inequalities), method="socp")
    assert exact_distance(e, box) == pytest.approx(ref, rel=1e-7)
    # an independent lower bound: along the direction between the closest pair
    res = exact_distance(e, box, full_output=True)
    x, y = res.ellipsoid_points[0], res.wall_points[0]
    a = (y - x) / np.linalg.norm(y - x)
    lower = box.min_dot(a) - a @ e.center - np.sqrt(a @ e.shape @ a)
    assert lower == pytest.approx(res.distances[0], rel=1e-6)


def test_a_wall_without_capabilities_is_refused_clearly_and_approximated():
    class Blob(Disc):
        capabilities = frozenset()

    blob = Blob([0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match=r"no installed exact method accepts.*capabilities"):
        exact_distance(ELLIPSE, blob)
    assert approximate_distance(ELLIPSE, blob, "sampled", num_samples=4096) == pytest.approx(
        sampled_distance(ELLIPSE.center, ELLIPSE.shape, blob), abs=1e-5)


def test_a_registered_user_backend_is_ranked_by_auto(disc_backend):
    disc = Disc([0.0, 0.0], 1.0)
    assert "user_disc" in backend_names(exact=True)
    assert exact_backends_for(disc) == ["user_disc"]
    got = exact_distance(ELLIPSE, disc, full_output=True)
    assert got.method == "user_disc"
    assert got.distances[0] == pytest.approx(
        sampled_distance(ELLIPSE.center, ELLIPSE.shape, disc), abs=1e-6)


def test_a_cheaper_user_backend_wins_auto_over_a_built_in():
    class FastPlane(DistanceBackend):
        name = "user_fast_plane"
        requires = frozenset({"halfspace"})
        cost = 0.5

        def compute(self, batch, wall, **options):
            n = wall.normal
            sigma = np.sqrt(np.einsum("i,bij,j->b", n, batch.shapes, n))
            d = np.maximum(batch.centers @ n - wall.offset - sigma, 0.0)
            return RawResult(d, batch.centers.copy(), wall.project(batch.centers),
                             np.full(len(d), "optimal", dtype=object))

    register_backend(FastPlane)
    try:
        wall = HalfPlane([0.0, -1.0], 0.0)
        assert exact_backends_for(wall)[0] == "user_fast_plane"
        res = exact_distance(ELLIPSE, wall, full_output=True)
        assert res.method == "user_fast_plane"
        # the scalar fast path steps aside, the value is still the closed form's
        assert exact_distance(ELLIPSE, wall) == pytest.approx(
            exact_distance(ELLIPSE, wall, method="closed_form"), rel=1e-12)
    finally:
        _REGISTRY.pop("user_fast_plane")
    assert exact_backends_for(HalfPlane([0.0, -1.0], 0.0))[0] == "closed_form"


def test_a_backend_instance_needs_no_registration():
    disc = Disc([0.0, 0.0], 1.0)
    before = DiscBackend.calls
    d = exact_distance_batch(np.array([ELLIPSE.center]), np.array([ELLIPSE.shape]), disc,
                             method=DiscBackend()).distances[0]
    assert DiscBackend.calls == before + 1
    assert d == pytest.approx(sampled_distance(ELLIPSE.center, ELLIPSE.shape, disc), abs=1e-6)
    with pytest.raises(TypeError, match="method must be a method name or a DistanceBackend"):
        exact_distance(ELLIPSE, disc, method=3)
    with pytest.raises(TypeError, match="DistanceBackend subclass"):
        register_backend(object)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="reserved"):
        register_backend(type("Auto", (DiscBackend,), {"name": "auto"}))


def problem(wall, horizon=2):
    sc = paper_scenario()
    reward = WallFollowingReward(wall=wall, safety_distance=0.05, alpha=2e-3)
    return PlanningProblem(model=sc.model, noise_cov=sc.noise_cov, bias_set=sc.bias_set,
                           horizon=horizon, stage_reward=reward, inputs=sc.inputs,
                           input_bounds=(np.array([-0.07]), np.array([0.07])))


def start(y):
    sc = paper_scenario()
    return sn.GaussianSet(sn.Ellipsoid([0.0, y, 0.0], sc.initial_set.mean_set.shape),
                          sc.initial_set.cov)


def test_the_discrete_planner_plans_around_a_user_wall():
    """A user box below the robot plans as the same built-in polygon does."""
    box = Box([-5.0, -1.0], [5.0, 0.0])
    block = Polygon([[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]])
    state = start(0.08)
    ref = DiscreteMaxMinPlanner(distance="auto").solve(problem(block, 3), state)
    plan = DiscreteMaxMinPlanner(distance="auto").solve(problem(box, 3), state)
    assert plan.status == ref.status == "optimal"
    np.testing.assert_array_equal(plan.indices, ref.indices)
    assert plan.value == pytest.approx(ref.value, rel=1e-9)


def test_the_discrete_planner_uses_a_registered_user_backend(disc_backend):
    disc = Disc([1.0, -0.6], 0.6)  # a round obstacle just below the path
    state = start(0.08)
    before = disc_backend.calls
    plan = DiscreteMaxMinPlanner(distance="auto").solve(problem(disc, 2), state)
    assert disc_backend.calls > before
    assert plan.status == "optimal"
    # the same plan and value from an unregistered backend instance
    again = DiscreteMaxMinPlanner(distance=DiscBackend()).solve(problem(disc, 2), state)
    np.testing.assert_array_equal(again.indices, plan.indices)
    assert again.value == pytest.approx(plan.value, rel=1e-12)


def test_the_continuous_planner_takes_a_user_wall_by_its_inequalities():
    box = Box([-5.0, -1.0], [5.0, 0.0])
    block = Polygon([[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]])
    planner = ContinuousPlanner()
    ref = planner.solve(problem(block), start(0.07))
    plan = planner.solve(problem(box), start(0.07))
    assert plan.status == ref.status == "locally_optimal"
    assert plan.value == pytest.approx(ref.value, rel=1e-6)
    with pytest.raises(ValueError, match=r"closed form .* or vertices"):
        planner.solve(problem(Disc([1.0, -0.6], 0.6)), start(0.07))
