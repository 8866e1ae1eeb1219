"""Matplotlib helpers: draw mean sets (or 2-D projections of n-D ones) on axes.

Any set that can project itself on two coordinates and trace its 2-D boundary is
drawn: an :class:`~setnmpc.Ellipsoid` or a structured
:class:`~setnmpc.Ellipsotope` (whose boundary is traced exactly by its support
points), so a new set type needs no change here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidInputError, InvalidTypeError


def plot_ellipsoid(ax: Any, ellipsoid: Any, dims: tuple[int, int] = (0, 1),
                   num: int = 200, center: bool = False, **kwargs: Any) -> Any:
    """Draw the boundary of a mean set projected on coordinates ``dims``.

    The projection is exact (``E(P c, P X Pᵀ)`` for an ellipsoid, ``P M`` term by
    term for an ellipsotope), so the curve is the shadow of the n-D set on that
    plane: the set's own ``boundary()`` of the projection, its support points
    ``argmax_{m ∈ P M} n(θ)ᵀ m`` in angular order. A rank-1 projection is drawn as
    a segment and a point as a marker.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    ellipsoid : Ellipsoid or Ellipsotope
        Any dimension ≥ 2; any object with ``dim``, ``project(indices)`` and, for
        the 2-D projection, ``boundary(num)`` and ``center``.
    dims : (int, int)
        The two coordinates to show.
    num : int
        Boundary points.
    center : bool
        Also mark the centre.
    **kwargs
        Passed to ``ax.plot`` (colour, linestyle, label, ...).

    Returns
    -------
    list of matplotlib.lines.Line2D
    """
    if not all(hasattr(ellipsoid, name) for name in ("dim", "project", "boundary", "center")):
        raise InvalidTypeError("ellipsoid must be a set with dim, project() and boundary() "
                               f"(an Ellipsoid or an Ellipsotope), got {type(ellipsoid).__name__}",
                               argument='ellipsoid')
    if ellipsoid.dim < 2:
        raise InvalidInputError("ellipsoid must have dimension >= 2 to be drawn in a plane",
                                argument='ellipsoid')
    flat = ellipsoid.project(list(dims))
    pts = flat.boundary(num)
    pts = np.vstack([pts, pts[:1]])
    lines = ax.plot(pts[:, 0], pts[:, 1], **kwargs)
    if center:
        color = lines[0].get_color()
        lines += ax.plot(*flat.center, marker=".", color=color, linestyle="none")
    return lines
