"""Evaluate a kernel function over many rows, and factor the sets it needs.

:class:`MappedKernel` calls a CasADi function (compiled or interpreted) on ``B``
rows at once through a cached ``Function.map`` with preallocated buffers;
:class:`PackedKernel` does the same with every input and output addressed by its
name; :func:`factor` gives the principal axes the kernels take as inputs (CasADi
has no symbolic eigendecomposition, so each parent set is factored once in numpy).
The prediction (:mod:`setnmpc.prediction.compiled`) and the planner's level kernel
(``solvers.planning``) evaluate their functions through these.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from ..cache import Cache
from ..ellipsoid import RANK_RTOL

#: Mapped functions (one per padded batch size) each kernel keeps.
MAP_CACHE_SIZE = 32


class MappedKernel:
    """A kernel function evaluated over ``B`` rows through a cached ``Function.map``.

    Rows in, rows out (CasADi's column-major ``(dim, B)`` is numpy's ``(B, dim)``),
    written through ``Function.buffer``. Batch sizes are rounded up to
    :func:`coarse_size`; the padded input rows are preallocated per size and only
    the live rows are copied in, so a call costs a few microseconds beyond the C work.

    Parameters
    ----------
    function : casadi.Function
        A function of column-vector inputs.
    shared : int
        How many trailing inputs are the same for every row (not mapped).
    """

    def __init__(self, function: ca.Function, shared: int = 0) -> None:
        self.function = function
        self.shared = list(range(function.n_in() - shared, function.n_in()))
        self.in_dims = [function.numel_in(i) for i in range(function.n_in())]
        self.out_dims = [function.numel_out(i) for i in range(function.n_out())]
        self.sizes: Cache[tuple] = Cache("kernel maps per batch size", MAP_CACHE_SIZE)

    def __call__(self, rows: list[np.ndarray], shared: tuple[np.ndarray, ...] = ()
                 ) -> list[np.ndarray]:
        """Output ``i`` for every row, shape ``(B, numel_out(i))``.

        ``shared`` holds the values of the trailing non-mapped inputs (one copy each).
        """
        size = rows[0].shape[0]
        padded = coarse_size(size)
        outs = [np.empty((padded, dim)) for dim in self.out_dims]
        if size == 0:
            return outs
        # the lock of the size's entry guards its preallocated buffers
        buffer, evaluate, args, lock = self.sizes.get_or_build(padded, lambda: self._map(padded))
        with lock:
            for arg, row in zip(args, [*rows, *shared], strict=True):
                if arg.ndim == 1:
                    arg[:] = row
                else:
                    arg[:size] = row.reshape(size, -1)
            for i, out in enumerate(outs):
                buffer.set_res(i, out.data)
            evaluate()
        return [out[:size] for out in outs]

    def _map(self, padded: int) -> tuple:
        """The mapped function of ``padded`` rows, its buffer, input arrays and lock."""
        mapped = self.function.map(f"map{padded}", "serial", padded, self.shared, [])
        buffer, evaluate = mapped.buffer()
        args = [np.zeros(dim) if i in self.shared else np.zeros((padded, dim))
                for i, dim in enumerate(self.in_dims)]
        for i, arg in enumerate(args):
            buffer.set_arg(i, arg.data)  # type: ignore[call-arg]  # stubs: (i, a, size)
        return buffer, evaluate, args, threading.Lock()


def coarse_size(size: int) -> int:
    """Batch size a kernel map uses for ``size`` parents: ``2^j`` or ``3·2^(j−1)``.

    Pruned levels have sizes that change from plan to plan; a mapped function per
    size would be rebuilt constantly. On this grid (at most a third is padding) a
    few maps serve every level and stay cached.
    """
    if size <= 2:
        return size
    low = 1 << (size - 1).bit_length() - 1
    return low * 3 // 2 if size <= low * 3 // 2 else 2 * low


def factor(shapes: np.ndarray, extra: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Principal axes of ``B`` shapes for the kernels, as :func:`setnmpc.linearization.eig_batch`.

    ``extra`` holds eigenvalues of a second block (the bias shape) of the joint
    ellipsoid; the rank cut ``RANK_RTOL·λ_max`` is taken over both blocks.

    Returns
    -------
    axes : ndarray, shape (B, n·n)
        ``V`` flattened column by column (CasADi's order).
    semi : ndarray, shape (B, n)
    semi_extra : ndarray, shape (B, len(extra))
    """
    # the shapes are symmetric (the kernel symmetrizes; Ellipsoid validated the root)
    val, vec = np.linalg.eigh(shapes)
    val = np.maximum(val, 0.0)
    top = val[:, -1]
    if extra is not None and extra.size:
        top = np.maximum(top, extra.max())
    cut = RANK_RTOL * top[:, None]
    semi = np.sqrt(np.where(val > cut, val, 0.0))
    if extra is None:
        semi_extra = np.zeros((len(shapes), 0))
    else:
        semi_extra = np.sqrt(np.where(extra[None, :] > cut, extra[None, :], 0.0))
    bsz, n = semi.shape
    return np.swapaxes(vec, 1, 2).reshape(bsz, n * n), semi, semi_extra


class PackedKernel:
    """A kernel function called by name, its inputs and outputs packed into one vector each.

    One copy in and one buffer out per call (for small batches the per-argument
    bookkeeping of :class:`MappedKernel` costs more than the C work). Inputs and
    outputs are addressed by the names of ``function`` (``name_in``/``name_out``),
    never by position.

    Parameters
    ----------
    function : casadi.Function
        An SX function of column-vector inputs with named inputs and outputs.
    shared : sequence of str
        The inputs that are the same for every row (the others are mapped).
    """

    def __init__(self, function: ca.Function, shared: Sequence[str] = ()) -> None:
        names = function.name_in()
        self.rows = tuple(n for n in names if n not in shared)
        self.shared = tuple(n for n in names if n in shared)
        self.outputs = tuple(function.name_out())
        syms = {n: ca.SX.sym(n, function.numel_in(n)) for n in names}
        outs = function.call(syms)
        ins = [ca.vertcat(*(syms[n] for n in self.rows))]
        in_names = ["rows"]
        if self.shared:
            ins.append(ca.vertcat(*(syms[n] for n in self.shared)))
            in_names.append("shared")
        packed = ca.Function(f"{function.name()}_packed", ins,
                             [ca.densify(ca.vertcat(*(ca.vec(outs[n]) for n in self.outputs)))],
                             in_names, ["packed"])
        self.kernel = MappedKernel(packed, shared=1 if self.shared else 0)
        ends = np.cumsum([function.numel_out(n) for n in self.outputs]).tolist()
        self.slices = {n: slice(a, b)
                       for n, a, b in zip(self.outputs, [0, *ends[:-1]], ends, strict=True)}

    def __call__(self, rows: Mapping[str, np.ndarray],
                 shared: Mapping[str, np.ndarray] | None = None
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The packed output rows ``(B, Σ numel_out)`` and a view of each output by name.

        Parameters
        ----------
        rows : mapping of str to numpy.ndarray
            Every mapped input by name, ``B`` rows each (an array of shape ``(B, …)``).
        shared : mapping of str to numpy.ndarray, optional
            Every shared input by name.
        """
        bsz = rows[self.rows[0]].shape[0]
        packed = np.concatenate([rows[n].reshape(bsz, -1) for n in self.rows], axis=1)
        extra = (np.concatenate([np.ravel((shared or {})[n]) for n in self.shared]),) \
            if self.shared else ()
        out = self.kernel([packed], extra)[0]
        return out, {n: out[:, part] for n, part in self.slices.items()}
