"""Former name of :mod:`setnmpc.validation` (kept so that older imports keep working)."""

from .validation import *  # noqa: F403
from .validation import (  # noqa: F401
    PSD_RTOL,
    SMALL_DIM,
    as_bool,
    as_choice,
    as_float_array,
    as_indices,
    as_int,
    as_matrix,
    as_points,
    as_positive,
    as_psd,
    as_real,
    as_rng,
    as_vector,
    check_finite,
    small_definite,
)
