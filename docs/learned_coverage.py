"""Coverage of learned constants by Monte Carlo (issue 30): the committed 10⁴-run result.

The linear-Gaussian system of ``tests/test_learned_constants.py``:
``x⁺ = A x + B_d d + b u + w``, ``z = (x₁ + p₁ + p₂, x₁ + x₂) + v``, ``p`` in a box
(``p₁ − p₂`` unobservable), 15 steps with an update each. Two experiments:

* ``nominal`` (10⁴ runs): no bounded error (``d ≡ 0``, a point prior mean), box
  ``±1`` (never binding), ``learning_confidence`` 0.9 per step: the fraction of runs
  with the true ``p`` in the learned set at the last step must be ``0.9`` within its
  binomial error (the Gaussian part is exact: not below the level, not above it);
* ``bounded`` (2,000 runs): box ``±0.1``, a per-step ``|d| ≤ 0.05`` drawn at its
  bound with random signs, the truth's mean anywhere in the prior set,
  ``learning_confidence`` 0.99 over the run: the fraction of runs with ``p`` inside at
  *every* step must be ``≥ 0.99``; it is reported with the median ratio of the learned
  half-width along ``p₁ + p₂`` to its prior (what was learned).

Run: ``python docs/learned_coverage.py [--runs 10000]``; writes
``docs/results/learned-coverage.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np

import setnmpc as sn

OUT = Path(__file__).parent / "results" / "learned-coverage.json"
A = np.array([[1.0, 0.1], [0.0, 0.95]])
BD = np.array([0.0, 0.1])
BU = np.array([0.0, 0.1])
CW = 1e-4 * np.eye(2)
R = 0.02 ** 2 * np.eye(2)
C0 = 1e-3 * np.eye(2)
H = np.array([[1.0, 0.0], [1.0, 1.0]])
HP = np.array([[1.0, 1.0], [0.0, 0.0]])
STEPS = 15


def _model() -> sn.Model:
    x, u, w = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 2)
    d, p = ca.SX.sym("d", 1), ca.SX.sym("p", 2)
    dyn = ca.mtimes(ca.DM(A), x) + ca.DM(BD) * d + ca.DM(BU) * u + w
    return sn.Model(x, u, w, d, dyn, {"z": ca.vertcat(x[0] + p[0] + p[1], x[0] + x[1])}, p=p)


MODEL = _model()


def run(rng: np.random.Generator, half: float, d_max: float, prior: float,
        confidence: float, over: str) -> tuple[bool, bool, float]:
    """One run: (p inside at the last step, inside at every step, learned/prior width)."""
    init = sn.GaussianSet(sn.Ellipsoid(np.zeros(2), prior ** 2 * np.eye(2)), C0)
    filt = sn.StructuredSetFilter(
        MODEL, init, CW, sn.PerStep(sn.Ellipsoid([0.0], [[d_max ** 2]])), R,
        parameters=sn.Constant(sn.Box([0.0, 0.0], [half, half]), learn=True),
        learning_confidence=confidence, confidence_over=over)  # type: ignore[arg-type]
    p = rng.uniform(-0.1, 0.1, 2)
    x = init.mean_set.sample(1, rng)[0] + rng.multivariate_normal(np.zeros(2), C0)
    every = True
    for k in range(STEPS):
        u = 0.5 * np.sin(0.4 * k)
        d = d_max * rng.choice([-1.0, 1.0])
        x = A @ x + BD * d + BU * u + rng.multivariate_normal(np.zeros(2), CW)
        filt.predict([u])
        filt.update(H @ x + HP @ p + rng.multivariate_normal(np.zeros(2), R))
        inside = bool(filt.constant_set(0).contains(p, tol=1e-12))
        every = every and inside
    ps = filt.constant_set(0)
    s = np.array([1.0, 1.0])
    return inside, every, float((ps.support(s) - s @ ps.center) / (2 * half))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--bounded-runs", type=int, default=2_000)
    args = parser.parse_args()
    rng = np.random.default_rng(20261224)
    nominal = [run(rng, 1.0, 0.0, 0.0, 0.9, "step") for _ in range(args.runs)]
    bounded = [run(rng, 0.1, 0.05, 0.05, 0.99, "run") for _ in range(args.bounded_runs)]
    last = float(np.mean([r[0] for r in nominal]))
    record = {
        "command": f"python docs/learned_coverage.py --runs {args.runs}",
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                                 capture_output=True, text=True).stdout.strip(),
        "nominal": {"runs": args.runs, "level": 0.9, "over": "step",
                    "inside_last_step": last,
                    "binomial_sd": float(np.sqrt(0.9 * 0.1 / args.runs))},
        "bounded": {"runs": args.bounded_runs, "level": 0.99, "over": "run",
                    "inside_every_step": float(np.mean([r[1] for r in bounded])),
                    "median_learned_over_prior_width":
                        float(np.median([r[2] for r in bounded]))},
    }
    OUT.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
