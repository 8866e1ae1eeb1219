"""A plant whose sensor drifts: a bounded, slowly wandering bias on one measured value.

The lane scenario's lateral-position sensor reads ``Y + e_k + v``: the bias ``e``
starts anywhere in ``±e_max`` and moves as a random walk clipped to that bound, so
it neither averages out over time (what a Kalman filter assumes of its measurement
noise) nor leaves its bound (what the set filter's bounded measurement bias assumes).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from setnmpc import Ellipsoid, GaussianSet, Model
from setnmpc.validation import as_real

from .plant import Sensor, SimulatedPlant


class DriftingSensorPlant(SimulatedPlant):
    """:class:`~formulations.scenarios.plant.SimulatedPlant` whose first sensor value drifts.

    The lateral value of ``sensor_name`` reads ``Y + e_k + v``, with
    ``e_0 ~ U(−e_max, e_max)`` and ``e_{k+1} = clip(e_k + σ_e n_k, −e_max, e_max)``,
    ``n_k ~ N(0, 1)``.

    Parameters
    ----------
    model, initial_set, noise_cov, bias_set, sensors, bias_jump
        As for :class:`~formulations.scenarios.plant.SimulatedPlant`.
    bias_bound : float
        ``e_max``.
    bias_walk : float
        ``σ_e`` per step.
    sensor_name : str
        The sensor whose first value drifts.

    Raises
    ------
    InvalidInputError
        As :class:`~formulations.scenarios.plant.SimulatedPlant`, or if
        ``bias_bound`` or ``bias_walk`` is not a finite number ``>= 0`` (an
        :class:`~setnmpc.InvalidTypeError` for a non-number).

    Notes
    -----
    The drift is drawn from ``numpy.random.default_rng([seed, 24])``, so every
    other draw of a seed is that of the plant without drift.
    """

    def __init__(self, model: Model, initial_set: GaussianSet, noise_cov: object,
                 bias_set: Ellipsoid, sensors: Sequence[Sensor], bias_jump: tuple[int, int],
                 bias_bound: float, bias_walk: float, sensor_name: str = "lane") -> None:
        super().__init__(model, initial_set, noise_cov, bias_set, sensors, bias_jump)
        self.bias_bound = as_real(bias_bound, "bias_bound", minimum=0.0)
        self.bias_walk = as_real(bias_walk, "bias_walk", minimum=0.0)
        self.sensor_name = sensor_name
        self._drift = np.zeros(0)

    def reset(self, seed: int, steps: int) -> np.ndarray:
        """Draw the disturbances of :class:`SimulatedPlant` and the sensor drift.

        Parameters
        ----------
        seed : int
            Seed of the run.
        steps : int
            Number of steps.

        Returns
        -------
        numpy.ndarray, shape (nx,)
            The true start state.
        """
        x0 = super().reset(seed, steps)
        rng = np.random.default_rng([seed, 24])
        e = np.empty(steps)
        value = rng.uniform(-self.bias_bound, self.bias_bound)
        for k, step in enumerate(rng.standard_normal(steps)):
            e[k] = value
            value = float(np.clip(value + self.bias_walk * step, -self.bias_bound,
                                  self.bias_bound))
        self._drift = e
        return x0

    def sensor_bias(self, step: int) -> float:
        """The drift ``e_step`` added to the first value measured after step ``step``.

        Parameters
        ----------
        step : int
            Index into the run drawn by the last :meth:`reset` (below its ``steps``).

        Returns
        -------
        float
            The bias, within ``±bias_bound``.

        Raises
        ------
        InvalidInputError
            For a ``step`` as :meth:`SimulatedPlant.bias` refuses.
        """
        return float(self._drift[self._step_index(step)])

    def measurements(self, step: int) -> dict[str, np.ndarray]:
        """:meth:`SimulatedPlant.measurements` with the drift added to ``sensor_name``.

        Parameters
        ----------
        step : int
            Index of the step the plant has just applied.

        Returns
        -------
        dict of str to numpy.ndarray
            As :meth:`SimulatedPlant.measurements`, ``e_step`` added to the first
            value of ``sensor_name``.
        """
        out = super().measurements(step)
        if self.sensor_name in out:
            out[self.sensor_name] = out[self.sensor_name].copy()
            out[self.sensor_name][0] += self._drift[step]
        return out
