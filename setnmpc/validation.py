"""Argument checks with clear errors that name the argument, for users and the library.

Every public function of setnmpc, formulations and solvers validates what a user
hands it with these helpers, so a bad shape or a NaN is reported where it enters,
never as a traceback from deep inside numpy, CasADi or a solver. They raise the
typed errors of ``setnmpc.errors`` (subclasses of ``ValueError``/``TypeError``)
with the argument's name as a field. A user writing a wall, a reward or a plant
checks its arguments the same way::

    from setnmpc.validation import as_matrix, as_vector
    normal = as_vector(normal, "normal", dim=2)      # InvalidInputError(argument="normal")
"""

from __future__ import annotations

import operator
from math import isfinite, sqrt

import numpy as np

from .errors import DimensionError, InvalidInputError, InvalidTypeError

__all__ = [
    "PSD_RTOL",
    "SMALL_DIM",
    "as_bool",
    "as_choice",
    "as_float_array",
    "as_indices",
    "as_int",
    "as_matrix",
    "as_points",
    "as_positive",
    "as_psd",
    "as_real",
    "as_rng",
    "as_vector",
    "check_finite",
    "small_definite",
]

#: Relative tolerance under which a shape counts as symmetric / PSD up to round-off.
PSD_RTOL = 1e-8


def as_float_array(value: object, name: str) -> np.ndarray:
    """Convert ``value`` to a float array, or raise :class:`~setnmpc.InvalidTypeError`.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).

    Returns
    -------
    numpy.ndarray
        ``np.asarray(value, dtype=float)`` (not checked for NaN; see :func:`check_finite`).

    Raises
    ------
    InvalidTypeError
        If ``value`` cannot be read as an array of numbers (a string, ``None``, a
        ragged nested list: rows of different lengths).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        ragged = "inhomogeneous" in str(err)
        got = ("a ragged nested sequence (rows of different lengths)" if ragged
               else type(value).__name__)
        raise InvalidTypeError(f"{name} must be an array of numbers, got {got}",
                               argument=name) from err
    return arr


def check_finite(arr: np.ndarray, name: str) -> np.ndarray:
    """Raise :class:`~setnmpc.InvalidInputError` if ``arr`` holds NaN or inf.

    Parameters
    ----------
    arr, name : numpy.ndarray, str
        A float array, and the argument's name (message and ``argument``).

    Returns
    -------
    numpy.ndarray
        ``arr`` itself.

    Raises
    ------
    InvalidInputError
        If an entry is NaN or infinite.
    """
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} contains NaN or inf", argument=name)
    return arr


def as_vector(value: object, name: str, dim: int | None = None) -> np.ndarray:
    """Return a finite 1-D float vector (a scalar becomes length 1).

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    dim : int, optional
        The required length.

    Returns
    -------
    numpy.ndarray, shape (dim,)

    Raises
    ------
    InvalidTypeError
        If ``value`` is not an array of numbers.
    DimensionError
        If it is not a vector or has another length.
    InvalidInputError
        If it holds NaN or inf.
    """
    arr = as_float_array(value, name)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise DimensionError(f"{name} must be a vector, got an array of shape {arr.shape}",
                             argument=name)
    if dim is not None and arr.size != dim:
        raise DimensionError(f"{name} must have length {dim}, got {arr.size}", argument=name)
    return check_finite(arr, name)


def as_matrix(value: object, name: str, rows: int | None = None,
              cols: int | None = None) -> np.ndarray:
    """Return a finite 2-D float matrix of the given size (``None`` = any).

    A scalar is a ``(1, 1)`` matrix and a vector a column where that size is asked for.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    rows, cols : int, optional
        The required size.

    Returns
    -------
    numpy.ndarray, shape (rows, cols)

    Raises
    ------
    InvalidTypeError
        If ``value`` is not an array of numbers.
    DimensionError
        If it is not a matrix of that size.
    InvalidInputError
        If it holds NaN or inf.
    """
    arr = as_float_array(value, name)
    if arr.ndim == 0 and rows in (None, 1) and cols in (None, 1):
        arr = arr.reshape(1, 1)
    if arr.ndim == 1 and cols == 1 and rows in (None, arr.size):
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise DimensionError(f"{name} must be a matrix, got an array of shape {arr.shape}",
                             argument=name)
    if rows is not None and arr.shape[0] != rows:
        raise DimensionError(f"{name} must have {rows} rows, got shape {arr.shape}",
                             argument=name)
    if cols is not None and arr.shape[1] != cols:
        raise DimensionError(f"{name} must have {cols} columns, got shape {arr.shape}",
                             argument=name)
    return check_finite(arr, name)


def as_points(value: object, name: str, dim: int | None = None) -> np.ndarray:
    """A non-empty list of finite points, one a row: shape ``(L, dim)`` with ``L >= 1``.

    Parameters
    ----------
    value, name : object, str
        What the caller passed (a sequence of points), and the argument's name.
    dim : int, optional
        The points' required dimension.

    Returns
    -------
    numpy.ndarray, shape (L, dim)

    Raises
    ------
    InvalidTypeError
        If ``value`` is not an array of numbers (a ragged nested list included).
    DimensionError
        If it is not a matrix of ``dim`` columns, or has no point.
    InvalidInputError
        If it holds NaN or inf.
    """
    arr = as_matrix(value, name, cols=dim)
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise DimensionError(f"{name} must hold at least one point, got shape {arr.shape}",
                             argument=name)
    return arr


#: Dimensions that :func:`small_definite` checks without an eigendecomposition.
SMALL_DIM = 3


def small_definite(shape: object, n: int) -> np.ndarray | None:
    """A small ``(n, n)`` shape accepted without an eigendecomposition, or ``None``.

    For ``n ≤ SMALL_DIM``: finite, symmetric to :data:`PSD_RTOL` (scale-aware, as
    :func:`as_psd`), and positive definite with margin on the block of rows that are
    not exactly zero — a Cholesky factorization of ``X_S − δI`` with
    ``δ = 1e-13 max|X|`` succeeds only when ``λ_min(X_S) > δ``, far above round-off,
    so :func:`as_psd` would not clip either. Returns the symmetrized matrix; for
    anything else (bad input, tiny or negative eigenvalues) ``None``, and the caller
    takes the general path, which raises the usual errors or clips round-off.

    Parameters
    ----------
    shape : object
        The candidate matrix.
    n : int
        Its required size.

    Returns
    -------
    numpy.ndarray or None
        The symmetrized ``(n, n)`` matrix, or ``None``.
    """
    try:
        x = np.asarray(shape, dtype=float)
    except (TypeError, ValueError):
        return None
    if x.shape != (n, n) or not 0 < n <= SMALL_DIM:
        return None
    flat = x.ravel().tolist()
    if not isfinite(sum(flat)):
        return None
    top = max(max(flat), -min(flat))
    delta = 1e-13 * top
    if n == 1:
        if not (flat[0] == 0.0 or flat[0] > delta):
            return None
        asym = 0.0
    elif n == 2:
        a, b, b2, d = flat
        asym = abs(b - b2)
        if asym > PSD_RTOL * top:
            return None
        if b == 0.0 and b2 == 0.0:
            ok = (a == 0.0 or a > delta) and (d == 0.0 or d > delta)
        else:
            off = 0.5 * (b + b2)
            ok = a > delta and (d - delta) - off * off / (a - delta) > 0.0
        if not ok:
            return None
    elif all(flat[::4]):  # n = 3, no zero row: Cholesky of X − δI, unrolled
        x00, x01, x02, x10, x11, x12, x20, x21, x22 = flat
        asym = max(abs(x01 - x10), abs(x02 - x20), abs(x12 - x21))
        if asym > PSD_RTOL * top:
            return None
        p0 = x00 - delta
        if not p0 > 0.0:
            return None
        l0 = sqrt(p0)
        l10, l20 = 0.5 * (x01 + x10) / l0, 0.5 * (x02 + x20) / l0
        p1 = x11 - delta - l10 * l10
        if not p1 > 0.0:
            return None
        l21 = (0.5 * (x12 + x21) - l20 * l10) / sqrt(p1)
        if not x22 - delta - l20 * l20 - l21 * l21 > 0.0:
            return None
    elif not _cholesky_with_margin(x.tolist(), n, top, delta):
        return None
    else:
        asym = max([abs(flat[i * n + j] - flat[j * n + i]) for i in range(1, n)
                    for j in range(i)], default=0.0)
    return (x.copy() if x is shape else x) if asym == 0.0 else 0.5 * (x + x.T)


def _cholesky_with_margin(rows: list[list[float]], n: int, top: float, delta: float) -> bool:
    """Symmetric to :data:`PSD_RTOL` and ``X_S − δI`` positive definite on the live rows."""
    if n > 1 and max([abs(rows[i][j] - rows[j][i]) for i in range(1, n)
                      for j in range(i)]) > PSD_RTOL * top:
        return False
    cols = list(zip(*rows, strict=True))
    live = [i for i in range(n) if any(rows[i]) or any(cols[i])]
    chol: list[list[float]] = []
    for a, i in enumerate(live):
        row: list[float] = []
        for b in range(a):
            j = live[b]
            row.append((0.5 * (rows[i][j] + rows[j][i])
                        - sum([row[k] * chol[b][k] for k in range(b)])) / chol[b][b])
        pivot = rows[i][i] - delta - sum([v * v for v in row])
        if not pivot > 0.0:
            return False
        row.append(sqrt(pivot))
        chol.append(row)
    return True


def as_psd(value: object, name: str, dim: int | None = None,
           rtol: float = PSD_RTOL) -> np.ndarray:
    """Return a symmetric positive semi-definite matrix.

    A matrix that is symmetric and PSD up to round-off (relative to its largest
    entry) is symmetrized and its tiny negative eigenvalues are clipped to zero.
    Anything further off raises :class:`~setnmpc.InvalidInputError` (a wrong size
    :class:`~setnmpc.DimensionError`).

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    dim : int, optional
        The required size ``(dim, dim)``.
    rtol : float
        The round-off tolerance of the symmetry and of negative eigenvalues,
        relative to the largest entry.

    Returns
    -------
    numpy.ndarray, shape (dim, dim)
        The symmetric PSD matrix.

    Raises
    ------
    InvalidTypeError
        If ``value`` is not an array of numbers.
    DimensionError
        If it is not a square matrix of that size.
    InvalidInputError
        If it holds NaN or inf, or is not symmetric PSD up to ``rtol``.
    """
    if dim is not None and rtol == PSD_RTOL:
        fast = small_definite(value, dim)
        if fast is not None:
            return fast
    mat = as_matrix(value, name, dim, dim)
    if mat.shape[0] != mat.shape[1]:
        raise DimensionError(f"{name} must be square, got shape {mat.shape}", argument=name)
    # relative to the matrix's own scale: an absolute floor would pass anything small
    scale = float(np.max(np.abs(mat))) if mat.size else 0.0
    asym = float(np.max(np.abs(mat - mat.T))) if mat.size else 0.0
    if asym > rtol * scale:
        raise InvalidInputError(f"{name} must be symmetric (largest asymmetry {asym:.3g})",
                                argument=name)
    mat = 0.5 * (mat + mat.T)
    if mat.size == 0:
        return mat
    eigval, eigvec = np.linalg.eigh(mat)
    if eigval[0] < -rtol * scale:
        raise InvalidInputError(
            f"{name} must be positive semi-definite (smallest eigenvalue {eigval[0]:.3g})",
            argument=name)
    if eigval[0] < 0.0:
        eigval = np.clip(eigval, 0.0, None)
        mat = (eigvec * eigval) @ eigvec.T
        mat = 0.5 * (mat + mat.T)
    return mat


def as_real(value: object, name: str, minimum: float | None = None,
            strict: bool = False) -> float:
    """A finite real number (``≥ minimum``, or ``> minimum`` with ``strict``).

    Python and numpy integers and floats only: a bool, a string, a complex number
    or an array is refused rather than converted.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    minimum : float, optional
        The lower bound.
    strict : bool
        Refuse the bound itself.

    Returns
    -------
    float

    Raises
    ------
    InvalidTypeError
        If ``value`` is not a real number.
    InvalidInputError
        If it is NaN, infinite or below the bound.
    """
    bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)):
        raise InvalidTypeError(f"{name} must be a real number{bound}, got {value!r}",
                               argument=name)
    val = float(value)
    if not np.isfinite(val) or (minimum is not None and (val < minimum or (
            strict and val == minimum))):
        raise InvalidInputError(f"{name} must be a finite number{bound}, got {value!r}",
                                argument=name)
    return val


def as_positive(value: object, name: str) -> float:
    """A finite real number ``> 0`` (:func:`as_real` with a strict bound at 0).

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).

    Returns
    -------
    float
    """
    return as_real(value, name, minimum=0.0, strict=True)


def as_bool(value: object, name: str) -> bool:
    """``value`` if it is a bool (Python or numpy); anything else is refused.

    A string such as ``"no"`` is truthy, so accepting it would silently mean yes.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).

    Returns
    -------
    bool

    Raises
    ------
    InvalidTypeError
        If ``value`` is not a bool.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidTypeError(f"{name} must be True or False, got {value!r}", argument=name)
    return bool(value)


def as_choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    choices : tuple of str
        The accepted values.

    Returns
    -------
    str

    Raises
    ------
    InvalidInputError
        Naming the argument and listing the choices.
    """
    if not isinstance(value, str) or value not in choices:
        raise InvalidInputError(f"{name} must be one of {list(choices)}, got {value!r}",
                                argument=name)
    return value


def as_rng(rng: object) -> np.random.Generator:
    """Accept a Generator, a seed or ``None``; never touch global numpy state.

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        A generator (used as it is) or the seed (``>= 0``, not a bool) of a new one.

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    InvalidInputError
        For a negative seed.
    InvalidTypeError
        For anything else (a bool included).
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, (bool, np.bool_)):
        if rng < 0:
            raise InvalidInputError(f"rng seed must be >= 0, got {rng}", argument="rng")
        return np.random.default_rng(int(rng))
    if rng is None:
        return np.random.default_rng()
    raise InvalidTypeError("rng must be a numpy Generator, an int seed or None, "
                           f"got {type(rng).__name__}", argument="rng")


def _bounds(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f" in {minimum}..{maximum}"
    if minimum is not None:
        return f" >= {minimum}"
    return "" if maximum is None else f" <= {maximum}"


def _integer(value: object) -> int | None:
    """``value`` as an int if it is a Python or numpy integer (not a bool), else ``None``."""
    if isinstance(value, (bool, np.bool_)):
        return None
    try:
        return operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        return None


def as_int(value: object, name: str, minimum: int | None = None,
           maximum: int | None = None) -> int:
    """An integer count or index: Python or numpy integers only, within bounds.

    Floats are refused even when integral (``1.0``), and so are bools: a float
    where an index or a count belongs is a mistake, and truncating it would
    silently use another value.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    minimum, maximum : int, optional
        The bounds (inclusive).

    Returns
    -------
    int

    Raises
    ------
    InvalidTypeError
        If ``value`` is not an integer.
    InvalidInputError
        If it lies outside ``minimum..maximum``.
    """
    message = f"{name} must be an integer{_bounds(minimum, maximum)}, got {value!r}"
    out = _integer(value)
    if out is None:
        raise InvalidTypeError(message, argument=name)
    if (minimum is not None and out < minimum) or (maximum is not None and out > maximum):
        raise InvalidInputError(message, argument=name)
    return out


def as_indices(value: object, name: str, size: int | None = None,
               distinct: bool = True) -> tuple[int, ...]:
    """A non-empty sequence of integer indices (each ``0..size − 1`` when ``size`` is given).

    Every entry must be an integer as in :func:`as_int`, so ``(0.7, 1.2)`` raises
    instead of becoming ``(0, 1)``.

    Parameters
    ----------
    value, name : object, str
        What the caller passed, and the argument's name (message and ``argument``).
    size : int, optional
        The length of what is indexed.
    distinct : bool
        Refuse repeated indices.

    Returns
    -------
    tuple of int

    Raises
    ------
    InvalidTypeError
        If ``value`` is not a sequence of integers.
    InvalidInputError
        If it is empty, an index is out of range or (with ``distinct``) repeated.
    """
    top = None if size is None else size - 1
    kind = "distinct non-negative integers" if distinct else "non-negative integers"
    below = "" if size is None else f" below {size}"
    message = f"{name} must be {kind}{below}, got {value!r}"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise InvalidTypeError(message, argument=name)
    items = (list(np.asarray(value, dtype=object).ravel()) if isinstance(value, np.ndarray)
             else list(value))  # type: ignore[call-overload]
    out = [_integer(i) for i in items]
    if any(i is None for i in out):
        raise InvalidTypeError(message, argument=name)
    if not out or any(i < 0 or (top is not None and i > top) for i in out):  # type: ignore[operator]
        raise InvalidInputError(message, argument=name)
    if distinct and len(set(out)) != len(out):
        raise InvalidInputError(message, argument=name)
    return tuple(out)  # type: ignore[arg-type]
