"""Define a new model symbolically, predict its set of densities, check it by Monte Carlo.
=======================================================================================

A differential-drive robot (state ``(x, y, θ)``, inputs the wheel speeds
``(v_l, v_r)``) whose wheels turn at a systematically wrong speed: each wheel's
error lies in an unknown-but-bounded ellipsoid ``d ∈ E(0, D)`` (a few per cent of
the speed), and every state gets small Gaussian noise:

    v = (v_l + d_l + v_r + d_r) / 2,   ω = (v_r + d_r − v_l − d_l) / b,
    x⁺ = x + T v cos θ,   y⁺ = y + T v sin θ,   θ⁺ = θ + T ω   (+ w).

The dynamics are written once with CasADi symbols; :func:`setnmpc.predict` then
predicts the set of densities ``{N(m, C) : m ∈ E(c, X)}`` along a turn. The check:
sample means from the initial mean set and one constant bias each from its bound,
push them through the true (nonlinear, noise-free) dynamics and count how many lie
inside each predicted mean set.

Run ``python examples/define_model.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import casadi as ca
import numpy as np

import setnmpc as sn

STEP = 0.1
"""``T`` [s]."""
TRACK = 0.3
"""``b``, the distance between the wheels [m]."""


def differential_drive() -> sn.Model:
    """The differential-drive model with a bias on each wheel speed."""
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u", 2), ca.SX.sym("w", 3), ca.SX.sym("d", 2)
    left, right = u[0] + d[0], u[1] + d[1]
    speed, turn = (left + right) / 2, (right - left) / TRACK
    dynamics = ca.vertcat(x[0] + STEP * speed * ca.cos(x[2]) + w[0],
                          x[1] + STEP * speed * ca.sin(x[2]) + w[1],
                          x[2] + STEP * turn + w[2])
    return sn.Model(x, u, w, d, dynamics, name="differential drive")


def main(argv: list[str] | None = None) -> list[float]:
    """Predict, check and (with ``--out``) plot; returns the contained fraction per step."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for define_model.png")
    parser.add_argument("--quick", action="store_true", help="fewer steps and samples")
    args = parser.parse_args(argv)
    steps, samples = (6, 500) if args.quick else (15, 4000)

    model = differential_drive()
    wheels = np.array([0.9, 1.1])  # a left turn at about 1 m/s
    noise_cov = np.diag([1e-3, 1e-3, 2e-3]) ** 2
    bias_set = sn.Ellipsoid([0.0, 0.0], np.diag([0.05, 0.05]) ** 2)
    state = sn.GaussianSet(sn.Ellipsoid([0.0, 0.0, 0.0], np.diag([0.02, 0.02, 0.03]) ** 2),
                           np.diag([0.01, 0.01, 0.01]) ** 2)
    # inflate=True (the default) adds the bounded linearization error over each
    # predicted mean set, so the set stays an enclosure of the nonlinear truth;
    # inflate=False (the planner's setting) leaves it out.
    sets, plain = [state], [state]
    for _ in range(steps):
        sets.append(sn.predict(sets[-1], model, wheels, noise_cov, bias_set, points_per_axis=2,
                               inflate=True))
        plain.append(sn.predict(plain[-1], model, wheels, noise_cov, bias_set,
                                points_per_axis=2, inflate=False))

    rng = np.random.default_rng(0)
    means = state.mean_set.sample(samples, rng)
    biases = bias_set.sample(samples, rng)  # systematic: one constant error per sample
    fractions, plain_fractions = [], []
    for k in range(1, steps + 1):
        means = model.step_batch(means, wheels, None, biases)
        fractions.append(float(np.mean(sets[k].mean_set.contains(means, tol=1e-9))))
        plain_fractions.append(float(np.mean(plain[k].mean_set.contains(means, tol=1e-9))))

    print(f"{model.name}: {steps} steps, {samples} Monte Carlo (mean, bias) samples")
    print(f"{'k':>3}{'centre x [m]':>14}{'centre y [m]':>14}{'position semi-axes [mm]':>26}"
          f"{'θ half-width [°]':>18}{'inside':>9}{'(no inflation)':>16}")
    for k, (frac, plain_frac) in enumerate(zip(fractions, plain_fractions, strict=True),
                                           start=1):
        shape = sets[k].mean_set.shape
        semi = 1e3 * np.sqrt(np.clip(np.linalg.eigvalsh(shape[:2, :2]), 0, None))[::-1]
        print(f"{k:>3}{sets[k].center[0]:>14.3f}{sets[k].center[1]:>14.3f}"
              f"{semi[0]:>15.1f} × {semi[1]:<8.1f}{np.rad2deg(np.sqrt(shape[2, 2])):>18.2f}"
              f"{frac:>9.3f}{plain_frac:>16.3f}")
    print(f"smallest fraction of sampled means inside the predicted mean set: "
          f"{min(fractions):.3f} (without inflation {min(plain_fractions):.3f})")
    if args.out is not None:
        print(f"wrote {_plot(sets, means, args.out)}")
    return fractions


def _plot(sets: list[sn.GaussianSet], final_means: np.ndarray, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from setnmpc.plotting import plot_ellipsoid

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    for k, s in enumerate(sets):
        plot_ellipsoid(ax, s.mean_set, color="tab:blue", label="mean set E(c, X)" if k == 0
                       else None)
        plot_ellipsoid(ax, s.confidence_set(3.0), color="tab:gray", lw=0.6, ls="--",
                       label="mean set ⊕ 3σ" if k == 0 else None)
    ax.plot(*final_means[:, :2].T, ".", ms=1.5, color="tab:green",
            label="sampled means, last step")
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal",
           title="Differential drive with bounded wheel-speed bias")
    ax.legend(fontsize="small")
    path = out / "define_model.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


if __name__ == "__main__":
    main()
