"""A small prediction demo: a set of densities pushed through a linear system.

Used by ``setnmpc demo`` and by the README; prints the predicted sets and saves a
figure of the mean sets with their 3-σ enclosures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .densities import GaussianSet
from .ellipsoid import Ellipsoid
from .prediction import predict_linear


def run_demo(out: str | Path = "out/demo.png", steps: int = 6) -> list[GaussianSet]:
    """Predict a planar point mass with a bounded velocity bias ``steps`` steps ahead.

    ``x = (p_x, p_y, v_x, v_y)``, ``x⁺ = A x + B (u + w + d)`` with ``d`` in a ball
    of radius 0.05 (a miscalibrated actuator) and Gaussian ``w``.
    """
    from matplotlib.figure import Figure  # no pyplot: the caller's backend is left alone

    from .plotting import plot_ellipsoid

    dt = 0.5
    A = np.block([[np.eye(2), dt * np.eye(2)], [np.zeros((2, 2)), np.eye(2)]])
    B = np.vstack([0.5 * dt**2 * np.eye(2), dt * np.eye(2)])
    state = GaussianSet(Ellipsoid(np.array([0.0, 0.0, 1.0, 0.2]), 1e-4 * np.eye(4)),
                        1e-4 * np.eye(4))
    bias = Ellipsoid.ball(np.zeros(2), 0.05)
    noise = 0.02**2 * np.eye(2)
    sets = [state]
    for _ in range(steps):
        sets.append(predict_linear(sets[-1], A, B, np.array([0.0, 0.1]), B, noise, B, bias))

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for k, s in enumerate(sets):
        plot_ellipsoid(ax, s.mean_set, color="C0", label="mean set" if k == 0 else None)
        plot_ellipsoid(ax, s.confidence_set(3.0), color="C1", linestyle="--",
                       label="mean set ⊕ 3σ" if k == 0 else None)
        pos = s.mean_set.project([0, 1])
        print(f"step {k}: centre ({pos.center[0]:.3f}, {pos.center[1]:.3f}) m, "
              f"mean-set semi-axes {np.round(pos.semi_axes, 4).tolist()} m, "
              f"σ_pos {np.sqrt(np.diag(s.cov)[:2]).round(4).tolist()} m")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend()
    ax.set_title("Set-of-densities prediction of a biased point mass")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"figure written to {out}")
    return sets
