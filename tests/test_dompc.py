"""Model.from_dompc: do-mpc models round-trip against do-mpc's own simulator."""

from __future__ import annotations

import sys
import warnings

import casadi as ca
import numpy as np
import pytest

from setnmpc import InvalidInputError, InvalidTypeError, MissingDependencyError, Model, OdeModel

with warnings.catch_warnings():
    warnings.simplefilter("ignore")   # do-mpc warns about its optional features on import
    # the test extra installs do-mpc: a missing package fails here instead of skipping
    import do_mpc

DT = 1.0
PARAMS = {"Y_x": 0.45, "S_in": 180.0}


def batch_bioreactor(symvar_type="SX"):
    """do-mpc's batch bioreactor example (examples/batch_reactor), set up."""
    model = do_mpc.model.Model("continuous", symvar_type)
    x_s = model.set_variable("_x", "X_s")
    s_s = model.set_variable("_x", "S_s")
    p_s = model.set_variable("_x", "P_s")
    v_s = model.set_variable("_x", "V_s")
    inp = model.set_variable("_u", "inp")
    y_x = model.set_variable("_p", "Y_x")
    s_in = model.set_variable("_p", "S_in")
    mu_m, k_m, k_i, v_par, y_p = 0.02, 0.05, 5.0, 0.004, 1.2
    mu_s = mu_m * s_s / (k_m + s_s + s_s**2 / k_i)
    model.set_expression("mu", mu_s)
    model.set_rhs("X_s", mu_s * x_s - inp / v_s * x_s)
    model.set_rhs("S_s", -mu_s * x_s / y_x - v_par * x_s / y_p + inp / v_s * (s_in - s_s))
    model.set_rhs("P_s", v_par * x_s - inp / v_s * p_s)
    model.set_rhs("V_s", inp)
    model.set_meas("biomass", x_s)
    model.set_meas("volume", v_s)
    model.setup()
    return model


def dompc_trajectory(model, x0, inputs, params=PARAMS, tvp=None):
    sim = do_mpc.simulator.Simulator(model)
    options = {"t_step": DT}
    if model.model_type == "continuous":
        options.update(integration_tool="cvodes", abstol=1e-12, reltol=1e-12)
    sim.set_param(**options)
    if model.n_p:
        template = sim.get_p_template()
        for key, value in params.items():
            template[key] = value
        sim.set_p_fun(lambda t: template)
    if model.n_tvp:
        tvp_template = sim.get_tvp_template()
        sim.set_tvp_fun(lambda t: tvp_template.__setitem__("gust", tvp(t)) or tvp_template)
    sim.setup()
    sim.x0 = np.asarray(x0, dtype=float)
    states = []
    for u in inputs:
        sim.make_step(np.reshape(u, (-1, 1)))
        states.append(np.ravel(sim.x0.cat.full()))   # the simulator's state after the step
    return np.array(states)


def own_trajectory(model, x0, inputs, d_of_step):
    x, out = np.asarray(x0, dtype=float), []
    for k, u in enumerate(inputs):
        x = model.step(x, np.atleast_1d(u), None, d_of_step(k))
        out.append(x)
    return np.array(out)


X0 = np.array([1.0, 0.5, 0.0, 120.0])
INPUTS = 0.05 + 0.05 * np.sin(0.7 * np.arange(30))


@pytest.mark.parametrize(("method", "substeps", "tol"),
                         [("cvodes", 4, 1e-7), ("rk4", 4, 1e-5), ("rk4", 20, 1e-7)])
@pytest.mark.parametrize("symvar_type", ["SX", "MX"])
def test_bioreactor_round_trip(method, substeps, tol, symvar_type):
    dm = batch_bioreactor(symvar_type)
    model = Model.from_dompc(dm, dt=DT, method=method, substeps=substeps,
                             integrator_options={"abstol": 1e-12, "reltol": 1e-12})
    assert isinstance(model, OdeModel) and model.nd == 2 and model.nu == 1
    assert model.parameter_slice == slice(0, 2) and model.parameter_names == ("Y_x", "S_in")
    assert model.is_sx == (symvar_type == "SX" and method == "rk4")
    theirs = dompc_trajectory(dm, X0, INPUTS)
    ours = own_trajectory(model, X0, INPUTS, lambda k: [PARAMS["Y_x"], PARAMS["S_in"]])
    assert np.ptp(theirs[:, 1]) > 0.5          # the substrate moves: not a trivial check
    np.testing.assert_allclose(ours, theirs, rtol=tol, atol=tol)
    np.testing.assert_allclose(model.measure(ours[-1], "biomass"), ours[-1, :1])
    np.testing.assert_allclose(model.measure(ours[-1], "y"), ours[-1, [0, 3]])


def test_aux_expressions_become_measurements():
    model = Model.from_dompc(batch_bioreactor(), dt=DT, aux=True)
    assert "aux:mu" in model.measurement_names
    s = 0.7
    np.testing.assert_allclose(model.measure([1.0, s, 0.0, 100.0], "aux:mu"),
                               [0.02 * s / (0.05 + s + s**2 / 5.0)])


def discrete_tank(symvar_type="SX"):
    """A discrete two-tank model with a time-varying inflow gust (tvp), a leak (p), noise."""
    model = do_mpc.model.Model("discrete", symvar_type)
    h = model.set_variable("_x", "h", shape=(2, 1))
    q = model.set_variable("_u", "q")
    gust = model.set_variable("_tvp", "gust")
    leak = model.set_variable("_p", "leak")
    model.set_rhs("h", ca.vertcat(h[0] + 0.1 * (q + gust) - leak * ca.sqrt(h[0]),
                                  h[1] + leak * ca.sqrt(h[0]) - 0.05 * ca.sqrt(h[1])),
                  process_noise=True)
    model.set_meas("level", h[1] ** 2)
    model.setup()
    return model


def test_discrete_model_with_time_varying_parameters():
    dm = discrete_tank()
    model = Model.from_dompc(dm, dt=0.5)
    assert model.nw == 2 and model.nd == 2 and model.method == "discrete"
    assert model.parameter_slice == slice(1, 2) and model.parameter_names == ("leak",)
    gust = lambda t: 0.2 * np.cos(t)   # noqa: E731
    inputs = 0.3 + 0.1 * np.sin(np.arange(15))
    theirs = dompc_trajectory(dm, [1.0, 0.5], inputs, {"leak": 0.07}, tvp=lambda t: gust(t))
    ours = own_trajectory(model, [1.0, 0.5], inputs, lambda k: [gust(k * 1.0), 0.07])
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(model.measure(ours[3], "level"), ours[3, 1:] ** 2)
    # do-mpc's process noise is added after a discrete step
    np.testing.assert_allclose(model.jacobians([1.0, 0.5], [0.3], None, [0.0, 0.07])[2],
                               np.eye(2))


def test_bad_models_name_the_argument():
    with pytest.raises(InvalidTypeError) as info:
        Model.from_dompc(object(), dt=DT)
    assert info.value.argument == "model"
    unfinished = do_mpc.model.Model("continuous")
    x = unfinished.set_variable("_x", "x")
    unfinished.set_rhs("x", -x)
    with pytest.raises(InvalidInputError, match="set up") as info:
        Model.from_dompc(unfinished, dt=DT)
    assert info.value.argument == "model"
    with pytest.raises(InvalidInputError) as info:
        Model.from_dompc(batch_bioreactor())
    assert info.value.argument == "dt"
    dae = do_mpc.model.Model("continuous")
    x, z = dae.set_variable("_x", "x"), dae.set_variable("_z", "z")
    dae.set_rhs("x", -x + z)
    dae.set_alg("z", z - 2 * x)
    dae.setup()
    with pytest.raises(InvalidInputError, match="algebraic") as info:
        Model.from_dompc(dae, dt=DT)
    assert info.value.argument == "model"
    reads_u = do_mpc.model.Model("continuous")
    x, u = reads_u.set_variable("_x", "x"), reads_u.set_variable("_u", "u")
    reads_u.set_rhs("x", -x + u)
    reads_u.set_meas("xu", x + u)
    reads_u.setup()
    with pytest.raises(InvalidInputError, match="_u") as info:
        Model.from_dompc(reads_u, dt=DT)
    assert info.value.argument == "model"
    with pytest.raises(InvalidInputError) as info:
        Model.from_dompc(batch_bioreactor(), dt=-1.0)
    assert info.value.argument == "dt"


def test_missing_do_mpc_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "do_mpc", None)   # makes `import do_mpc` fail
    with pytest.raises(MissingDependencyError, match=r"setnmpc\[dompc\]") as info:
        Model.from_dompc(object(), dt=DT)
    assert info.value.extra == "dompc" and isinstance(info.value, ImportError)
