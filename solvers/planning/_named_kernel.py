"""CasADi functions with named inputs and outputs, mapped over rows and called by name.

Every function the planners build names its inputs and outputs (:func:`named`);
:class:`NamedKernel` evaluates one over a batch of rows (through
:class:`setnmpc.prediction.kernel_map.MappedKernel`) with the rows passed by input name and the
outputs returned by output name, so no caller depends on an argument's position.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from setnmpc.errors import InvalidInputError
from setnmpc.prediction.kernel_map import MappedKernel

from ._kernel_cache import compiled


def named(name: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> ca.Function:
    """A CasADi function with named inputs and outputs (called by name, not position)."""
    return ca.Function(name, list(inputs.values()), list(outputs.values()), list(inputs),
                       list(outputs))



class NamedKernel:
    """A CasADi function mapped over rows (:class:`MappedKernel`), called by name.

    Rows and shared values are passed by input name, outputs come back by output
    name; the shared inputs must be the function's trailing ones.
    """

    def __init__(self, function: ca.Function, shared: tuple[str, ...] = ()) -> None:
        names = list(function.name_in())
        self.rows = names[:len(names) - len(shared)]
        if names[len(self.rows):] != list(shared):
            raise InvalidInputError(f"the shared inputs {shared} must be the last inputs of "
                                    f"{function.name()} ({names})", argument="shared")
        self.shared = shared
        self.outputs = list(function.name_out())
        self.kernel = MappedKernel(function, shared=len(shared))

    def __call__(self, rows: dict[str, np.ndarray],
                 shared: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Every output of the function for every row, ``(B, numel)`` by name."""
        values = shared or {}
        outs = self.kernel([rows[name] for name in self.rows],
                           tuple(values[name] for name in self.shared))
        return dict(zip(self.outputs, outs, strict=True))


def prepared(fun: ca.Function, compile: bool | str, shared: tuple[str, ...] = ()
             ) -> tuple[NamedKernel, str, str | None]:
    """``fun`` compiled (or interpreted, with the reason) and mapped, called by name."""
    if compile:
        fun, path, reason = compiled(fun, force=compile == "force")
    else:
        path, reason = "interpreted", "interpreted path requested"
    return NamedKernel(fun, shared), path, reason
