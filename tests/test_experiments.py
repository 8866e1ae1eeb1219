"""The experiment layer for any model: protocols, registry, dimension checks, kept results."""

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import numpy as np
import pytest

from formulations.scenarios import corridor_scenario, paper_scenario
from setnmpc import GaussianSet
from solvers.experiments import (
    CampaignResult,
    CampaignScenario,
    ClosedLoopLog,
    ClosedLoopSettings,
    Controller,
    DimensionMismatch,
    EKFEstimator,
    Estimator,
    MaxMinController,
    Plant,
    Scenario,
    SetFilterEstimator,
    controller_names,
    load_scenario,
    register_controller,
    register_scenario,
    run_campaign,
    simulate,
)


class ConstantController:
    """A user controller with only the required members: no estimate, no plan."""

    def __init__(self, u):
        self.name = "constant"
        self.u = np.atleast_1d(np.asarray(u, dtype=float))
        self.resets = []

    def reset(self, seed):
        self.resets.append(seed)

    def act(self, step, measurements):
        return self.u


def constant_factory(scenario, settings):
    return ConstantController(np.zeros(scenario.model.nu))


def test_shipped_pieces_satisfy_the_protocols():
    for sc in (paper_scenario(), corridor_scenario()):
        assert isinstance(sc, Scenario)
        assert isinstance(sc.plant(None), Plant)
        assert isinstance(SetFilterEstimator(sc.set_filter()), Estimator)
        assert isinstance(EKFEstimator(sc.bias_ekf()), Estimator)
    ctrl = MaxMinController("m", paper_scenario().set_filter, paper_scenario().problem())
    assert isinstance(ctrl, Controller) and isinstance(ConstantController(0.0), Controller)


@pytest.mark.parametrize("make", [paper_scenario, corridor_scenario])
def test_both_estimators_answer_with_a_gaussian_set(make):
    sc = make()
    u = np.atleast_2d(sc.inputs)[0] if np.ndim(sc.inputs) > 1 else sc.inputs[:1]
    name = sc.sensors[0].name
    z = sc.model.measure(sc.initial_set.center, name)
    for est in (SetFilterEstimator(sc.set_filter()), EKFEstimator(sc.bias_ekf())):
        assert isinstance(est.predict(u), GaussianSet)
        assert isinstance(est.update(z, name), GaussianSet)
        assert est.estimate.dim == sc.model.nx
        center, half = est.bias_estimate()
        assert center.shape == half.shape == (sc.model.nd,)


def test_user_controller_object_and_factory_run_without_editing_the_package():
    cfg = ClosedLoopSettings(steps=4)
    ctrl = ConstantController([0.0])
    log = simulate(paper_scenario(), ctrl, seed=2, settings=cfg)
    assert ctrl.resets == [2] and log.controller == "constant"
    assert np.array_equal(np.array(log.inputs), np.zeros((4, 1)))
    assert np.all(np.isnan(log.centers[0])) and log.metrics()["containment_rate"] == 0.0
    # A factory, and the same factory under a registered name, on the corridor (nu = 2).
    by_factory = simulate(corridor_scenario(), constant_factory, seed=2, settings=cfg)
    register_controller("test-constant", constant_factory)
    by_name = simulate(corridor_scenario, "test-constant", seed=2, settings=cfg)
    assert np.array_equal(by_factory.true_states, by_name.true_states)
    assert np.array(by_name.inputs).shape == (4, 2)
    assert "test-constant" in controller_names()
    with pytest.raises(ValueError, match="already registered"):
        register_controller("test-constant", lambda sc, st: ctrl)


def test_unknown_names_list_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match=r"unknown controller 'lqr'.*ekf-margin"):
        simulate(paper_scenario(), "lqr", 0, ClosedLoopSettings(steps=1))
    known = ("paper, harsh, landmark-bias, switching, adversarial, drift, long, long-mapped, "
             "corridor")
    with pytest.raises(ValueError, match=rf"unknown scenario 'hallway'.*{known}"):
        simulate("hallway", "ekf", 0)
    out = tmp_path / "c"
    with pytest.raises(ValueError, match="unknown controller"):
        run_campaign("corridor", 1, out_dir=out, controllers=["nope"], progress=False)
    assert not out.exists()


def test_registered_scenarios_factories_and_files(tmp_path):
    tiny = CampaignScenario("test-tiny", {"horizon": 2}, ClosedLoopSettings(steps=3),
                            corridor_scenario)
    register_scenario(tiny)
    assert load_scenario("test-tiny") is tiny
    assert load_scenario("formulations.scenarios:corridor_scenario").build().name == "corridor"
    path = tmp_path / "mine.toml"
    path.write_text('factory = "formulations.scenarios:corridor_scenario"\n'
                    "[scenario]\nhorizon = 2\nbias_bound_deg = 0.5\n"
                    "[simulation]\nsteps = 5\n")
    sc = load_scenario(path)
    par = sc.build().parameters
    assert (sc.name, par.horizon, sc.settings.steps) == ("mine", 2, 5)
    assert par.bias_bound == pytest.approx(np.deg2rad(0.5))
    assert sc.to_dict()["factory"] == "formulations.scenarios:corridor_scenario"
    for body, key in [('factory = "no_such_module:make"', "factory"),
                      ('factory = "formulations.scenarios:nothing"', "factory"),
                      ('base = "corridor"\n[scenario]\nhorizn = 2', "[scenario] horizn")]:
        path.write_text(body)
        with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
            load_scenario(path)


def test_dimension_mismatch_is_named_before_any_file_is_written(tmp_path):
    robot, corridor = paper_scenario(), corridor_scenario()
    # The robot's model (nu = 1) planned with, the unicycle (nu = 2) simulated.
    wrong_plant = SimpleNamespace(name="mixed", model=robot.model, wall=robot.wall,
                                  safety_distance=0.05, position_indices=(0, 1),
                                  heading_index=2, controllers=("ekf",), plant=corridor.plant)
    with pytest.raises(DimensionMismatch, match=r"plant\.model\.nu is 2") as info:
        simulate(wrong_plant, "ekf", 0, ClosedLoopSettings(steps=2))
    assert (info.value.what, info.value.expected, info.value.got) == ("plant.model.nu", 1, 2)
    wrong_sensor = dataclasses.replace(robot, measurement_noise_cov=np.eye(2))
    out = tmp_path / "campaign"
    with pytest.raises(DimensionMismatch, match="sensor 'ranges' noise_cov shape"):
        run_campaign(CampaignScenario("bad", {}, ClosedLoopSettings(steps=2),
                                      lambda: wrong_sensor), 1, out_dir=out, progress=False)
    assert not out.exists()
    with pytest.raises(DimensionMismatch, match="position_indices"):
        simulate(dataclasses.replace(robot, position_indices=(0, 5)), "ekf", 0)


@pytest.fixture(scope="module")
def corridor_log():
    return simulate(corridor_scenario(), "sets-of-densities", 1, ClosedLoopSettings(steps=12))


def test_log_round_trips_through_npz_and_json(corridor_log, tmp_path):
    log = corridor_log
    assert len(repr(log)) < 200 and "corridor" in repr(log)
    path = log.save(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as data:  # no object arrays inside
        assert "meta" in data.files
    back = ClosedLoopLog.load(path)
    assert repr(back) == repr(log) and back.metrics() == log.metrics()
    for name in ("true_states", "centers", "shapes", "covs", "inputs", "true_bias"):
        assert np.array_equal(np.array(getattr(back, name)), np.array(getattr(log, name)))
    assert back.measured_steps == log.measured_steps == [5, 10]
    assert back.plan_stats == log.plan_stats
    assert len(back.planned_sets) == 12
    assert np.allclose(back.planned_sets[3][-1].mean_set.shape,
                       log.planned_sets[3][-1].mean_set.shape, rtol=0, atol=0)
    assert np.array_equal(back.predicted_before_update[1].cov, log.predicted_before_update[1].cov)
    for (c1, h1), (c2, h2) in zip(back.bias_estimates, log.bias_estimates, strict=True):
        assert np.array_equal(c1, c2) and np.array_equal(h1, h2)


def test_log_plots_itself(corridor_log):
    ax = corridor_log.plot()
    x, y = ax.get_lines()[0].get_data()
    truth = np.array(corridor_log.true_states)
    assert np.allclose(x, truth[:, 0]) and np.allclose(y, truth[:, 1])


def test_campaign_result_keeps_reprs_short_and_reloads(tmp_path):
    with ThreadPoolExecutor(1) as ex:
        result = run_campaign(CampaignScenario("test-c", {}, ClosedLoopSettings(steps=3),
                                               corridor_scenario), 2, 0, tmp_path / "a",
                              controllers=["ekf", constant_factory], executor=ex,
                              progress=False)
    assert list(result.summary["controllers"]) == ["ekf", "constant"]
    assert len(repr(result)) < 200 and "test-c" in repr(result)
    copy = result.save(tmp_path / "b")
    again = CampaignResult.load(copy)
    assert again.summary == result.summary and again.rows == result.rows
    assert len(again.rows) == 4
    ax = again.plot()
    assert len(ax.get_lines()) == 2
    with pytest.raises(ValueError, match=r"summary\.json"):
        CampaignResult.load(tmp_path / "nothing")


def test_vector_biases_through_plant_loop_and_figures(tmp_path):
    import runpy
    from pathlib import Path

    from formulations.scenarios import Sensor, SimulatedPlant
    from setnmpc import Ellipsoid
    from solvers.experiments import plot_closed_loop

    example = runpy.run_path(str(Path(__file__).parents[1] / "examples" / "custom_scenario.py"),
                             run_name="custom_scenario_example")
    sc = example["WallScenario"]()
    bias_set = Ellipsoid([0.1, -0.1], np.diag([0.04, 0.01]))
    start = GaussianSet(Ellipsoid.point([0, 0.5, 0.5, 0]), 1e-4 * np.eye(4))
    plant = SimulatedPlant(sc.model, start, example["Q"], bias_set,
                           [Sensor("position", 2, example["R"])], bias_jump=(3, 5))
    plant.reset(0, 20)
    bias = np.array([plant.bias(k) for k in range(20)])
    assert bias.shape == (20, 2) and np.all(bias_set.contains(bias, tol=1e-12))
    jumps = np.flatnonzero(np.any(np.diff(bias, axis=0) != 0, axis=1))
    assert 3 <= len(jumps) <= 7
    assert [k for k in range(6) if plant.measurements(k)] == [1, 3, 5]
    logs = {c: simulate(example["WallScenario"], c, 0, ClosedLoopSettings(steps=6))
            for c in sc.controllers}  # the scenario class is a factory too
    assert np.array(logs["cautious"].true_bias).shape == (6, 2)
    assert logs["cautious"].bias_estimates[0][1].shape == (2,)
    paths = plot_closed_loop(logs, sc, tmp_path)
    assert all(p.stat().st_size > 10_000 for p in paths)
    # Running the user's module again (a notebook cell rerun) registers the same names again.
    runpy.run_path(str(Path(__file__).parents[1] / "examples" / "custom_scenario.py"),
                   run_name="custom_scenario_example")


def test_the_issue_reproducer_a_unicycle_in_the_walking_robot_scenario_runs():
    """A reported failure: a two-input model in the walking robot's scenario class."""
    import casadi as ca

    from formulations.scenarios import Scenario, WalkingRobotParameters
    from formulations.scenarios import WalkingRobot as RobotScenario

    assert Scenario is RobotScenario        # the former name still imports the class

    robot = paper_scenario()
    x, u, w, d = ca.SX.sym("x", 3), ca.SX.sym("u", 2), ca.SX.sym("w", 3), ca.SX.sym("d")
    heading = x[2] + u[1] + d
    dynamics = ca.vertcat(x[0] + u[0] * ca.cos(heading) + w[0],
                          x[1] + u[0] * ca.sin(heading) + w[1], heading + w[2])
    ranges = ca.vertcat(*[ca.sqrt((x[0] - a) ** 2 + (x[1] - b) ** 2) for a, b in robot.landmarks])
    unicycle = robot.model.__class__(x, u, w, d, dynamics, {"ranges": ranges})
    inputs = np.array([[0.01, t] for t in np.deg2rad([-4.0, 0.0, 4.0])])
    sc = RobotScenario(WalkingRobotParameters(), unicycle, robot.noise_cov, robot.bias_set,
                       robot.initial_set, inputs, robot.landmarks, robot.measurement_noise_cov)
    assert sc.problem().input_bounds[1].shape == (2,)
    log = simulate(sc, "sets-of-densities", 0, ClosedLoopSettings(steps=8))
    assert np.array(log.inputs).shape == (8, 2) and log.measured_steps == [7]


def test_campaign_of_a_scenario_object(tmp_path):
    import json

    with ThreadPoolExecutor(1) as ex:
        result = run_campaign(corridor_scenario(horizon=1), 1, 0, tmp_path, executor=ex,
                              controllers=["ekf"], progress=False)
    record = json.loads((tmp_path / "campaign.json").read_text())
    assert record["factory"] == "formulations.scenarios.corridor:CorridorScenario()"
    assert record["parameters"]["horizon"] == 1
    assert result.summary["scenario"] == "corridor" and result.rows[0]["steps"] == 300


class DeadReckoning:
    """A user estimator: predicts the centre with the model, ignores measurements."""

    def __init__(self, scenario):
        self.model, self.state = scenario.model, scenario.initial_set

    def predict(self, u):
        center = self.model.step(self.state.center, u, None, np.zeros(self.model.nd))
        self.state = GaussianSet(self.state.mean_set.affine(np.eye(3), center
                                                            - self.state.center),
                                 self.state.cov)
        return self.state

    def update(self, z, measurement):
        return self.state

    @property
    def estimate(self):
        return self.state

    def bias_estimate(self):
        return np.zeros(1), np.zeros(1)


def test_a_user_estimator_plugs_into_the_max_min_controller():
    from solvers.experiments import as_estimator

    sc = paper_scenario()
    with pytest.raises(TypeError, match="not an Estimator"):
        as_estimator(object())
    ctrl = MaxMinController("dead-reckoning", lambda: DeadReckoning(sc), sc.problem())
    log = simulate(sc, ctrl, 0, ClosedLoopSettings(steps=8))
    assert log.controller == "dead-reckoning" and len(log.predicted_before_update) == 1
    assert np.allclose(log.centers[1], sc.model.step(sc.initial_set.center, log.inputs[0],
                                                     None, [0.0]))
