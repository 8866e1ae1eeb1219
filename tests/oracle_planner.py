"""An independent numpy oracle of the discrete planner on the walking robot along a wall.

Nothing here calls the library's prediction, fit, Minkowski sum, distance or reward:
it restates DESIGN section 1 for the paper's robot with numpy alone, so that a brute
force over every input sequence scored by it checks the planner, and not the planner
against itself (``PlanningProblem.evaluate`` predicts with the planner's own code).

- the dynamics ``a(x, u, w, d) = (x + T cos h + w_x, y + T sin h + w_y, h + w_φ)``,
  ``h = φ + u + d``, and their Jacobians in closed form;
- the prediction: the centre and the two ends ``±s_i v_i`` of every principal
  semi-axis of the joint ellipsoid ``E((c, d̂), blkdiag(X, D))`` (one point per
  semi-axis, the planning problems' default), the value-and-Jacobian least-squares
  fit ``Σ_j ‖a(z_j) − b − F (z_j − ẑ)‖² / σ² + ω² Σ_j ‖F − ∂a/∂z(z_j)‖²_F`` (``σ`` the
  largest semi-axis) solved as a dense least-squares problem, ``C⁺ = A C Aᵀ + C_w``
  and the trace-optimal outer sum ``X⁺ = (1 + 1/p) A X Aᵀ + (1 + p) B_d D B_dᵀ``,
  ``p = √tr X₁ / √tr X₂``;
- the wall-following reward (the graded or flat penalty, the heading cap, the κσ
  margin and the penetration depth) with the closed-form distance of an ellipsoid to
  the half-plane ``y ≤ 0``: ``max(0, c_y − √X_yy)``.

Every set of the tests here is full-rank, so no semi-axis has zero length (the
library drops such points; this oracle does not need to).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Robot:
    """The walking robot's model data: step length, noise and bias bound."""

    step_size: float
    noise_cov: np.ndarray
    bias_center: float
    bias_var: float


@dataclass(frozen=True)
class Reward:
    """The wall-following reward's parameters (the wall is ``y ≤ 0``)."""

    safety_distance: float
    alpha: float
    penalty: str
    penalty_value: float
    heading_cap: float | None
    use: str
    kappa: float


def dynamics(z: np.ndarray, u: float, step_size: float) -> tuple[np.ndarray, np.ndarray]:
    """``a(x, u, 0, d)`` at ``z = (x, y, φ, d)`` and its Jacobian ``∂a/∂(x, d)``, (3, 4)."""
    h = z[2] + u + z[3]
    value = np.array([z[0] + step_size * np.cos(h), z[1] + step_size * np.sin(h), h])
    ds, dc = -step_size * np.sin(h), step_size * np.cos(h)
    jac = np.array([[1.0, 0.0, ds, ds], [0.0, 1.0, dc, dc], [0.0, 0.0, 1.0, 1.0]])
    return value, jac


def trace_sum(x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """Trace-optimal outer Minkowski sum of two shapes (exact when one is zero)."""
    t1, t2 = np.sqrt(np.trace(x1)), np.sqrt(np.trace(x2))
    if t1 == 0.0 or t2 == 0.0:
        return x1 + x2
    p = t1 / t2
    return (1.0 + 1.0 / p) * x1 + (1.0 + p) * x2


def fit(center: np.ndarray, shape: np.ndarray, u: float, robot: Robot, weight: float = 1.0
        ) -> tuple[np.ndarray, np.ndarray, float]:
    """The value-and-Jacobian fit ``a ≈ b + F (z − ẑ)`` over the joint ellipsoid:
    ``b`` (3,), ``F`` (3, 4) and the largest residual ``max_j ‖a(z_j) − b − F (z_j − ẑ)‖``."""
    z_c = np.append(center, robot.bias_center)
    joint = np.zeros((4, 4))
    joint[:3, :3], joint[3, 3] = shape, robot.bias_var
    val, vec = np.linalg.eigh(joint)
    semi = np.sqrt(np.clip(val, 0.0, None))
    assert np.all(semi > 0.0), "the oracle needs full-rank sets"
    points = [z_c] + [z_c + sign * semi[i] * vec[:, i] for i in range(4) for sign in (1, -1)]
    evals = [dynamics(z, u, robot.step_size) for z in points]
    sigma = semi.max()
    # unknowns per output row r: (b_r, F_r1..F_r4); value rows / σ, then ω-weighted
    # Jacobian rows, one per point and column
    rows, rhs = [], []
    for z, (value, _) in zip(points, evals, strict=True):
        rows.append(np.concatenate([[1.0], z - z_c]) / sigma)
        rhs.append(value / sigma)
    for _, jac in evals:
        for col in range(4):
            row = np.zeros(5)
            row[1 + col] = weight
            rows.append(row)
            rhs.append(weight * jac[:, col])
    theta, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    b, fitted = theta[0], theta[1:].T
    residual = max(float(np.linalg.norm(value - b - fitted @ (z - z_c)))
                   for z, (value, _) in zip(points, evals, strict=True))
    return b, fitted, residual


def predict(center: np.ndarray, shape: np.ndarray, cov: np.ndarray, u: float, robot: Robot,
            weight: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One prediction step of the set ``(E(center, shape), cov)`` under input ``u``."""
    b, fitted, _ = fit(center, shape, u, robot, weight)
    a_mat, b_d = fitted[:, :3], fitted[:, 3:]
    cov_next = a_mat @ cov @ a_mat.T + robot.noise_cov      # B_w = ∂a/∂w = I
    shape_next = trace_sum(a_mat @ shape @ a_mat.T, robot.bias_var * (b_d @ b_d.T))
    return b, 0.5 * (shape_next + shape_next.T), 0.5 * (cov_next + cov_next.T)


def reward(center: np.ndarray, shape: np.ndarray, cov: np.ndarray, rw: Reward) -> float:
    """The wall-following reward of one set against the wall ``y ≤ 0``."""
    pos_x = np.zeros((2, 2)) if rw.use == "mean" else shape[:2, :2]
    if rw.kappa > 0:
        pos_x = trace_sum(pos_x, rw.kappa**2 * cov[:2, :2])
    spread = np.sqrt(max(pos_x[1, 1], 0.0))
    dist = max(0.0, center[1] - spread)
    depth = max(0.0, spread - center[1])
    dev = abs(center[2])
    excess = 0.0 if rw.heading_cap is None else max(dev - rw.heading_cap, 0.0)
    if dist < rw.safety_distance or excess > 0:
        if rw.penalty == "flat":
            dist = rw.penalty_value
        else:
            dist = rw.penalty_value + max(rw.safety_distance - dist, 0.0) + excess + depth
    return -(dist**2 + rw.alpha * dev)


def enumerate_values(center: np.ndarray, shape: np.ndarray, cov: np.ndarray,
                     inputs: np.ndarray, horizon: int, robot: Robot, rw: Reward
                     ) -> dict[tuple[int, ...], float]:
    """``V`` of every index sequence of length ``horizon``: the stage rewards of
    ``S_0..S_{N−1}`` plus the terminal (the same) reward of ``S_N``, each sequence's
    sets predicted from its prefix's."""
    values: dict[tuple[int, ...], float] = {}

    def grow(seq: tuple[int, ...], c: np.ndarray, x: np.ndarray, cv: np.ndarray,
             total: float) -> None:
        if len(seq) == horizon:
            values[seq] = total
            return
        for i, u in enumerate(inputs):
            nxt = predict(c, x, cv, float(u), robot)
            grow((*seq, i), *nxt, total + reward(*nxt, rw))

    grow((), center, shape, cov, reward(center, shape, cov, rw))
    return values
