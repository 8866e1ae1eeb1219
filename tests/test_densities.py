"""GaussianSet: members, samples and confidence sets checked by sampling."""

import numpy as np
import pytest

import setnmpc as sn


def make_set():
    return sn.GaussianSet(sn.Ellipsoid([1.0, 2.0], [[0.04, 0.01], [0.01, 0.02]]),
                          [[0.01, 0.0], [0.0, 0.0025]])


def test_member_samples_have_the_member_mean_and_common_covariance():
    s = make_set()
    rng = np.random.default_rng(0)
    mean = s.mean_set.support_point([1.0, 0.0])
    x = s.sample(200_000, rng, mean=mean)
    assert np.allclose(x.mean(axis=0), mean, atol=2e-3)
    assert np.allclose(np.cov(x.T), s.cov, atol=2e-4)


def test_mixed_samples_spread_over_the_mean_set():
    s = make_set()
    rng = np.random.default_rng(1)
    x = s.sample(200_000, rng)
    # Uniform means in a 2-D ellipse have covariance X/4; plus the common C.
    assert np.allclose(np.cov(x.T), s.mean_set.shape / 4 + s.cov, atol=3e-4)
    means = s.member_means(1000, rng)
    assert np.all(s.mean_set.contains(means))


def test_confidence_set_covers_three_sigma_of_every_member():
    s = make_set()
    rng = np.random.default_rng(2)
    conf = s.confidence_set(3.0)
    for mean in s.mean_set.boundary(16):
        x = s.sample(20_000, rng, mean=mean)
        # 3σ in 2-D holds 98.9 % of a Gaussian; the enclosure is outer, so at least that.
        assert np.mean(conf.contains(x)) >= 0.985


def test_bad_input():
    with pytest.raises(TypeError, match="mean_set"):
        sn.GaussianSet(np.zeros(2), np.eye(2))
    with pytest.raises(ValueError, match="cov must have 2 rows"):
        sn.GaussianSet(sn.Ellipsoid(np.zeros(2), np.eye(2)), np.eye(3))
    with pytest.raises(ValueError, match="not in the mean set"):
        make_set().member([5.0, 5.0])
    with pytest.raises(ValueError, match="kappa"):
        make_set().confidence_set(-1.0)
