"""Input checks shared by the core: clear errors that name the argument.

Every public function validates what a user hands it with these helpers, so a bad
shape or a NaN is reported where it enters, never as a traceback from deep inside
numpy, CasADi or a solver.
"""

from __future__ import annotations

import numpy as np

#: Relative tolerance under which a shape counts as symmetric / PSD up to round-off.
PSD_RTOL = 1e-8


def as_float_array(value: object, name: str) -> np.ndarray:
    """Convert ``value`` to a float array or raise ``TypeError`` naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be an array of numbers, got {type(value).__name__}") from err
    return arr


def check_finite(arr: np.ndarray, name: str) -> np.ndarray:
    """Raise ``ValueError`` if ``arr`` holds NaN or inf."""
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def as_vector(value: object, name: str, dim: int | None = None) -> np.ndarray:
    """Return a finite 1-D float vector (a scalar becomes length 1)."""
    arr = as_float_array(value, name)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector, got an array of shape {arr.shape}")
    if dim is not None and arr.size != dim:
        raise ValueError(f"{name} must have length {dim}, got {arr.size}")
    return check_finite(arr, name)


def as_matrix(value: object, name: str, rows: int | None = None,
              cols: int | None = None) -> np.ndarray:
    """Return a finite 2-D float matrix of the given size (``None`` = any)."""
    arr = as_float_array(value, name)
    if arr.ndim == 0 and rows in (None, 1) and cols in (None, 1):
        arr = arr.reshape(1, 1)
    if arr.ndim == 1 and cols == 1 and rows in (None, arr.size):
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a matrix, got an array of shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {arr.shape}")
    return check_finite(arr, name)


def as_psd(value: object, name: str, dim: int | None = None,
           rtol: float = PSD_RTOL) -> np.ndarray:
    """Return a symmetric positive semi-definite matrix.

    A matrix that is symmetric and PSD up to round-off (relative to its largest
    entry) is symmetrized and its tiny negative eigenvalues are clipped to zero.
    Anything further off raises ``ValueError``.
    """
    mat = as_matrix(value, name, dim, dim)
    if mat.shape[0] != mat.shape[1]:
        raise ValueError(f"{name} must be square, got shape {mat.shape}")
    # relative to the matrix's own scale: an absolute floor would pass anything small
    scale = float(np.max(np.abs(mat))) if mat.size else 0.0
    asym = float(np.max(np.abs(mat - mat.T))) if mat.size else 0.0
    if asym > rtol * scale:
        raise ValueError(f"{name} must be symmetric (largest asymmetry {asym:.3g})")
    mat = 0.5 * (mat + mat.T)
    if mat.size == 0:
        return mat
    eigval, eigvec = np.linalg.eigh(mat)
    if eigval[0] < -rtol * scale:
        raise ValueError(
            f"{name} must be positive semi-definite (smallest eigenvalue {eigval[0]:.3g})"
        )
    if eigval[0] < 0.0:
        eigval = np.clip(eigval, 0.0, None)
        mat = (eigvec * eigval) @ eigvec.T
        mat = 0.5 * (mat + mat.T)
    return mat


def as_positive(value: object, name: str) -> float:
    """Return a finite float > 0."""
    try:
        val = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be a number, got {type(value).__name__}") from err
    if not np.isfinite(val) or val <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {val!r}")
    return val


def as_rng(rng: object) -> np.random.Generator:
    """Accept a Generator, a seed or ``None``; never touch global numpy state."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, (int, np.integer)):
        return np.random.default_rng(rng)
    raise TypeError(f"rng must be a numpy Generator, an int seed or None, got {type(rng).__name__}")
