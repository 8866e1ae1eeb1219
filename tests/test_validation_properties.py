"""Property tests of the validation layer (hypothesis): scale-free PSD checks, integer indices.

Valid shapes are accepted at every scale from 1e-12 to 1e6; shapes pushed off PSD or
off symmetry by more than round-off (relative to their own scale) are refused at
every scale; no float is accepted where an index belongs.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import setnmpc as sn
from formulations import WallFollowingReward
from formulations.geometry import HalfPlane
from setnmpc.linearization import check_psd_batch
from setnmpc.validation import as_indices, as_int, as_psd

from .strategies import random_psd

SETTINGS = settings(derandomize=True, deadline=None, max_examples=60)
WALL = HalfPlane([0.0, 1.0], 0.0)


@st.composite
def scaled_psd(draw, max_dim: int = 5):
    """``(rng, X)``: a random PSD matrix of random rank, scaled by 10^[-12, 6]."""
    n = draw(st.integers(1, max_dim))
    rank = draw(st.integers(1, n))
    exponent = draw(st.floats(-12.0, 6.0))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return rng, random_psd(rng, n, rank) * 10.0**exponent


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    u = rng.standard_normal(n)
    return u / np.linalg.norm(u)


@SETTINGS
@given(scaled_psd())
def test_valid_psd_shapes_are_accepted_at_every_scale(case):
    _, x = case
    n = len(x)
    top = np.max(np.abs(x))
    out = as_psd(x, "shape")
    np.testing.assert_allclose(out, x, rtol=0, atol=1e-8 * top)
    e = sn.Ellipsoid(np.zeros(n), x)
    np.testing.assert_allclose(e.shape, x, rtol=0, atol=1e-8 * top)
    np.testing.assert_allclose(check_psd_batch(x[None], "shapes")[0], x, rtol=0,
                               atol=1e-8 * top)


@SETTINGS
@given(scaled_psd(), st.floats(1e-5, 1.0))
def test_a_clearly_negative_direction_is_refused_at_every_scale(case, depth):
    """``X − (uᵀXu + ε·max|X|) uuᵀ`` has ``uᵀX'u = −ε·max|X|``: not PSD at any scale."""
    rng, x = case
    u = _unit(rng, len(x))
    bad = x - (u @ x @ u + depth * np.max(np.abs(x))) * np.outer(u, u)
    bad = 0.5 * (bad + bad.T)
    with pytest.raises(sn.InvalidInputError, match="positive semi-definite"):
        as_psd(bad, "shape")
    with pytest.raises(ValueError, match="positive semi-definite"):
        sn.Ellipsoid(np.zeros(len(x)), bad)
    with pytest.raises(sn.BatchError) as info:
        check_psd_batch(np.stack([x, bad]), "shapes")
    assert info.value.batch_index == 1


@SETTINGS
@given(scaled_psd(), st.floats(1e-6, 1.0))
def test_a_clear_asymmetry_is_refused_at_every_scale(case, size):
    rng, x = case
    n = len(x)
    if n == 1:
        return
    e = rng.standard_normal((n, n))
    skew = e - e.T
    bad = x + size * np.max(np.abs(x)) * skew / np.max(np.abs(skew))
    with pytest.raises(sn.InvalidInputError, match="symmetric"):
        as_psd(bad, "shape")
    with pytest.raises(ValueError, match="symmetric"):
        sn.Ellipsoid(np.zeros(n), bad)


finite_floats = st.floats(-1e6, 1e6, allow_nan=False)


@SETTINGS
@given(st.lists(st.integers(0, 9), min_size=1, max_size=4, unique=True),
       st.integers(0, 3), finite_floats)
def test_a_float_among_indices_is_refused(indices, where, value):
    bad = list(indices)
    bad[where % len(bad)] = float(value)
    with pytest.raises(sn.InvalidTypeError, match="position_indices"):
        as_indices(bad, "position_indices")
    with pytest.raises(sn.InvalidTypeError, match="position_indices"):
        WallFollowingReward(wall=WALL, safety_distance=0.05, position_indices=tuple(bad),
                            heading_index=None)
    with pytest.raises(sn.InvalidTypeError):
        as_int(float(value), "step", minimum=1)


@SETTINGS
@given(st.lists(st.integers(0, 9), min_size=1, max_size=4, unique=True))
def test_integer_indices_are_kept_exactly(indices):
    assert as_indices(indices, "idx") == tuple(indices)
    assert as_indices(np.array(indices, dtype=np.int32), "idx") == tuple(indices)
    wall = HalfPlane(np.eye(len(indices))[-1], 0.0)  # a wall of as many dimensions
    reward = WallFollowingReward(wall=wall, safety_distance=0.05,
                                 position_indices=tuple(np.int64(i) for i in indices),
                                 heading_index=None)
    assert reward.position_indices == tuple(indices)
    assert all(type(i) is int for i in reward.position_indices)
