"""A plant whose landmarks are not where the map says: a constant, bounded survey error.

Each landmark's true position is its surveyed (mapped) position plus an unknown
offset ``δ_i`` with ``‖δ_i‖ ≤ b``, drawn once per run and constant over it. The
controllers' model measures ranges to the surveyed positions; the plant measures
them to the true ones, so every range carries the systematic error

    e_i = ‖p − ℓ_i − δ_i‖ − ‖p − ℓ_i‖,   |e_i| ≤ ‖δ_i‖ ≤ b

(the triangle inequality: the bound holds exactly, not only to first order). The
error changes slowly with the geometry and never averages out over time, which
is what a Kalman filter assumes of its measurement noise.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from setnmpc import Ellipsoid, GaussianSet, Model
from setnmpc.validation import as_points, as_real

from .plant import Sensor, SimulatedPlant


class SurveyErrorPlant(SimulatedPlant):
    """:class:`~formulations.scenarios.plant.SimulatedPlant` with offset landmarks.

    Parameters
    ----------
    model, initial_set, noise_cov, bias_set, sensors, bias_jump, fixed_bias
        As for :class:`~formulations.scenarios.plant.SimulatedPlant`.
    landmarks : array_like, shape (L, 2)
        The surveyed landmark positions ``ℓ_i`` the model measures to.
    offset_bound : float
        ``b``: each true landmark lies within ``b`` of its surveyed position.
    sensor_name : str
        The sensor whose values are the stacked ranges to ``landmarks``.
    position_indices : (int, int)
        State coordinates of the position ``p``.

    Raises
    ------
    InvalidInputError
        As :class:`~formulations.scenarios.plant.SimulatedPlant`, or if ``landmarks``
        is not a non-empty list of finite ``(x, y)`` points or ``offset_bound`` not a
        finite number ``>= 0`` (an :class:`~setnmpc.InvalidTypeError` for a
        non-number or a ragged list).

    Notes
    -----
    The offsets are drawn from ``numpy.random.default_rng([seed, 1])``, uniformly
    in the disc of radius ``b`` (radius ``b √U``, angle uniform), so every other
    draw of a seed is the same as in the plant without survey error.
    """

    def __init__(self, model: Model, initial_set: GaussianSet, noise_cov: object,
                 bias_set: Ellipsoid, sensors: Sequence[Sensor], bias_jump: tuple[int, int],
                 landmarks: object, offset_bound: float, sensor_name: str = "ranges",
                 position_indices: tuple[int, int] = (0, 1), fixed_bias: object = None
                 ) -> None:
        super().__init__(model, initial_set, noise_cov, bias_set, sensors, bias_jump,
                         fixed_bias)
        marks = as_points(landmarks, "landmarks", 2)
        self.landmarks = marks
        self.offset_bound = as_real(offset_bound, "offset_bound", minimum=0.0)
        self.sensor_name = sensor_name
        self.position_indices = tuple(position_indices)
        self.offsets = np.zeros_like(marks)

    def reset(self, seed: int, steps: int) -> np.ndarray:
        """Draw the disturbances of :class:`SimulatedPlant`, then the landmark offsets."""
        x0 = super().reset(seed, steps)
        rng = np.random.default_rng([seed, 1])
        n = len(self.landmarks)
        radius = self.offset_bound * np.sqrt(rng.uniform(0.0, 1.0, n))
        angle = rng.uniform(0.0, 2.0 * np.pi, n)
        self.offsets = radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        return x0

    @property
    def true_landmarks(self) -> np.ndarray:
        """``ℓ_i + δ_i`` of the current run."""
        return self.landmarks + self.offsets

    def measurements(self, step: int) -> dict[str, np.ndarray]:
        """The plant's measurements with the ranges taken to the true landmarks."""
        out = super().measurements(step)
        if self.sensor_name in out:
            p = self._x[list(self.position_indices)]
            mapped = np.linalg.norm(p - self.landmarks, axis=1)
            true = np.linalg.norm(p - self.true_landmarks, axis=1)
            out[self.sensor_name] = out[self.sensor_name] + (true - mapped)
        return out
