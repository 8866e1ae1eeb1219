"""The per-level kernel against the numpy path, and the planner on it against enumeration."""

import itertools
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane, Line, Polygon, Segment, Walls
from formulations.planning import PlanningProblem, ScheduledMeasurement
from formulations.rewards import WorstMemberReward
from solvers import DiscreteMaxMinPlanner
from solvers.distance import distance_function
from solvers.planning import _kernel_cache as kernel_cache
from solvers.planning._level_kernel import KernelUnavailable, level_kernel
from tests.planning_cases import random_start, robot_problem

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def kernel_cache_dir(tmp_path_factory):
    """A private kernel cache: the compiled path is built once for this module."""
    path = tmp_path_factory.mktemp("kernels")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SETNMPC_CACHE_DIR", str(path))
        yield path


def _level(rng, count=12):
    sets = [random_start(rng, near_wall=bool(i % 2)) for i in range(count)]
    c = np.array([s.center for s in sets])
    x = np.array([s.mean_set.shape for s in sets])
    cov = np.array([s.cov for s in sets])
    x[0] = np.diag([1e-4, 1e-4, 0.0])  # a singular shape: one zero semi-axis
    return c, x, cov


def _numpy_children(problem, c, x, cov, step):
    k = len(problem.inputs)
    rep = [np.repeat(a, k, axis=0) for a in (c, x, cov)]
    return problem.predict_step(*rep, np.tile(problem.inputs, (len(c), 1)), step)


MEAS = ScheduledMeasurement(step=1, name="ranges", noise_cov=np.eye(3) * 1e-4)
OPTIONS = [
    {},
    {"points_per_axis": 2},
    {"jacobian_weight": 0.0},
    {"measurements": (MEAS,)},
    {"measurements": (replace(MEAS, bias_shape=np.eye(3) * 4e-6),), "gain": "kalman"},
]
#: Options the kernel leaves to the batched path (setnmpc.remainder, the outer-aware gain).
BATCHED_ONLY = [
    {"inflate": True},
    {"measurements": (replace(MEAS, bias_shape=np.eye(3) * 4e-6),), "gain": "combined",
     "gain_weight": 0.5},
]


@pytest.mark.parametrize("options", BATCHED_ONLY)
def test_batched_only_options_fall_back_and_say_why(options):
    _sc, base = robot_problem(2)
    problem = replace(base, **options)
    with pytest.raises(KernelUnavailable, match="batched path"):
        level_kernel(problem, compile=False)
    plan = DiscreteMaxMinPlanner().solve(problem, _sc.initial_set)
    assert plan.stats["path"] == "batched"
    assert "batched path" in plan.stats["fallback_reason"]
    exhaustive = DiscreteMaxMinPlanner(kernel="batched").solve(problem, _sc.initial_set)
    assert plan.value == pytest.approx(exhaustive.value, rel=1e-12)


@pytest.mark.parametrize("options", OPTIONS)
def test_kernel_prediction_equals_predict_batch(options):
    _sc, base = robot_problem(3)
    problem = replace(base, **options)
    c, x, cov = _level(np.random.default_rng(len(options)))
    kernel = level_kernel(problem, compile=False)
    inputs = kernel.bind(problem)
    out = kernel.children(c, x, cov, kernel.factor(x, inputs), 1, inputs)
    ref = _numpy_children(problem, c, x, cov, 1)
    for got, want in zip(out[:3], ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.max(np.abs(want)))
    reward = problem.stage_reward.state_values(*ref, distance_function("auto"))
    np.testing.assert_allclose(out[3], reward, rtol=1e-9, atol=1e-12)


REWARDS = [
    {"penalty": "flat"},
    {"use": "mean", "kappa": 2.0},
    {"kappa": 1.0},
    {"heading_cap": None},
    {"wall": Line([0.0, 1.0], 0.0)},
    {"wall": Walls([HalfPlane([0.0, 1.0], 0.0), HalfPlane([0.0, -1.0], -0.4)])},
    {"wall": Segment([0.5, 0.0], [1.5, 0.02])},
    {"wall": Polygon([[0.2, -0.2], [1.8, -0.2], [1.8, 0.05], [0.2, 0.01]])},
]


@pytest.mark.parametrize("reward", REWARDS)
def test_symbolic_rewards_equal_the_batched_rewards(reward):
    _, problem = robot_problem(2, **reward)
    c, x, cov = _level(np.random.default_rng(3))
    kernel = level_kernel(problem, compile=False)
    assert kernel.has_rewards
    inputs = kernel.bind(problem)
    out = kernel.children(c, x, cov, kernel.factor(x, inputs), 1, inputs)
    want = problem.stage_reward.state_values(*out[:3], distance_function("auto"))
    np.testing.assert_allclose(out[3], want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(kernel.reward(c, x, cov),
                               problem.stage_reward.state_values(c, x, cov,
                                                                 distance_function("auto")),
                               rtol=1e-9, atol=1e-12)


def brute_force(problem, state):
    values = {seq: problem.evaluate(state, problem.inputs[list(seq)],
                                    distance=distance_function("auto"))
              for seq in itertools.product(range(len(problem.inputs)), repeat=problem.horizon)}
    best = max(values, key=values.get)
    return values[best], best


@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
def test_planner_equals_enumeration_on_both_kernel_paths(horizon, kernel_cache_dir):
    _, problem = robot_problem(horizon)
    rng = np.random.default_rng(40 + horizon)
    starts = [random_start(rng, near_wall=True), random_start(rng, near_wall=False)]
    for state in starts[:1] if horizon == 4 else starts:
        best, seq = brute_force(problem, state)
        for kernel in ("compiled", "interpreted"):
            plan = DiscreteMaxMinPlanner(kernel=kernel).solve(problem, state)
            assert plan.stats["path"] == kernel
            assert plan.value == pytest.approx(best, rel=1e-9, abs=1e-12)
            assert tuple(plan.indices) == seq
            assert plan.stats["exact_solves"] == plan.stats["nodes_evaluated"]
            assert plan.stats["approximate_evaluations"] == 0
            # the predicted sets along the plan are those of the numpy prediction
            ref = problem.predict_sequence(state, plan.inputs)
            for got, want in zip(plan.predicted, ref, strict=True):
                np.testing.assert_allclose(got.mean_set.shape, want.mean_set.shape,
                                           rtol=1e-9, atol=1e-15)


def test_auto_is_the_default_and_agrees_with_the_socp_planner():
    _, problem = robot_problem(2)
    state = random_start(np.random.default_rng(8))
    default = DiscreteMaxMinPlanner()
    assert default.distance == "auto"
    plan = default.solve(problem, state)
    socp = DiscreteMaxMinPlanner(distance="socp").solve(problem, state)
    assert socp.stats["path"].endswith("+batched")
    assert "distance='socp'" in socp.stats["fallback_reason"]
    assert plan.value == pytest.approx(socp.value, rel=1e-7, abs=1e-9)
    assert list(plan.indices) == list(socp.indices)


@pytest.mark.parametrize("wall", [Segment([-1.0, 0.0], [6.0, 0.0]),
                                  Polygon([[0.5, -0.3], [3.0, -0.3], [3.0, 0.02], [0.5, 0.0]]),
                                  Walls([Segment([0.0, 0.0], [2.0, 0.0]),
                                         HalfPlane([0.0, -1.0], -0.5)])])
def test_segment_and_polygon_walls_run_in_the_kernel(wall):
    _, problem = robot_problem(3, wall=wall)
    state = random_start(np.random.default_rng(9))
    plan = DiscreteMaxMinPlanner().solve(problem, state)
    assert plan.stats["path"] == "interpreted"
    best, seq = brute_force(problem, state)
    assert plan.value == pytest.approx(best, rel=1e-9, abs=1e-12)
    assert tuple(plan.indices) == seq


def test_rewards_without_a_symbolic_form_fall_back_with_the_reason():
    _, problem = robot_problem(2)
    state = random_start(np.random.default_rng(9))
    member = replace(problem, stage_reward=WorstMemberReward(
        member_reward=lambda means, cov: -means[:, 1] ** 2, state_sup=0.0))
    plan = DiscreteMaxMinPlanner().solve(member, state)
    assert plan.stats["path"] == "interpreted+batched"
    assert "WorstMemberReward" in plan.stats["fallback_reason"]
    best, _ = brute_force(member, state)
    assert plan.value == pytest.approx(best, rel=1e-9)


class _Square(ca.Callback):
    """x ↦ x² evaluated in Python: an MX operation with no SX form."""

    def __init__(self) -> None:
        ca.Callback.__init__(self)
        self.construct("square", {"enable_fd": True})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def eval(self, arg):
        return [arg[0] ** 2]


def test_a_model_the_compiler_cannot_take_runs_interpreted(kernel_cache_dir, capsys):
    # A Python callback inside the model: the kernel evaluates it, C cannot.
    x, u, w, d = (ca.MX.sym(n) for n in "xuwd")
    square = _Square()
    model = sn.Model(x, u, w, d, x + 0.1 * square(x) + u + w + d)
    problem = PlanningProblem(
        model=model, noise_cov=[[1e-4]], bias_set=sn.Ellipsoid([0.0], [[1e-4]]), horizon=2,
        stage_reward=WorstMemberReward(member_reward=lambda m, c: -m[:, 0] ** 2, state_sup=0.0),
        inputs=[-0.5, 0.0, 0.5])
    state = sn.GaussianSet(sn.Ellipsoid([1.0], [[1e-2]]), [[1e-3]])
    plan = DiscreteMaxMinPlanner(kernel="compiled").solve(problem, state)
    batched = DiscreteMaxMinPlanner(kernel="batched").solve(problem, state)
    assert plan.stats["path"] == "interpreted+batched"
    assert "compiling the planner kernel failed" in plan.stats["fallback_reason"]
    assert "setnmpc: compiling the planner kernel failed" in capsys.readouterr().err
    assert plan.value == pytest.approx(batched.value, rel=1e-9)
    assert batched.stats["path"] == "batched"


def test_no_compiler_runs_interpreted_with_one_notice(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("SETNMPC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(kernel_cache, "find_compiler", lambda: None)
    monkeypatch.setattr(kernel_cache, "_NOTICES", set())
    _, problem = robot_problem(2, kappa=0.5)
    state = random_start(np.random.default_rng(2))
    plan = DiscreteMaxMinPlanner(kernel="compiled").solve(problem, state)
    assert plan.stats["path"] == "interpreted"
    assert "no C compiler" in plan.stats["fallback_reason"]
    err = capsys.readouterr().err
    assert err.count("setnmpc:") == 1 and "no C compiler" in err
    assert not list(tmp_path.iterdir())


def test_a_second_process_loads_the_cached_library(kernel_cache_dir):
    script = (f"import numpy as np, sys; sys.path.insert(0, {str(ROOT)!r})\n"
              "from tests.planning_cases import robot_problem, random_start\n"
              "from solvers import DiscreteMaxMinPlanner\n"
              "_, p = robot_problem(3)\n"
              "plan = DiscreteMaxMinPlanner(kernel='compiled').solve(p, "
              "random_start(np.random.default_rng(1)))\n"
              "print(plan.stats['path'], plan.value)\n")
    env = {"SETNMPC_CACHE_DIR": str(kernel_cache_dir), "PATH": "/usr/bin:/bin"}
    runs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           env=env, cwd=ROOT, check=True) for _ in range(2)]
    libraries = list(kernel_cache_dir.glob("*.so"))
    assert libraries
    first, second = (r.stdout.split() for r in runs)
    assert first == second and first[0] == "compiled"
    assert all("setnmpc:" not in r.stderr for r in runs)


def test_a_moving_bias_bound_reuses_the_kernel():
    # An estimator (the EKF baseline) replaces the bias set every step.
    from solvers.planning import _level_kernel as lk

    _, problem = robot_problem(2)
    state = random_start(np.random.default_rng(12))
    planner = DiscreteMaxMinPlanner()
    kernels = set()
    for bias in (sn.Ellipsoid.point([0.001]), sn.Ellipsoid([-0.002], [[1e-6]]),
                 sn.Ellipsoid([0.0], [[4e-6]])):
        moved = replace(problem, bias_set=bias, noise_cov=problem.noise_cov * 2.0)
        plan = planner.solve(moved, state)
        kernels.add(id(lk.level_kernel(moved, compile=False)))
        ref = DiscreteMaxMinPlanner(kernel="batched").solve(moved, state)
        assert plan.value == pytest.approx(ref.value, rel=1e-9)
        assert list(plan.indices) == list(ref.indices)
    assert len(kernels) == 1
