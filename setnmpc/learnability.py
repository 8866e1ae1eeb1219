"""Which learned constants some measurement depends on (what :mod:`setnmpc.learning` needs).

A constant error is learnable only if it reaches a measurement: a measurement
parameter ``p`` directly (``∂h/∂p ≠ 0``), a constant of the dynamics through the
state (``∂a/∂e_c`` into ``x``, ``∂a/∂x`` along the steps, ``∂h/∂x`` out). The
dependence is read from the exact Jacobians at a few points near the prior's centre:
a structural zero is zero at all of them, so a constant that is reported as reaching
no measurement truly has no influence on any (a dependence that vanishes at those
points by accident is the only way to miss one, and it then errs towards accepting).
"""

from __future__ import annotations

import numpy as np

from .model import Model
from .structured_models import Layout

#: Points at which the Jacobians' sparsity is read.
SPARSITY_POINTS = 3


def unobserved_constants(dyn: Model, meas: Model, lay: Layout, x_center: np.ndarray,
                         nu: int) -> list[tuple[str, int]]:
    """The learned constant blocks no measurement depends on.

    Parameters
    ----------
    dyn, meas : Model
        The augmented models of ``setnmpc.structured_models`` (over ``(x, e_c, e_r)``
        and over ``(x, p)``).
    lay : Layout
        Where the blocks live.
    x_center : numpy.ndarray, shape (n,)
        Near where the Jacobians are read.
    nu : int
        The input's size.

    Returns
    -------
    list of (str, int)
        ``("errors", i)`` or ``("parameters", i)`` for each learned block with a
        component that reaches no measurement (``i`` counts the constants of that argument).
    """
    rng = np.random.default_rng(0)
    n, nd = lay.n, lay.n_dyn
    base = np.zeros(nd)
    base[:n] = x_center
    pts = base + 0.1 * (1.0 + np.abs(base)) * rng.standard_normal((SPARSITY_POINTS, nd))
    u = rng.standard_normal((SPARSITY_POINTS, nu))
    step = 0.1 * rng.standard_normal((SPARSITY_POINTS, lay.n_step))
    _, a_z, _, _ = dyn.evaluate_batch(pts, u, None, step)
    flows = np.any(a_z != 0.0, axis=0)                     # (nd, nd): row i depends on j
    mpts = np.zeros((SPARSITY_POINTS, n + lay.n_parameters))
    mpts[:, :n] = pts[:, :n]
    mpts[:, n:] = 0.1 * rng.standard_normal((SPARSITY_POINTS, lay.n_parameters))
    seen = np.zeros(n + lay.n_parameters, dtype=bool)
    for name in meas.measurement_names:
        _, h_z = meas.measure_batch(mpts, name)
        seen |= np.any(h_z != 0.0, axis=(0, 1))
    out: list[tuple[str, int]] = []
    counts = {"errors": 0, "parameters": 0}
    for block in lay.constants:
        arg = "parameters" if block.rows[0] >= nd else "errors"
        if block.learn:
            if arg == "parameters":
                reached = bool(np.all(seen[block.rows - nd + n]))
            else:
                reached = True
                for row in block.rows:          # every component must reach a measurement
                    reach = np.zeros(nd, dtype=bool)
                    reach[row] = True
                    for _ in range(nd):
                        reach = reach | np.any(flows[:, reach], axis=1)
                    reached = reached and bool(np.any(seen[:n][reach[:n]]))
            if not reached:
                out.append((arg, counts[arg]))
        counts[arg] += 1
    return out
