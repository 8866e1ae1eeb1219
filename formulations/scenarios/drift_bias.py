"""A plant whose systematic error drifts slowly: a triangle wave inside its bound.

The steering bias of the walking robot follows

    d_k = d̂ + d_max · tri(k / P + φ),   tri(t) = 4 |t − ⌊t + 1/2⌋| − 1 ∈ [−1, 1],

with period ``P`` steps and a phase ``φ`` uniform in ``[0, 1)`` drawn per run, so it
changes by exactly ``4 d_max / P`` per step and stays in ``[d̂ − d_max, d̂ + d_max]``:
the error a temperature-driven offset makes, which :class:`setnmpc.Drift` describes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from setnmpc import Ellipsoid, GaussianSet, Model
from setnmpc.errors import InvalidInputError
from setnmpc.validation import as_int

from .plant import Sensor, SimulatedPlant


def triangle_wave(steps: int, period: int, phase: float) -> np.ndarray:
    """``tri(k / P + φ)`` for ``k = 0 .. steps − 1``: a unit triangle wave in ``[−1, 1]``.

    Parameters
    ----------
    steps : int
        Number of samples.
    period : int
        ``P``, steps per period.
    phase : float
        ``φ`` in periods.

    Returns
    -------
    numpy.ndarray, shape (steps,)
        ``4 |t − ⌊t + 1/2⌋| − 1`` at ``t = k / P + φ``; consecutive samples differ by
        at most ``4 / P``.
    """
    t = np.arange(steps) / period + phase
    return 4.0 * np.abs(t - np.floor(t + 0.5)) - 1.0


class DriftPlant(SimulatedPlant):
    """:class:`~formulations.scenarios.plant.SimulatedPlant` with a drifting scalar bias.

    Parameters
    ----------
    model, initial_set, noise_cov, bias_set, sensors, bias_jump
        As for :class:`~formulations.scenarios.plant.SimulatedPlant` (``bias_set`` a
        1-D ``E(d̂, d_max²)``).
    period : int
        ``P`` of the triangle wave, ``>= 2``.

    Notes
    -----
    The phase is drawn from ``numpy.random.default_rng([seed, 2])`` after the draws
    of :class:`SimulatedPlant` (whose jumping profile is replaced), so the noise of
    a seed is the same as in the other walking-robot plants.
    """

    def __init__(self, model: Model, initial_set: GaussianSet, noise_cov: object,
                 bias_set: Ellipsoid, sensors: Sequence[Sensor], bias_jump: tuple[int, int],
                 period: int) -> None:
        super().__init__(model, initial_set, noise_cov, bias_set, sensors, bias_jump)
        if bias_set.dim != 1:
            raise InvalidInputError(f"bias_set must be 1-D for a drifting bias, got dimension "
                                    f"{bias_set.dim}", argument="bias_set")
        self.period = as_int(period, "period", minimum=2)

    def reset(self, seed: int, steps: int) -> np.ndarray:
        """Draw the disturbances of :class:`SimulatedPlant`, then the drift's phase."""
        x0 = super().reset(seed, steps)
        phase = float(np.random.default_rng([seed, 2]).uniform(0.0, 1.0))
        amplitude = float(np.sqrt(self.bias_set.shape[0, 0]))
        wave = self.bias_set.center[0] + amplitude * triangle_wave(steps, self.period, phase)
        self._bias = wave.reshape(steps, 1)
        return x0
