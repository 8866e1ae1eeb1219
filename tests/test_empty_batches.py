"""An empty batch gives an empty result (issue 22, bad input: the rest)."""

import numpy as np
import pytest

from formulations import HalfPlane, Line, Polygon, Segment, Walls
from solvers.distance import approximate_distance_batch, exact_distance_batch

WALLS = {
    "halfplane": HalfPlane([0.0, 1.0], 0.0),
    "line": Line([1.0, 0.0], 0.0),
    "segment": Segment([0.0, 0.0], [1.0, 0.0]),
    "polygon": Polygon([[0, 0], [1, 0], [0, 1]]),
    "union": Walls([HalfPlane([0, 1], 0), Segment([0, 0], [1, 1])]),
    "3-d halfspace": HalfPlane([0.0, 0.0, 1.0], 0.0),
}


@pytest.mark.parametrize("name", sorted(WALLS))
@pytest.mark.parametrize("method", ["auto", "socp"])
def test_an_empty_batch_has_an_empty_exact_result(name, method):
    wall = WALLS[name]
    k = wall.dim
    res = exact_distance_batch(np.zeros((0, k)), np.zeros((0, k, k)), wall, method=method,
                               strict=True)
    assert len(res) == 0 and res.distances.shape == (0,)
    assert res.ellipsoid_points.shape == res.wall_points.shape == (0, k)
    assert res.status.shape == res.fallback.shape == (0,)


@pytest.mark.parametrize("name", sorted(WALLS))
@pytest.mark.parametrize("method", ["center", "ball", "sampled"])
def test_an_empty_batch_has_an_empty_approximate_result(name, method):
    wall = WALLS[name]
    k = wall.dim
    res = approximate_distance_batch(np.zeros((0, k)), np.zeros((0, k, k)), wall, method)
    assert res.distances.shape == (0,) and res.wall_points.shape == (0, k)


def test_an_empty_batch_still_checks_its_shapes():
    with pytest.raises(ValueError, match=r"shapes must have shape \(0, 2, 2\)"):
        exact_distance_batch(np.zeros((0, 2)), np.zeros((1, 2, 2)), WALLS["halfplane"])
