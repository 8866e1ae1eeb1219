"""The plotting helper draws the true boundary of the projected ellipsoid."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

import setnmpc as sn
from setnmpc.plotting import plot_ellipsoid


def test_drawn_curve_is_the_projected_boundary():
    X = np.array([[2.0, 0.3, 0.1], [0.3, 1.0, 0.2], [0.1, 0.2, 0.5]])
    e = sn.Ellipsoid([1.0, 2.0, 3.0], X)
    fig, ax = plt.subplots()
    (line,) = plot_ellipsoid(ax, e, dims=(0, 2), color="k")
    pts = np.column_stack(line.get_data())
    sub = X[np.ix_([0, 2], [0, 2])]
    quad = np.einsum("ki,ij,kj->k", pts - [1.0, 3.0], np.linalg.inv(sub), pts - [1.0, 3.0])
    assert np.allclose(quad, 1.0)
    plt.close(fig)


def test_bad_input():
    fig, ax = plt.subplots()
    with pytest.raises(TypeError, match="ellipsoid"):
        plot_ellipsoid(ax, np.eye(2))
    plt.close(fig)
