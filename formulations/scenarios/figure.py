"""How the experiment figures draw a scenario: :class:`FigureStyle`.

A scenario may carry a ``figure`` field; the plots of ``solvers.experiments`` read
it (units, labels and view of the position plane) and fall back to the defaults.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FigureStyle:
    """How the experiment figures draw a scenario (units and view of the position plane).

    Attributes
    ----------
    position_scale : (float, float)
        Factors applied to the two drawn position coordinates (e.g. metres to cm).
    position_labels : (str, str)
        Axis labels, units included.
    bias_scale : float
        Factor applied to the systematic error in the bias panel.
    bias_label : str
        Label of the bias panel's axis, units included.
    view : ((float, float), (float, float)) or None
        Fixed limits ``((x_lo, x_hi), (y_lo, y_hi))`` in model units; ``None`` fits
        the trajectories.
    equal_aspect : bool
        Draw the position plane to scale (one metre the same length on both axes),
        as a map of a room should be; requires ``position_scale`` equal on both axes.
    """

    position_scale: tuple[float, float] = (1.0, 1.0)
    position_labels: tuple[str, str] = ("x [m]", "y [m]")
    bias_scale: float = 1.0
    bias_label: str = "systematic error d"
    view: tuple[tuple[float, float], tuple[float, float]] | None = None
    equal_aspect: bool = False
