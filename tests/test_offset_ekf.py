"""The EKF with constant measurement parameters as states (the offset-state baseline).

On a linear-Gaussian model the EKF is the Kalman filter, so its posterior must equal
the Gaussian conditional of the stacked linear system computed in one batch: every
unknown (initial state, bias, parameters, process noises, bias steps, measurement
noises) jointly Gaussian, the final state and all measurements linear in them.
"""

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from solvers.experiments import make_controller, simulate
from solvers.experiments._frontier import run_frontier
from solvers.experiments._presets import load_scenario

A = np.array([[1.0, 0.1], [-0.05, 0.95]])
B = np.array([0.2, 0.1])
G = np.array([0.3, -0.1])
C = np.array([[1.0, 0.0], [0.4, 1.0]])


def _linear_model():
    x, u, w, d, p = (ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("w", 2), ca.SX.sym("d"),
                     ca.SX.sym("p", 2))
    dyn = ca.mtimes(ca.DM(A), x) + ca.DM(B) * u + w + ca.DM(G) * d
    return sn.Model(x, u, w, d, dyn, {"z": ca.mtimes(ca.DM(C), x) + p}, p=p)


def _batch_posterior(m0, p0, q, d_var, walk, p_mean, p_cov, r, inputs, zs):
    """Condition the stacked Gaussian on every measurement (one dense solve)."""
    steps = len(inputs)
    # unknowns: x0 (2), d0 (1), p (2), w_k (2 each), b_k (1 each), v_k (2 each)
    sizes = [2, 1, 2] + [2] * steps + [1] * steps + [2] * steps
    offs = np.cumsum([0, *sizes])
    dim = offs[-1]
    mean = np.zeros(dim)
    mean[0:2], mean[3:5] = m0, p_mean
    blocks = [p0, np.array([[d_var]]), p_cov] + [q] * steps + [np.array([[walk**2]])] * steps \
        + [r] * steps
    cov = np.zeros((dim, dim))
    for k, blk in enumerate(blocks):
        cov[offs[k]:offs[k + 1], offs[k]:offs[k + 1]] = blk
    # x_k = Lx theta + cx, d_k = Ld theta
    lx, cx = np.zeros((2, dim)), np.zeros(2)
    lx[:, 0:2] = np.eye(2)
    ld = np.zeros((1, dim))
    ld[0, 2] = 1.0
    lp = np.zeros((2, dim))
    lp[:, 3:5] = np.eye(2)
    rows, values = [], []
    for k, u in enumerate(inputs):
        w_sel = np.zeros((2, dim))
        w_sel[:, offs[3 + k]:offs[4 + k]] = np.eye(2)
        b_sel = np.zeros((1, dim))
        b_sel[0, offs[3 + steps + k]] = 1.0
        lx, cx = A @ lx + G[:, None] @ ld + w_sel, A @ cx + B * u
        ld = ld + b_sel
        v_sel = np.zeros((2, dim))
        v_sel[:, offs[3 + 2 * steps + k]:offs[4 + 2 * steps + k]] = np.eye(2)
        rows.append(C @ lx + lp + v_sel)
        values.append(zs[k] - C @ cx)
    H = np.vstack(rows)
    y = np.concatenate(values)
    gain = np.linalg.solve(H @ cov @ H.T, H @ cov).T
    post_mean = mean + gain @ (y - H @ mean)
    post_cov = cov - gain @ H @ cov
    out = np.vstack([lx, ld, lp])
    return out @ post_mean + np.concatenate([cx, [0.0], [0.0, 0.0]]), out @ post_cov @ out.T


def test_parameter_states_give_the_batch_gaussian_conditional():
    rng = np.random.default_rng(7)
    model = _linear_model()
    m0, p0 = np.array([0.5, -0.2]), np.diag([0.3, 0.2])
    q, r = np.diag([0.01, 0.02]), np.diag([0.05, 0.04])
    d_var, walk = 0.4, 0.05
    p_mean, p_cov = np.array([0.1, -0.05]), 0.3 * np.eye(2)
    ekf = sn.BiasAugmentedEKF(model, m0, p0, q, [0.0], [[d_var]], walk, r,
                              parameter_mean=p_mean, parameter_cov=p_cov)
    inputs = rng.normal(size=6)
    zs = rng.normal(size=(6, 2))
    for u, z in zip(inputs, zs, strict=True):
        ekf.predict([u])
        ekf.update(z, "z")
    mean, cov = _batch_posterior(m0, p0, q, d_var, walk, p_mean, p_cov, r, inputs, zs)
    np.testing.assert_allclose(ekf.mean, mean, atol=1e-10)
    np.testing.assert_allclose(ekf.cov, cov, atol=1e-10)
    np.testing.assert_allclose(ekf.parameter_mean, mean[3:], atol=1e-10)
    np.testing.assert_allclose(ekf.bias_cov, cov[2:3, 2:3], atol=1e-10)
    assert ekf.as_gaussian_set().center.shape == (2,)
    # the measurements did inform p: its variance fell below the prior's
    assert np.all(np.diag(ekf.parameter_cov) < np.diag(p_cov))


def test_parameter_prior_is_checked():
    model = _linear_model()
    with pytest.raises(ValueError, match="parameter_cov"):
        sn.BiasAugmentedEKF(model, [0, 0], np.eye(2), np.eye(2), [0.0], [[1.0]], 0.0, np.eye(2),
                            parameter_cov=np.eye(3))
    x, u, d = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("d")
    plain = sn.Model(x, u, None, d, x + u + d, {"z": x})
    with pytest.raises(ValueError, match="no parameters") as info:
        sn.BiasAugmentedEKF(plain, [0.0], [[1.0]], np.zeros((0, 0)), [0.0], [[1.0]], 0.0,
                            [[1.0]], parameter_cov=[[1.0]])
    assert info.value.argument == "parameter_cov"


def test_offset_ekf_controller_runs_on_landmark_bias():
    sc = load_scenario("landmark-bias")
    scenario = sc.build()
    flt = scenario.offset_ekf()
    b = scenario.parameters.landmark_offset_bound
    assert flt.parameter_mean.shape == (6,)
    np.testing.assert_allclose(np.diag(flt.parameter_cov), b**2 / 3.0)
    log = simulate(scenario, "ekf-offsets", seed=5,
                   settings=replace(sc.settings, steps=120))
    assert log.metrics()["steps"] == 120
    assert np.all(np.isfinite(log.centers))


def test_offset_ekf_is_refused_where_there_is_no_survey_error(tmp_path):
    sc = load_scenario("paper")
    with pytest.raises(ValueError, match="landmark_offset_bound"):
        make_controller("ekf-offsets", sc.build(), sc.settings)
    out = tmp_path / "frontier"
    with pytest.raises(ValueError, match="sweep family 'ekf-offsets'"):
        run_frontier("paper", 2, 0, out, {"ekf-offsets": {"margin_kappa": [3.0]}},
                     workers=1, progress=False)
    assert not out.exists()


def test_an_error_model_the_scenario_cannot_carry_is_refused_before_any_run(tmp_path):
    from formulations.scenarios import paper_scenario

    with pytest.raises(ValueError, match="landmark_offset_bound is 0") as info:
        paper_scenario(landmark_model="constant")
    assert info.value.argument == "landmark_model"
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nbase = "paper"\n[scenario]\nlandmark_model = "constant"\n')
    with pytest.raises(ValueError, match="landmark_model"):
        run_frontier(bad, 2, 0, tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()
