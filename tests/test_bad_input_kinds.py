"""Every kind of bad input gives a typed error naming the argument, before anything runs.

Issue 33, item 3. The kinds a held-out bad-input trial found reaching numpy, CasADi or
IPOPT (or accepted), each over the public entry points that take that kind of value:

* a string where a number belongs;
* a state set of the wrong dimension;
* empty batches (an empty result, as the distances' batches) and empty lists of
  measurements, points or ellipsoids (refused);
* singular geometry: a measurement that has no affine model over the set (a range
  measured at its landmark, whose Jacobian is NaN there);
* ragged nested lists;
* IPOPT options (an unknown name, a value of the wrong type, a refused setting) and
  the other options mappings (keywords a scenario forwards to a problem or a filter);
* an empty ``Ellipsoid``;
* a reward returning ``-inf``.

A refusal must be an error of the :mod:`setnmpc.errors` family, also a ``ValueError``
or ``TypeError`` (a :class:`~setnmpc.PlanningError` for a reward that fails inside a
planner's tree), raised from the toolkit's own code, with ``argument`` the name of
the argument at fault; no case may write a file. Cases whose fix lies in a file this
test's author could not edit are ``xfail(strict=True)`` with the file named: they
flip to passing when it is made.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import formulations as fm
import setnmpc as sn
import solvers.distance as sd
import solvers.experiments as ex
import solvers.planning as pl
from formulations import HalfPlane, Polygon, Segment
from formulations.planning import PlanningProblem
from formulations.scenarios import (
    CorridorParameters,
    LaneParameters,
    ProgressReward,
    Sensor,
    SimulatedPlant,
    WalkingRobotParameters,
    bicycle_model,
    corridor_scenario,
    lane_scenario,
    paper_scenario,
    unicycle_model,
    walking_robot_model,
)
from formulations.scenarios.drifting_sensor import DriftingSensorPlant
from formulations.scenarios.survey_error import SurveyErrorPlant
from setnmpc.errors import SetnmpcError
from setnmpc.validation import as_float_array, as_points

SC = paper_scenario()
S0 = SC.initial_set
E2 = sn.Ellipsoid([0.0, 1.0], np.diag([0.1, 0.2]))
G2 = sn.GaussianSet(E2, 0.01 * np.eye(2))          # a state set of dimension 2; the robot's is 3
WALL = HalfPlane([0.0, 1.0], 0.0)
R = SC.measurement_noise_cov
NOISE = {"ranges": R}
LIMIT = np.deg2rad(4.0)
RAGGED = [[1.0], [1.0, 2.0]]
X1, U1 = ca.SX.sym("x"), ca.SX.sym("u")         # a one-state model's symbols
ROOT = Path(sn.__file__).resolve().parents[1]


def box_problem(reward=None, inputs=None):
    return PlanningProblem(model=SC.model, noise_cov=SC.noise_cov, bias_set=SC.bias_set,
                           horizon=2, stage_reward=SC.reward() if reward is None else reward,
                           inputs=inputs, input_bounds=(np.array([-LIMIT]), np.array([LIMIT])))


def set_filter(**kw):
    return sn.SetOfDensitiesFilter(SC.model, kw.pop("initial_set", S0), SC.noise_cov,
                                   SC.bias_set, NOISE, **kw)


def ekf(**kw):
    base = dict(model=SC.model, initial_mean=np.zeros(3), initial_cov=1e-4 * np.eye(3),
                noise_cov=SC.noise_cov, bias_mean=np.zeros(1), bias_cov=1e-6 * np.eye(1),
                bias_random_walk=np.array([1e-4]), measurement_noise=NOISE)
    return sn.BiasAugmentedEKF(**{**base, **kw})


def structured(initial_set=S0):
    return sn.StructuredSetFilter(SC.model, initial_set, SC.noise_cov, sn.PerStep(SC.bias_set),
                                  NOISE)


#: ``(label, call, argument)``; ``call`` takes no argument and must raise.
CASES: list[tuple[str, object, str]] = []
#: Labels whose fix belongs in a file this test's author could not edit: the reason.
BLOCKED: dict[str, str] = {}


def case(label, call, argument, blocked=None):
    CASES.append((label, call, argument))
    if blocked is not None:
        BLOCKED[label] = blocked


# --- a string where a number belongs --------------------------------------------------
def _float_fields(cls):
    return [f.name for f in dataclasses.fields(cls) if f.type in ("float", "float | None")]


for name in _float_fields(WalkingRobotParameters):
    case(f"paper_scenario({name}='x')", lambda name=name: paper_scenario(**{name: "x"}), name)
for name in _float_fields(LaneParameters):
    case(f"lane_scenario({name}='x')", lambda name=name: lane_scenario(**{name: "x"}), name)
for name in _float_fields(CorridorParameters):
    case(f"corridor_scenario({name}='x')", lambda name=name: corridor_scenario(**{name: "x"}),
         name)
case("confidence_set(kappa='3')", lambda: S0.confidence_set(kappa="3"), "kappa")
case("walking_robot_model(step_size='0.01')",
     lambda: walking_robot_model("0.01", [[0.0, 1.0]]), "step_size")
for name in ("speed", "wheelbase", "dt"):
    case(f"bicycle_model({name}='x')", lambda name=name: bicycle_model(**{name: "x"}), name)
case("ProgressReward(weight='x')", lambda: ProgressReward(SC.reward(), "x", 1.0), "weight")
case("ProgressReward(max_speed='x')", lambda: ProgressReward(SC.reward(), 1.0, "x"),
     "max_speed")
case("ProgressReward(state_reward=1)", lambda: ProgressReward(1, 1.0, 1.0), "state_reward")
case("run_metrics(deep_kappa='3')",
     lambda: ex.run_metrics(ex.ClosedLoopLog("ekf", 0, 0.05), deep_kappa="3"), "deep_kappa")
case("SetOfDensitiesFilter(validity_limits={0: 'x'})",
     lambda: set_filter(validity_limits={0: "x"}), "validity_limits")
case("SetOfDensitiesFilter(lam='x')", lambda: set_filter(lam="x"), "lam")
case("update(lam='x')", lambda: sn.update(S0, SC.model, np.ones(3), "ranges", R, lam="x"), "lam")
case("predict(jacobian_weight='x')",
     lambda: sn.predict(S0, SC.model, [0.0], SC.noise_cov, SC.bias_set, jacobian_weight="x"),
     "jacobian_weight")
case("Ellipsoid.ball(radius='1')", lambda: sn.Ellipsoid.ball([0.0, 0.0], "1"), "radius")
case("Ellipsoid.contains(tol='x')", lambda: E2.contains([0.0, 1.0], tol="x"), "tol")
case("minkowski_sum(p='x')", lambda: sn.minkowski_sum(E2, E2, p="x"), "p")
case("random_ellipsoids(box='x')", lambda: sd.random_ellipsoids(3, box="x"), "box")
case("WallFollowingReward(safety_distance='x')",
     lambda: fm.WallFollowingReward(WALL, "x"), "safety_distance")
case("Model.from_ode(dt='x')",
     lambda: sn.Model.from_ode(X1, U1, None, None, X1 + U1, "x"), "dt")
case("ContinuousPlanner(tol='x')", lambda: pl.ContinuousPlanner(tol="x"), "tol")
case("ContinuousPlanner(relinearize='no')", lambda: pl.ContinuousPlanner(relinearize="no"),
     "relinearize")
case("ClosedLoopSettings(set_kappa='x')", lambda: ex.ClosedLoopSettings(set_kappa="x"),
     "set_kappa")
case("SetReward.at_time(time='x')", lambda: SC.reward().at_time("x"), "time")

# --- a state set of the wrong dimension -------------------------------------------------
case("predict(state_set of dim 2)",
     lambda: sn.predict(G2, SC.model, [0.0], SC.noise_cov, SC.bias_set), "state_set")
case("update(state_set of dim 2)",
     lambda: sn.update(G2, SC.model, np.ones(3), "ranges", R), "state_set")
case("predict_batch(centers of dim 2)",
     lambda: sn.predict_batch(np.zeros((1, 2)), np.eye(2)[None], np.eye(2)[None], [0.0],
                              SC.model, SC.noise_cov, SC.bias_set), "centers")
case("update_batch(centers of dim 2)",
     lambda: sn.update_batch(np.zeros((1, 2)), np.eye(2)[None], np.eye(2)[None], SC.model,
                             "ranges", R, np.ones(3)), "centers")
case("SetOfDensitiesFilter(initial_set of dim 2)", lambda: set_filter(initial_set=G2),
     "initial_set")
case("StructuredSetFilter(initial_set of dim 2)", lambda: structured(G2), "initial_set")
case("BiasAugmentedEKF(initial_mean of dim 2)", lambda: ekf(initial_mean=np.zeros(2)),
     "initial_mean")
case("SimulatedPlant(initial_set of dim 2)",
     lambda: SimulatedPlant(SC.model, G2, SC.noise_cov, SC.bias_set), "initial_set")
case("SimulatedPlant(bias_set of dim 2)",
     lambda: SimulatedPlant(SC.model, S0, SC.noise_cov, E2), "bias_set")
case("DiscreteMaxMinPlanner.solve(state_set of dim 2)",
     lambda: pl.DiscreteMaxMinPlanner().solve(SC.problem(horizon=2), G2), "state_set")
case("ContinuousPlanner.solve(state_set of dim 2)",
     lambda: pl.ContinuousPlanner().solve(box_problem(), G2), "state_set")
case("MultiStagePlanner.solve(state_set of dim 2)",
     lambda: pl.MultiStagePlanner().solve(SC.problem(horizon=2), G2), "state_set")
case("PlanningProblem.evaluate(state_set of dim 2)",
     lambda: SC.problem(horizon=2).evaluate(G2, [0.0, 0.0]), "state_set")
case("PlanningProblem.planning_set(state_set of dim 2)",
     lambda: SC.problem(horizon=2).planning_set(G2), "state_set")
case("simulate(initial_set of dim 2)",
     lambda: ex.simulate(dataclasses.replace(SC, initial_set=G2), "ekf", 0,
                         ex.ClosedLoopSettings(steps=2)), "initial_set")

# --- empty lists (of measurements, points, ellipsoids) ----------------------------------
case("update(measurement=[])", lambda: sn.update(S0, SC.model, np.zeros(0), [], np.zeros((0, 0))),
     "measurement")
case("update_batch(measurement=[])",
     lambda: sn.update_batch(S0.center[None], S0.mean_set.shape[None], S0.cov[None], SC.model,
                             [], np.zeros((0, 0)), np.zeros((1, 0))), "measurement")
case("SetOfDensitiesFilter.update(measurement=[])",
     lambda: set_filter().update(np.ones(3), []), "measurement")
case("StructuredSetFilter.update(measurement=[])",
     lambda: structured().update(np.ones(3), []), "measurement")
case("BiasAugmentedEKF.update(measurement=[])", lambda: ekf().update(np.ones(3), []),
     "measurement")
case("Model(measurements={'y': 0 rows})",
     lambda: sn.Model(X1, U1, None, None, X1 + U1, {"y": ca.SX(0, 1)}), "measurements['y']")
case("Model(measurements={'': h})",
     lambda: sn.Model(X1, U1, None, None, X1 + U1, {"": X1}), "measurements")
case("paper_scenario(landmarks=[])", lambda: paper_scenario(landmarks=[]), "landmarks")
case("paper_scenario(inputs_deg=[])", lambda: paper_scenario(inputs_deg=[]), "inputs_deg")
case("lane_scenario(steering_deg=[])", lambda: lane_scenario(steering_deg=[]), "steering_deg")
case("corridor_scenario(beacons=[])", lambda: corridor_scenario(beacons=[]), "beacons")
case("corridor_scenario(speeds=[])", lambda: corridor_scenario(speeds=[]), "speeds")
case("walking_robot_model(landmarks=[])", lambda: walking_robot_model(0.01, []), "landmarks")
case("walking_robot_model(landmarks=zeros((0, 2)))",
     lambda: walking_robot_model(0.01, np.zeros((0, 2))), "landmarks")
case("unicycle_model(beacons=[])", lambda: unicycle_model([]), "beacons")
case("as_points(points=zeros((0, 2)))", lambda: as_points(np.zeros((0, 2)), "points", 2),
     "points")
case("Polygon.from_inequalities(A=zeros((0, 2)))",
     lambda: Polygon.from_inequalities(np.zeros((0, 2)), []), "A")
case("Polygon(vertices=[])", lambda: Polygon([]), "vertices")
case("compare_distances(ellipsoids=no ellipsoid)",
     lambda: sd.compare_distances((np.zeros((0, 2)), np.zeros((0, 2, 2))), [WALL]), "ellipsoids")
case("compare_distances(ellipsoids=[])", lambda: sd.compare_distances([], [WALL]), "ellipsoids")
case("summary_table(summary={})", lambda: ex.summary_table({}), "summary")
case("summary_table(summary without the columns)",
     lambda: ex.summary_table({"controllers": {"ekf": {}}}), "summary")
case("runs_table(metrics='x')", lambda: ex.runs_table("x"), "metrics")
case("run_metrics(log of no step)", lambda: ex.run_metrics(ex.ClosedLoopLog("ekf", 0, 0.05)),
     "log")
case("ClosedLoopLog.load(path=no file)",
     lambda: ex.ClosedLoopLog.load(ROOT / "docs" / "no-such-log.npz"), "path")
case("ClosedLoopLog.load(path=3)", lambda: ex.ClosedLoopLog.load(3), "path")
case("check_scenario(scenario='x')", lambda: ex.check_scenario("x"), "scenario")
case("MaxMinController(name=3)",
     lambda: ex.MaxMinController(3, SC.set_filter, SC.problem()), "name")
case("MaxMinController(estimator=3)", lambda: ex.MaxMinController("x", 3, SC.problem()),
     "estimator")
case("MaxMinController(measurement_aware='no')",
     lambda: ex.MaxMinController("x", SC.set_filter, SC.problem(), measurement_aware="no"),
     "measurement_aware")
case("MaxMinController.reset(seed='x')",
     lambda: ex.make_controller("ekf", SC, ex.ClosedLoopSettings()).reset("x"), "seed")
case("MaxMinController.act(step='x')",
     lambda: ex.make_controller("ekf", SC, ex.ClosedLoopSettings()).act("x", {}), "step")
case("MaxMinController.act(measurements='x')",
     lambda: ex.make_controller("ekf", SC, ex.ClosedLoopSettings()).act(0, "x"),
     "measurements")
case("make_controller(settings='x')", lambda: ex.make_controller("ekf", SC, "x"), "settings")
case("run_campaign(out_dir=3)", lambda: ex.run_campaign("paper", 1, out_dir=3), "out_dir")
case("run_campaign(progress='no')",
     lambda: ex.run_campaign("paper", 1, out_dir=ROOT / "docs" / "no-such-campaign",
                             progress="no"), "progress")
case("summarize(controllers='ekf')", lambda: ex.summarize([], "paper", 1, 0, "ekf"),
     "controllers")
case("CampaignResult.load(path=no campaign)",
     lambda: ex.CampaignResult.load(ROOT / "docs" / "no-such-campaign"), "path")
case("CampaignResult.plot(metric='bogus')",
     lambda: ex.CampaignResult.load(ROOT / "docs" / "results" / "campaign-paper").plot(
         metric="bogus"), "metric")
case("runs_table(metrics without the columns)", lambda: ex.runs_table({"ekf": {"crash": 1}}),
     "metrics")
case("DiscreteMaxMinPlanner.solve(warm_start=ragged)",
     lambda: pl.DiscreteMaxMinPlanner().solve(SC.problem(horizon=2), S0, warm_start=RAGGED),
     "warm_start")
case("SimulatedPlant(bias_jump=())",
     lambda: SimulatedPlant(SC.model, S0, SC.noise_cov, SC.bias_set, bias_jump=()), "bias_jump")
case("SimulatedPlant(sensors='ranges')",
     lambda: SimulatedPlant(SC.model, S0, SC.noise_cov, SC.bias_set, sensors="ranges"),
     "sensors")
case("Model.jacobians(x=zeros((0, 3)))",
     lambda: SC.model.jacobians(np.zeros((0, 3)), np.zeros((0, 1))), "x")
case("Box(center=[], half_widths=[])", lambda: sn.Box([], []), "center")

# --- singular geometry: a range measured at its landmark --------------------------------
AT_LANDMARK = sn.GaussianSet(sn.Ellipsoid([0.0, 1.0, 0.0], np.diag([1e-4, 1e-4, 0.0])),
                             1e-4 * np.eye(3))
Z_AT = np.array([0.0, 1.5, 3.0])
for gain in ("kalman", "combined"):
    for inflate in (True, False):
        case(f"update(state_set at a landmark, gain={gain}, inflate={inflate})",
             lambda gain=gain, inflate=inflate: sn.update(AT_LANDMARK, SC.model, Z_AT, "ranges",
                                                          R, gain=gain, inflate=inflate),
             "measurement")
case("update(state_set a point at a landmark)",
     lambda: sn.update(sn.GaussianSet(sn.Ellipsoid.point([0.0, 1.0, 0.0]), np.zeros((3, 3))),
                       SC.model, Z_AT, "ranges", R), "measurement")
case("update_batch(second set at a landmark)",
     lambda: sn.update_batch(np.array([[0.5, 0.5, 0.0], [0.0, 1.0, 0.0]]),
                             np.stack([AT_LANDMARK.mean_set.shape] * 2),
                             np.stack([AT_LANDMARK.cov] * 2), SC.model, "ranges", R,
                             np.stack([Z_AT] * 2)), "measurement")
case("SetOfDensitiesFilter.update(at a landmark)",
     lambda: set_filter(initial_set=AT_LANDMARK).update(Z_AT, "ranges"), "measurement")
case("StructuredSetFilter.update(at a landmark)",
     lambda: structured(AT_LANDMARK).update(Z_AT, "ranges"), "measurement")
case("BiasAugmentedEKF.update(at a landmark)",
     lambda: ekf(initial_mean=np.array([0.0, 1.0, 0.0])).update(Z_AT, "ranges"), "measurement")

# --- ragged nested lists --------------------------------------------------------------
for name in ("landmarks", "inputs_deg", "start"):
    case(f"paper_scenario({name}=ragged)", lambda name=name: paper_scenario(**{name: RAGGED}),
         name)
for name in ("steering_deg", "start"):
    case(f"lane_scenario({name}=ragged)", lambda name=name: lane_scenario(**{name: RAGGED}), name)
for name in ("obstacle", "beacons", "speeds", "turn_rates_deg", "start"):
    case(f"corridor_scenario({name}=ragged)",
         lambda name=name: corridor_scenario(**{name: RAGGED}), name)
case("walking_robot_model(landmarks=ragged)", lambda: walking_robot_model(0.01, RAGGED),
     "landmarks")
case("unicycle_model(beacons=ragged)", lambda: unicycle_model(RAGGED), "beacons")
case("Ellipsoid(center=ragged)", lambda: sn.Ellipsoid(RAGGED, np.eye(2)), "center")
case("Ellipsoid(shape=ragged)", lambda: sn.Ellipsoid([0.0, 0.0], RAGGED), "shape")
case("GaussianSet(cov=ragged)", lambda: sn.GaussianSet(E2, RAGGED), "cov")
case("predict(u=ragged)", lambda: sn.predict(S0, SC.model, RAGGED, SC.noise_cov, SC.bias_set),
     "u")
case("update(z=ragged)", lambda: sn.update(S0, SC.model, RAGGED, "ranges", R), "z")
case("predict_batch(inputs=ragged)",
     lambda: sn.predict_batch(S0.center[None], S0.mean_set.shape[None], S0.cov[None], RAGGED,
                              SC.model, SC.noise_cov, SC.bias_set), "inputs")
case("predict_batch(centers=ragged)",
     lambda: sn.predict_batch([[0.0, 0.0, 0.0], [0.0]], np.eye(3)[None], np.eye(3)[None], [0.0],
                              SC.model, SC.noise_cov, SC.bias_set), "centers")
case("Sensor(noise_cov=ragged)", lambda: Sensor("ranges", 7, RAGGED), "noise_cov")
case("SimulatedPlant(fixed_bias=ragged)",
     lambda: SimulatedPlant(SC.model, S0, SC.noise_cov, SC.bias_set, fixed_bias=RAGGED),
     "fixed_bias")
case("ContinuousPlanner.solve(warm_start=ragged)",
     lambda: pl.ContinuousPlanner().solve(box_problem(), S0, warm_start=RAGGED), "warm_start")
case("HalfPlane(normal=ragged)", lambda: HalfPlane(RAGGED, 0.0), "normal")
case("Polygon(vertices=ragged)", lambda: Polygon([[0, 0], [1, 0], [0]]), "vertices")
case("Segment(start=ragged)", lambda: Segment(RAGGED, [1.0, 0.0]), "start")
case("exact_distance_batch(centers=ragged)",
     lambda: sd.exact_distance_batch([[0.0, 1.0], [0.0]], np.eye(2)[None], WALL), "centers")
case("Model.step(x=ragged)", lambda: SC.model.step(RAGGED, [0.0]), "x")
case("Model.jacobians(x=ragged)", lambda: SC.model.jacobians(RAGGED, [0.0]), "x")
case("Model.measure(x=ragged)", lambda: SC.model.measure(RAGGED, "ranges"), "x")
case("Polygon.from_inequalities(A=ragged)", lambda: Polygon.from_inequalities(RAGGED, [1, 1]),
     "A")
case("as_float_array(value=ragged)", lambda: as_float_array(RAGGED, "value"), "value")
case("MultiStagePlanner(branches=ragged)", lambda: pl.MultiStagePlanner(branches=RAGGED),
     "branches")

# --- IPOPT options ----------------------------------------------------------------------
for label, options in [
    ("unknown name", {"bogus_option": 1}),
    ("unknown prefixed name", {"ipopt.bogus_option": 1}),
    ("a string for an integer option", {"max_iter": "lots"}),
    ("a string for a number option", {"tol": "x"}),
    ("a number for a string option", {"mu_strategy": 2}),
    ("a refused string setting", {"mu_strategy": "bogus"}),
    ("a float for an integer option", {"print_level": 2.5}),
    ("an integral float for an integer option", {"max_iter": 50.0}),
    ("a bool for an IPOPT option", {"max_iter": True}),
    ("a string for CasADi's bool option", {"print_time": "yes"}),
    ("a list value", {"tol": [1e-8]}),
    ("a key that is not a string", {1: 2}),
    ("a bad option among good ones", {"max_iter": 50, "tol": 1e-8, "nonsense": 1.0}),
]:
    case(f"ContinuousPlanner(ipopt_options={label})",
         lambda options=options: pl.ContinuousPlanner(ipopt_options=options), "ipopt_options")

# --- other options mappings: keywords a scenario method forwards ------------------------
for label, call, argument in [
    ("WalkingRobot.problem(bogus=1)", lambda: SC.problem(bogus=1), "bogus"),
    ("WalkingRobot.problem(inputs=...) set by the scenario", lambda: SC.problem(inputs=None),
     "inputs"),
    ("WalkingRobot.set_filter(bogus=1)", lambda: SC.set_filter(bogus=1), "bogus"),
    ("WalkingRobot.set_filter(bogus=1), structured",
     lambda: paper_scenario(bias_model="constant").set_filter(bogus=1), "bogus"),
    ("LaneScenario.problem(bogus=1)", lambda: lane_scenario().problem(bogus=1), "bogus"),
    ("LaneScenario.set_filter(bogus=1)", lambda: lane_scenario().set_filter(bogus=1), "bogus"),
    ("CorridorScenario.problem(bogus=1)", lambda: corridor_scenario().problem(bogus=1), "bogus"),
    ("compare_distances(bogus=1)",
     lambda: sd.compare_distances(sd.random_ellipsoids(2), [WALL], bogus=1), "bogus"),
    ("backend_names(exact='x')", lambda: sd.backend_names(exact="x"), "exact"),
    ("exact_backends_for(wall='x')", lambda: sd.exact_backends_for("x"), "wall"),
    ("CountingDistance(function='x')", lambda: sd.CountingDistance("x"), "function"),
    ("approximate_distance(bogus=1)",
     lambda: sd.approximate_distance(E2, WALL, "sampled", bogus=1), "distance"),
]:
    case(label, call, argument)

# --- the plants of the scenarios --------------------------------------------------------
PLANT = (SC.model, S0, SC.noise_cov, SC.bias_set, (), (40, 120))
case("SurveyErrorPlant(offset_bound='x')",
     lambda: SurveyErrorPlant(*PLANT, [[0.0, 1.0]], "x"), "offset_bound")
case("SurveyErrorPlant(landmarks=ragged)",
     lambda: SurveyErrorPlant(*PLANT, RAGGED, 0.01), "landmarks")
case("SurveyErrorPlant(landmarks=[])", lambda: SurveyErrorPlant(*PLANT, [], 0.01), "landmarks")
def _reset_plant():
    plant = SC.plant()
    plant.reset(0, 5)
    return plant


case("SimulatedPlant.bias(step='x')", lambda: _reset_plant().bias("x"), "step")
case("SimulatedPlant.step(step=1.0)", lambda: _reset_plant().step(1.0, [0.0]), "step")
case("SimulatedPlant.measurements(step=5) of a 5-step run",
     lambda: _reset_plant().measurements(5), "step")
case("SimulatedPlant.step(step=0) before reset", lambda: SC.plant().step(0, [0.0]), "step")
case("Model.measurement_dim(name=3)", lambda: SC.model.measurement_dim(3), "name")
case("Model.measure(name='bogus')", lambda: SC.model.measure(S0.center, "bogus"), "name")
case("DriftingSensorPlant(bias_bound='x')", lambda: DriftingSensorPlant(*PLANT, "x", 0.01),
     "bias_bound")
case("DriftingSensorPlant(bias_walk=-1)", lambda: DriftingSensorPlant(*PLANT, 0.1, -1.0),
     "bias_walk")

# --- an empty Ellipsoid -----------------------------------------------------------------
case("Ellipsoid(center=zeros(0), shape=zeros((0, 0)))",
     lambda: sn.Ellipsoid(np.zeros(0), np.zeros((0, 0))), "center")
case("Ellipsoid(center=[], shape=zeros((0, 0)))", lambda: sn.Ellipsoid([], np.zeros((0, 0))),
     "center")
case("Ellipsoid.ball(center=[])", lambda: sn.Ellipsoid.ball([], 1.0), "center")
case("Ellipsoid.point(center=[])", lambda: sn.Ellipsoid.point([]), "center")
case("Ellipsoid.from_semi_axes(center=[])", lambda: sn.Ellipsoid.from_semi_axes([], []),
     "center")


# --- a reward returning -inf ------------------------------------------------------------
class MinusInfinity(fm.SetReward):
    """Every set scores ``-inf`` (stated numerically and symbolically)."""

    state_sup = 0.0

    def state_values(self, centers, shapes, covs, distance):
        return np.full(len(centers), -np.inf)

    def symbolic(self, center, shape, cov):
        return -np.inf + 0.0 * center[0]


class MinusInfiniteInput(fm.SetReward):
    """States score 0, every input ``-inf``."""

    state_sup = 0.0
    input_sup = 0.0

    def state_values(self, centers, shapes, covs, distance):
        return np.zeros(len(centers))

    def input_values(self, inputs):
        return np.full(len(inputs), -np.inf)


MEMBER_INF = fm.WorstMemberReward(lambda means, covs: np.full(len(means), -np.inf), state_sup=0.0)
EVALUATE = "formulations/planning.py: PlanningProblem.evaluate refuses it without argument "
# a WorstMemberReward refuses its member rewards' -inf itself, naming member_reward
for name, reward, at_fault in [("SetReward", MinusInfinity(), "stage_reward"),
                               ("WorstMemberReward", MEMBER_INF, "member_reward")]:
    case(f"PlanningProblem.evaluate(stage_reward {name} -inf)",
         lambda reward=reward: box_problem(reward, SC.inputs).evaluate(S0, [0.0, 0.0]),
         at_fault)
    case(f"DiscreteMaxMinPlanner.solve(stage_reward {name} -inf)",
         lambda reward=reward: pl.DiscreteMaxMinPlanner().solve(box_problem(reward, SC.inputs),
                                                                S0), at_fault)
    case(f"MultiStagePlanner.solve(stage_reward {name} -inf)",
         lambda reward=reward: pl.MultiStagePlanner().solve(box_problem(reward, SC.inputs), S0),
         at_fault)
case("WorstMemberReward.state_values(member_reward -inf)",
     lambda: MEMBER_INF.state_values(S0.center[None], S0.mean_set.shape[None], S0.cov[None],
                                     None), "member_reward")
case("ContinuousPlanner.solve(stage_reward -inf)",
     lambda: pl.ContinuousPlanner().solve(box_problem(MinusInfinity()), S0, warm_start=[0, 0]),
     "stage_reward")
case("DiscreteMaxMinPlanner.solve(input reward -inf)",
     lambda: pl.DiscreteMaxMinPlanner().solve(box_problem(MinusInfiniteInput(), SC.inputs), S0),
     "stage_reward")


def _folders():
    return sorted(os.listdir())


@pytest.mark.parametrize("label, call, argument", [
    pytest.param(*c, id=c[0], marks=[pytest.mark.xfail(strict=True, reason=BLOCKED[c[0]])]
                 if c[0] in BLOCKED else []) for c in CASES])
def test_a_bad_input_is_refused_naming_its_argument(label, call, argument):
    before = _folders()
    with pytest.raises(SetnmpcError) as info:
        call()
    err = info.value
    # a ValueError/TypeError; a PlanningError (a RuntimeError) for a reward failing in a tree
    assert isinstance(err, (ValueError, TypeError, sn.PlanningError)), (label, type(err))
    origin = Path(info.traceback[-1].path).resolve()
    assert ROOT in origin.parents and ".venv" not in origin.parts, (label, origin)
    assert getattr(err, "argument", None) == argument, (label, getattr(err, "argument", None),
                                                        str(err))
    assert _folders() == before, label


def test_every_case_has_its_own_label():
    labels = [c[0] for c in CASES]
    assert len(set(labels)) == len(labels)


def test_a_ragged_list_is_called_ragged():
    with pytest.raises(sn.InvalidTypeError, match="ragged nested sequence"):
        paper_scenario(landmarks=RAGGED)


def test_the_singular_measurement_names_the_batch_item():
    with pytest.raises(sn.BatchError, match=r"cannot be linearized .* batch index 1") as info:
        sn.update_batch(np.array([[0.5, 0.5, 0.0], [0.0, 1.0, 0.0]]),
                        np.stack([AT_LANDMARK.mean_set.shape] * 2),
                        np.stack([AT_LANDMARK.cov] * 2), SC.model, "ranges", R,
                        np.stack([Z_AT] * 2))
    assert (info.value.batch_index, info.value.argument) == (1, "measurement")
    # a set that stays away from the landmarks is updated as before
    away = sn.update(S0, SC.model, SC.model.measure(S0.center, "ranges"), "ranges", R)
    assert np.all(np.isfinite(away.center))


@pytest.mark.parametrize("inflate", [True, False])
def test_an_empty_batch_has_an_empty_prediction(inflate):
    n, nd, nw = SC.model.nx, SC.model.nd, SC.model.nw
    for inputs in (np.zeros((0, 1)), [0.0]):
        out = sn.predict_batch(np.zeros((0, n)), np.zeros((0, n, n)), np.zeros((0, n, n)), inputs,
                               SC.model, SC.noise_cov, SC.bias_set, inflate=inflate)
        assert out.centers.shape == (0, n) and out.shapes.shape == out.covs.shape == (0, n, n)
        assert out.residuals.shape == (0,) and out.A.shape == (0, n, n)
        assert out.B_d.shape == (0, n, nd) and out.B_w.shape == (0, n, nw)
        assert (out.remainders is None) == (not inflate)
        assert inflate is False or out.remainders.shape == (0, n)
    # an empty batch still checks its arguments
    with pytest.raises(sn.DimensionError) as info:
        sn.predict_batch(np.zeros((0, n)), np.zeros((1, n, n)), np.zeros((0, n, n)), [0.0],
                         SC.model, SC.noise_cov, SC.bias_set)
    assert info.value.argument == "shapes"


@pytest.mark.parametrize("inflate", [True, False])
def test_an_empty_batch_has_an_empty_update(inflate):
    n, k = SC.model.nx, 3
    for z in (np.zeros((0, k)), np.ones(k), None):
        out = sn.update_batch(np.zeros((0, n)), np.zeros((0, n, n)), np.zeros((0, n, n)),
                              SC.model, "ranges", R, z, inflate=inflate)
        assert out.centers.shape == (0, n) and out.shapes.shape == out.covs.shape == (0, n, n)
        assert out.gains.shape == (0, n, k) and out.H.shape == (0, k, n)
        assert out.h0.shape == (0, k) and out.residuals.shape == (0,)
        assert (out.remainders is None) == (not inflate)
    with pytest.raises(sn.DimensionError) as info:
        sn.update_batch(np.zeros((0, n)), np.zeros((0, n, n)), np.zeros((0, n, n)), SC.model,
                        "ranges", R, np.ones(k + 1))
    assert info.value.argument == "z"


def test_the_zero_dimensional_ellipsoid_is_the_bias_set_of_a_model_without_one():
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    model = sn.Model(x, u, None, None, x + u)
    none = sn.Ellipsoid.zero_dimensional()
    assert none.dim == 0 and none.center.shape == (0,) and none.shape.shape == (0, 0)
    out = sn.predict(sn.GaussianSet(sn.Ellipsoid([1.0], [[0.25]]), [[0.1]]), model, [0.5],
                     np.zeros((0, 0)), none)
    assert out.center.tolist() == [1.5]
    np.testing.assert_allclose(out.mean_set.shape, [[0.25]], rtol=1e-12)
    np.testing.assert_allclose(out.cov, [[0.1]], rtol=1e-12)


def test_good_ipopt_options_reach_the_solver():
    planner = pl.ContinuousPlanner(ipopt_options={"max_iter": 50, "ipopt.tol": 1e-8,
                                                  "mu_strategy": "adaptive", "print_time": False})
    assert planner._options["ipopt.max_iter"] == 50
    assert planner._options["ipopt.tol"] == 1e-8
    assert planner._options["ipopt.mu_strategy"] == "adaptive"
    assert planner._options["print_time"] is False
    plan = planner.solve(box_problem(), S0)
    assert np.isfinite(plan.value)


@pytest.mark.parametrize("options, says", [
    ({"bogus_option": 1}, "IPOPT has no option 'bogus_option'"),
    ({"max_iter": "lots"}, r"\['max_iter'\] must be an integer"),
    ({"tol": "x"}, r"\['tol'\] must be a number"),
    ({"print_level": 2.5}, r"\['print_level'\] is an integer option"),
    ({"mu_strategy": "bogus"}, r"\['mu_strategy'\] = 'bogus' is refused by IPOPT"),
])
def test_the_ipopt_error_names_the_option(options, says):
    with pytest.raises(SetnmpcError, match=says):
        pl.ContinuousPlanner(ipopt_options=options)


def test_the_missing_extra_hint_gives_both_install_lines(monkeypatch):
    import sys

    from setnmpc.errors import require_optional

    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(sn.MissingDependencyError) as info:
        require_optional("pandas", "pandas", "to_pandas()")
    message = str(info.value)
    assert "pip install 'setnmpc[pandas]' (from PyPI)" in message
    assert 'pip install ".[pandas]" (in a clone' in message
    assert (info.value.package, info.value.extra) == ("pandas", "pandas")


@pytest.mark.parametrize("body, argument, kind", [
    ('[scenario]\nstep_size = "x"', "step_size", sn.InvalidTypeError),
    ('[scenario]\nbias_bound_deg = "x"', "bias_bound_deg", sn.InvalidTypeError),
    ('[scenario]\nheading_cap_deg = "x"', "heading_cap_deg", sn.InvalidTypeError),
    ('[simulation]\nset_kappa = "x"', "set_kappa", sn.InvalidTypeError),
    ('[scenario]\nlandmarks = [[0.0, 1.0], [1.0]]', "landmarks", sn.InvalidTypeError),
    ('[scenario]\nstart = ["a", "b", "c"]', "start", sn.InvalidTypeError),
    ('[scenario]\ninputs_deg = [[1.0], [2.0, 3.0]]', "inputs_deg", sn.InvalidTypeError),
    ('base = "lane"\n[scenario]\nsteering_deg = [[1.0], [2.0, 3.0]]', "steering_deg",
     sn.InvalidTypeError),
    ('base = "corridor"\n[scenario]\nobstacle = [[1.0], [2.0, 3.0]]', "obstacle",
     sn.InvalidTypeError),
    ("[scenario]\nlandmarks = []", "landmarks", sn.InvalidInputError),
    ("[scenario]\nstep_size = -0.01", "step_size", sn.InvalidInputError),
    ("[scenario]\nbogus = 1", "bogus", sn.InvalidInputError),
    ("[simulation]\nsteps = 0", "steps", sn.InvalidInputError),
], ids=lambda v: v if isinstance(v, str) and "\n" not in v else None)
def test_a_scenario_file_names_the_key_at_fault(tmp_path, body, argument, kind):
    folder = tmp_path / "inputs"
    folder.mkdir()
    path = folder / "bad.toml"
    path.write_text(f'name = "bad"\n{body}\n', encoding="utf-8")
    with pytest.raises(kind) as info:
        ex.load_scenario(path).build()
    assert info.value.argument == argument, str(info.value)
    assert str(path) in str(info.value)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["bad.toml", "inputs"]


@pytest.mark.parametrize("factory, name", [
    (paper_scenario, "horizon"), (paper_scenario, "measurement_period"),
    (paper_scenario, "drift_period"), (lane_scenario, "substeps"), (lane_scenario, "horizon"),
    (corridor_scenario, "measurement_period"), (corridor_scenario, "horizon")])
def test_a_numpy_integer_is_an_integer(factory, name):
    """Not a false rejection: ``np.int64(3)`` is an integer field's value (kept as an int)."""
    default = next(f.default for f in dataclasses.fields(factory(**{}).parameters)
                   if f.name == name)
    value = getattr(factory(**{name: np.int64(default)}).parameters, name)
    assert type(value) is int and value == default
    with pytest.raises(sn.InvalidTypeError) as info:
        factory(**{name: float(default)})
    assert info.value.argument == name


@pytest.mark.parametrize("factory, name", [
    (lane_scenario, "steering_deg"), (lane_scenario, "start"), (corridor_scenario, "speeds"),
    (corridor_scenario, "turn_rates_deg"), (corridor_scenario, "beacons"),
    (corridor_scenario, "obstacle"), (paper_scenario, "landmarks"), (paper_scenario, "inputs_deg"),
    (paper_scenario, "start")])
def test_a_numpy_array_is_a_sequence(factory, name):
    """Not a false rejection: a numpy array where a tuple is the default (``if not array``
    raised numpy's ambiguous-truth ValueError for the lane's steering angles)."""
    default = next(f.default for f in dataclasses.fields(factory(**{}).parameters)
                   if f.name == name)
    built = factory(**{name: np.asarray(default)})
    np.testing.assert_array_equal(np.asarray(getattr(built.parameters, name)), default)


def test_an_empty_batch_predicts_to_an_empty_batch():
    c, x, cov = SC.problem(horizon=2).predict_step(np.zeros((0, 3)), np.zeros((0, 3, 3)),
                                                   np.zeros((0, 3, 3)), np.zeros((0, 1)), 1)
    assert (c.shape, x.shape, cov.shape) == ((0, 3), (0, 3, 3), (0, 3, 3))
