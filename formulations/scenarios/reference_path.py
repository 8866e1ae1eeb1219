"""A walking-robot path without a planner, for testing estimators on their own.

The true robot is steered by a simple law that sees the *true* state (so the path
does not depend on any estimate): it holds ``y_ref`` from the wall with the nearest
of the scenario's discrete inputs. The steering bias jumps to a new value inside its
bound every 40–120 steps. Filters run on such a path open-loop: same inputs, same
truth, whatever they estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setnmpc.errors import InvalidInputError

from .walking_robot import WalkingRobot


@dataclass(frozen=True)
class ReferencePath:
    """States, inputs, biases and measurements of one open-loop walking-robot run."""

    states: np.ndarray
    """``(K + 1, 3)`` true states ``x_0 .. x_K``."""
    inputs: np.ndarray
    """``(K,)`` the applied steering inputs."""
    biases: np.ndarray
    """``(K,)`` the true steering bias of each step (inside the bound)."""
    ranges: np.ndarray
    """``(K, L)`` the measured ranges after each step (every step; a filter uses the
    scheduled ones)."""


def reference_path(scenario: WalkingRobot, steps: int, seed: int, noisy: bool = True,
                   y_ref: float = 0.1) -> ReferencePath:
    """Simulate the true robot for ``steps`` steps under truth feedback.

    Parameters
    ----------
    scenario : WalkingRobot
        The walking-robot scenario (model, noise, bias bound, inputs, landmarks).
    steps : int
        Number of steps ``K``.
    seed : int
        Seed of everything random.
    noisy : bool
        With process and range noise and a start drawn from the initial set of
        densities; without (``False``) the start is a member mean (a point of the
        initial mean set) and nothing is random but the bias, so the truth must stay
        in the filter's mean set itself.
    y_ref : float
        The distance from the wall the steering law holds.

    Returns
    -------
    ReferencePath

    Notes
    -----
    The steering law picks the input nearest to ``−clip(8 (y − y_ref) + φ, ±0.07)``
    — a proportional law on the true cross-track error and heading.
    """
    if not isinstance(steps, int) or steps < 1:
        raise InvalidInputError(f"steps must be an integer >= 1, got {steps!r}", argument='steps')
    rng = np.random.default_rng(seed)
    initial = scenario.initial_set
    x = initial.sample(1, rng)[0] if noisy else initial.mean_set.sample(1, rng)[0]
    bound = float(np.sqrt(scenario.bias_set.shape[0, 0]))
    model, nw = scenario.model, scenario.model.nw
    states, inputs, biases, ranges = [x], [], [], []
    bias, next_jump = 0.0, 0
    for k in range(steps):
        if k >= next_jump:
            bias = float(scenario.bias_set.center[0] + rng.uniform(-bound, bound))
            next_jump = k + int(rng.integers(40, 121))
        wanted = -float(np.clip(8.0 * (x[1] - y_ref) + x[2], -0.07, 0.07))
        u = float(scenario.inputs[np.argmin(np.abs(scenario.inputs - wanted))])
        w = rng.multivariate_normal(np.zeros(nw), scenario.noise_cov) if noisy else np.zeros(nw)
        x = model.step(x, [u], w, [bias])
        z = model.measure(x, "ranges")
        if noisy:
            z = z + rng.multivariate_normal(np.zeros(z.size), scenario.measurement_noise_cov)
        states.append(x)
        inputs.append(u)
        biases.append(bias)
        ranges.append(z)
    return ReferencePath(np.array(states), np.array(inputs), np.array(biases), np.array(ranges))
