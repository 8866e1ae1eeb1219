"""Check a scenario's pieces against each other before anything runs."""

from __future__ import annotations

from typing import Any

import numpy as np

from setnmpc.errors import InvalidInputError, InvalidTypeError

from ._protocols import Plant, Scenario


class DimensionMismatch(InvalidInputError):
    """Two pieces of a scenario disagree in a dimension.

    Each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    what : str
        The piece that disagrees (``"plant.model.nu"``, ``"sensor 'name' noise_cov shape"``, …).
    expected : int
        The dimension the scenario's model implies.
    got : int
        The dimension found.
    """

    def __init__(self, what: str, expected: object, got: object) -> None:
        self.what, self.expected, self.got = what, expected, got
        super().__init__(f"scenario dimensions disagree: {what} is {got}, the model implies "
                         f"{expected}")


def check_scenario(scenario: Any, settings: Any = None) -> Plant:
    """Check that model, plant, sensors, inputs and indices agree.

    Parameters
    ----------
    scenario : Scenario
        The scenario to check (any object of the :class:`Scenario` protocol).
    settings : ClosedLoopSettings, optional
        Passed to ``scenario.plant`` to build the plant that is checked.

    Returns
    -------
    Plant
        The fresh plant that was checked.

    Raises
    ------
    TypeError
        When ``scenario`` lacks a member of the :class:`Scenario` protocol, or its
        plant one of the :class:`Plant` protocol.
    DimensionMismatch
        Naming the first mismatch found.
    """
    if not isinstance(scenario, Scenario):
        missing = [m for m in ("name", "model", "wall", "safety_distance", "position_indices",
                               "heading_index", "controllers", "plant")
                   if not hasattr(scenario, m)]
        raise InvalidTypeError(f"{type(scenario).__name__} is not a Scenario: it has no "
                               f"{', '.join(missing)}", argument="scenario")
    model = scenario.model
    plant = scenario.plant(settings)
    if not isinstance(plant, Plant):
        raise InvalidTypeError(f"scenario.plant() returned {type(plant).__name__}, not a Plant "
                               "(model, reset, step, measurements, bias)", argument='scenario')
    for dim in ("nx", "nu", "nw", "nd"):
        if getattr(plant.model, dim) != getattr(model, dim):
            raise DimensionMismatch(f"plant.model.{dim}", getattr(model, dim),
                                    getattr(plant.model, dim))
    for name in ("initial_set", "bias_set"):
        piece = getattr(plant, name, None)
        want = model.nx if name == "initial_set" else model.nd
        if piece is not None and piece.dim != want:
            raise DimensionMismatch(f"plant.{name}.dim", want, piece.dim)
    idx = [int(i) for i in scenario.position_indices]
    if not idx or max(idx) >= model.nx or min(idx) < 0:
        raise DimensionMismatch("position_indices", f"indices in 0..{model.nx - 1}", idx)
    if scenario.heading_index is not None and not 0 <= scenario.heading_index < model.nx:
        raise DimensionMismatch("heading_index", f"an index in 0..{model.nx - 1}",
                                scenario.heading_index)
    for sensor in (*getattr(scenario, "sensors", ()), *getattr(plant, "sensors", ())):
        if sensor.name not in model.measurement_names:
            raise DimensionMismatch(f"sensor {sensor.name!r}",
                                    f"one of {list(model.measurement_names)}", "not a measurement")
        want = model.measurement_dim(sensor.name)
        if np.shape(sensor.noise_cov) != (want, want):
            raise DimensionMismatch(f"sensor {sensor.name!r} noise_cov shape", (want, want),
                                    np.shape(sensor.noise_cov))
    inputs = getattr(scenario, "inputs", None)
    if inputs is not None:
        arr = np.asarray(inputs, dtype=float)
        cols = 1 if arr.ndim == 1 else arr.shape[1]
        if cols != model.nu:
            raise DimensionMismatch("inputs (columns)", model.nu, cols)
    return plant
