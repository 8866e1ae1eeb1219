"""Evaluate a kernel function over many rows, and factor the sets it needs.

:class:`MappedKernel` calls a CasADi function (compiled or interpreted) on ``B``
rows at once through a cached ``Function.map`` with preallocated buffers;
:func:`factor` gives the principal axes the kernel takes as inputs (CasADi has no
symbolic eigendecomposition, so each parent set is factored once in numpy).
"""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np

from setnmpc.ellipsoid import RANK_RTOL


class MappedKernel:
    """A kernel function evaluated over ``B`` rows through a cached ``Function.map``.

    Rows in, rows out (CasADi's column-major ``(dim, B)`` is numpy's ``(B, dim)``),
    written through ``Function.buffer``. Batch sizes are rounded up to
    :func:`coarse_size`; the padded input rows are preallocated per size and only
    the live rows are copied in, so a call costs a few microseconds beyond the C work.
    """

    def __init__(self, function: ca.Function, shared: int = 0) -> None:
        self.function = function
        self.shared = list(range(function.n_in() - shared, function.n_in()))
        self.in_dims = [function.numel_in(i) for i in range(function.n_in())]
        self.out_dims = [function.numel_out(i) for i in range(function.n_out())]
        self.lock = threading.Lock()
        self.sizes: dict[int, tuple] = {}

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
        with self.lock:
            entry = self.sizes.get(padded)
            if entry is None:
                mapped = self.function.map(f"map{padded}", "serial", padded, self.shared, [])
                buffer, evaluate = mapped.buffer()
                args = [np.zeros(dim) if i in self.shared else np.zeros((padded, dim))
                        for i, dim in enumerate(self.in_dims)]
                for i, arg in enumerate(args):
                    buffer.set_arg(i, arg.data)  # type: ignore[call-arg]  # stubs: (i, a, size)
                entry = self.sizes[padded] = (buffer, evaluate, args)
            buffer, evaluate, args = entry
            for arg, row in zip(args, [*rows, *shared], strict=True):
                if arg.ndim == 1:
                    arg[:] = row
                else:
                    arg[:size] = row.reshape(size, -1)
            for i, out in enumerate(outs):
                buffer.set_res(i, out.data)
            evaluate()
        return [out[:size] for out in outs]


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
    val = np.clip(val, 0.0, None)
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
