"""A hostile trial of the public API: every bad input fails with a typed error.

Each case hands one malformed or out-of-range value to a public constructor or
function (or a TOML scenario, a CLI-level helper) and must raise an error of the
:mod:`setnmpc.errors` family — a subclass of ``ValueError``/``TypeError`` that names
the argument — from the toolkit's own code, never a traceback from inside numpy,
CasADi or pathlib, and never a silently accepted value. The cases cover the core,
the walls, the distances, the planning problem, the planners and the experiments.

Every case states what it is about: a label ``f(arg=...)`` (or ``f(arg ...)``) names
the argument ``arg`` the error's ``argument`` attribute must name; other cases give
``argument=`` or, where the toolkit reports a key of a file or a joint condition
without an argument attribute, ``match=`` (a regular expression the message must
match). No case may create a file or folder: inputs it needs are written under its
own temporary folder's ``inputs/``, and everything else is checked unchanged.
"""

import inspect
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest

import formulations as fm
import setnmpc as sn
import solvers.distance as sd
import solvers.experiments as ex
import solvers.planning as pl
from formulations import HalfPlane, Line, Polygon, Segment, Walls
from formulations.scenarios import paper_scenario
from setnmpc.errors import SetnmpcError

SC = paper_scenario()
E2 = sn.Ellipsoid([0.0, 1.0], np.diag([0.1, 0.2]))
S0 = SC.initial_set
WALL = HalfPlane([0.0, 1.0], 0.0)
REWARD = fm.WallFollowingReward(wall=WALL, safety_distance=0.05)


def problem(**kw):
    base = dict(
        model=SC.model,
        noise_cov=SC.noise_cov,
        bias_set=SC.bias_set,
        horizon=2,
        stage_reward=REWARD,
        inputs=SC.inputs,
    )
    base.update(kw)
    return fm.PlanningProblem(**base)


NAN = float("nan")
BAD_ARRAY = {
    "None": None,
    "str": "abc",
    "nan": [NAN, 0.0],
    "inf": [np.inf, 0.0],
    "obj": object(),
    "ragged": [[1.0], [1.0, 2.0]],
    "complex": [1j, 0.0],
    "empty": [],
}
BAD_MATRIX = {
    "None": None,
    "str": "abc",
    "nan": [[NAN, 0], [0, 1]],
    "nonsym": [[1.0, 0.5], [0.0, 1.0]],
    "neg": [[-1.0, 0], [0, 1]],
    "shape3": np.eye(3),
    "vec": [1.0, 2.0],
    "tiny_nonsym": [[1e-12, 1e-13], [0, 1e-12]],
    "tiny_neg": [[1e-18, 0], [0, -9e-9]],
    "empty": [],
    "complex": [[1j, 0], [0, 1]],
}
#: Why each bad matrix is refused (the check its case must reach).
MATRIX_WHY = {
    "None": "must be a matrix", "str": "array of numbers", "nan": "NaN or inf",
    "nonsym": "must be symmetric", "neg": "positive semi-definite", "shape3": "rows",
    "vec": "must be a matrix", "tiny_nonsym": "must be symmetric",
    "tiny_neg": "positive semi-definite", "empty": "must be a matrix",
    "complex": "array of numbers",
}


def _embed3(value):
    """A 2x2 bad matrix as the 3x3 a 3-state model needs (its defect kept)."""
    if isinstance(value, list) and len(value) == 2 and all(
            isinstance(r, list) and len(r) == 2 for r in value):
        out = [[*row, 0] for row in value]
        return [*out, [0, 0, value[1][1]]]
    return value


#: The bad matrices for a 3-state model (noise covariances of the walking robot).
BAD_MATRIX3 = {k: _embed3(v) for k, v in BAD_MATRIX.items() if k != "shape3"}
BAD_INT = {
    "float": 1.5,
    "neg": -1,
    "str": "3",
    "bool": True,
    "None": None,
    "nan": NAN,
    "inf": math.inf,
    "zero": 0,
}
BAD_FLOAT = {
    "nan": NAN,
    "inf": math.inf,
    "neg": -1.0,
    "str": "x",
    "None": None,
    "list": [1.0],
    "bool": True,
    "complex": 1j,
}

CASES = []
#: What each case's error must name, by label: ``(argument or None, regex or None)``.
STATED = {}


def case(label, fn, argument=None, match=None):
    """Add a case. ``argument`` (default: the argument the label names, ``f(arg=...)``)
    is what the error's ``argument`` must be; ``match`` a regex its message must match."""
    if argument is None and match is None:
        found = re.match(r"[\w.]+\((\w+)[= ]", label)
        argument = found.group(1) if found else None   # RESTATED must then say
    CASES.append((label, fn))
    STATED[label] = (argument, match)


def inputs(tmp, name, text):
    """Write an input file of a case under ``tmp/inputs`` and return its path."""
    folder = tmp / "inputs"
    folder.mkdir(exist_ok=True)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return str(path)


# --- core -------------------------------------------------------------------------
for k, v in BAD_ARRAY.items():
    case(f"Ellipsoid(center={k})", lambda v=v: sn.Ellipsoid(v, np.eye(2)))
for k, v in BAD_MATRIX.items():
    case(f"Ellipsoid(shape={k})", lambda v=v: sn.Ellipsoid([0.0, 0.0], v), "shape",
         MATRIX_WHY[k])
for k, v in BAD_MATRIX.items():
    case(f"GaussianSet(cov={k})", lambda v=v: sn.GaussianSet(E2, v), "cov", MATRIX_WHY[k])
case("GaussianSet(mean_set=array)", lambda: sn.GaussianSet(np.zeros(2), np.eye(2)))
for k, v in BAD_ARRAY.items():
    case(f"from_semi_axes(semi_axes={k})", lambda v=v: sn.Ellipsoid.from_semi_axes([0, 0], v))
case(
    "from_semi_axes(directions nonorth)",
    lambda: sn.Ellipsoid.from_semi_axes([0, 0], [1, 1], [[1, 0], [1, 1]]),
)
case("contains(points=str)", lambda: E2.contains("ab"))
case(
    "Filter(bias_set dim)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, E2, mn),
)
case(
    "predict_step(inputs 1-D)",
    lambda: problem().predict_step(
        S0.center[None], S0.mean_set.shape[None], S0.cov[None], np.zeros(1), 1
    ),
)
case(
    "predict_step(shapes nonsym)",
    lambda: problem().predict_step(
        S0.center[None], np.triu(np.ones((3, 3)))[None], S0.cov[None], np.zeros((1, 1)), 1
    ),
)
case(
    "predict_step(step=1.5)",
    lambda: problem().predict_step(
        S0.center[None], S0.mean_set.shape[None], S0.cov[None], np.zeros((1, 1)), 1.5
    ),
)
case("contains(tol=nan)", lambda: E2.contains([0, 1], tol=NAN))
case("project(indices=1.5)", lambda: E2.project([0.5]))
case("project(indices=dup)", lambda: E2.project([0, 0]))
case("Ellipsoid.ball(radius=str)", lambda: sn.Ellipsoid.ball([0, 0], "1"))
case(
    "predict_batch(shapes nonsym tiny)",
    lambda: sn.predict_batch(
        np.zeros((1, 3)),
        (1e-9 * np.triu(np.ones((3, 3))))[None],
        np.eye(3)[None],
        [0.0],
        SC.model,
        SC.noise_cov,
        SC.bias_set,
    ),
)
case(
    "predict_batch(covs neg tiny)",
    lambda: sn.predict_batch(
        np.zeros((1, 3)),
        np.eye(3)[None],
        np.diag([1e-18, 1e-18, -9e-9])[None],
        [0.0],
        SC.model,
        SC.noise_cov,
        SC.bias_set,
    ),
)
case("minkowski_sum(method=bogus)", lambda: sn.minkowski_sum(E2, E2, method="bogus"))
case("minkowski_sum(p=-1)", lambda: sn.minkowski_sum(E2, E2, p=-1.0))
case("minkowski_sum(p=nan)", lambda: sn.minkowski_sum(E2, E2, p=NAN))
case("minkowski_sum(e1 vs e2 of another dimension)",
     lambda: sn.minkowski_sum(E2, sn.Ellipsoid([0, 0, 0], np.eye(3))))
case("minkowski_sum(e2=array)", lambda: sn.minkowski_sum(E2, np.eye(2)))
for k, v in BAD_ARRAY.items():
    case(f"predict(u={k})", lambda v=v: sn.predict(S0, SC.model, v, SC.noise_cov, SC.bias_set))
for k, v in BAD_MATRIX3.items():
    case(f"predict(noise_cov={k})", lambda v=v: sn.predict(S0, SC.model, 0.0, v, SC.bias_set),
         "noise_cov", MATRIX_WHY[k])
for k, v in BAD_INT.items():
    case(
        f"predict(points_per_axis={k})",
        lambda v=v: sn.predict(S0, SC.model, 0.0, SC.noise_cov, SC.bias_set, points_per_axis=v),
    )
for k, v in BAD_FLOAT.items():
    case(
        f"predict(jacobian_weight={k})",
        lambda v=v: sn.predict(S0, SC.model, 0.0, SC.noise_cov, SC.bias_set, jacobian_weight=v),
    )
case(
    "predict(inflate=str)",
    lambda: sn.predict(S0, SC.model, 0.0, SC.noise_cov, SC.bias_set, inflate="no"),
)
case("predict(model=None)", lambda: sn.predict(S0, None, 0.0, SC.noise_cov, SC.bias_set))
case("predict(state_set=ell)", lambda: sn.predict(E2, SC.model, 0.0, SC.noise_cov, SC.bias_set))
case("predict(bias_set=array)", lambda: sn.predict(S0, SC.model, 0.0, SC.noise_cov, np.zeros(1)))
case("predict(bias_set dim)", lambda: sn.predict(S0, SC.model, 0.0, SC.noise_cov, E2))
case(
    "predict_batch(centers nan)",
    lambda: sn.predict_batch(
        np.full((1, 3), NAN),
        np.eye(3)[None],
        np.eye(3)[None],
        [0.0],
        SC.model,
        SC.noise_cov,
        SC.bias_set,
    ),
)
case(
    "predict_batch(inputs wrong B)",
    lambda: sn.predict_batch(
        np.zeros((2, 3)),
        np.stack([np.eye(3)] * 2),
        np.stack([np.eye(3)] * 2),
        np.zeros((3, 1)),
        SC.model,
        SC.noise_cov,
        SC.bias_set,
    ),
)
z = np.ones(3)
case("update(z=str)", lambda: sn.update(S0, SC.model, "abc", "ranges", SC.measurement_noise_cov))
case(
    "update(z wrong len)",
    lambda: sn.update(S0, SC.model, [1.0], "ranges", SC.measurement_noise_cov),
)
case(
    "update(measurement=bogus)",
    lambda: sn.update(S0, SC.model, z, "bogus", SC.measurement_noise_cov),
)
case("update(measurement=1.5)", lambda: sn.update(S0, SC.model, z, 1.5, SC.measurement_noise_cov))
case("update(measurement=[0,9])", lambda: sn.update(S0, SC.model, z[:2], [0, 9], np.eye(2)))
case("update(R=neg)", lambda: sn.update(S0, SC.model, z, "ranges", -np.eye(3)))
case(
    "update(gain=bogus)",
    lambda: sn.update(S0, SC.model, z, "ranges", SC.measurement_noise_cov, gain="bogus"),
)
case(
    "update(lam=nan)",
    lambda: sn.update(S0, SC.model, z, "ranges", SC.measurement_noise_cov, lam=NAN),
)
case(
    "update(lam=str)",
    lambda: sn.update(S0, SC.model, z, "ranges", SC.measurement_noise_cov, lam="x"),
)
case(
    "update(measurement_bias=neg)",
    lambda: sn.update(
        S0, SC.model, z, "ranges", SC.measurement_noise_cov, measurement_bias=-np.eye(3)
    ),
)
# filters
mn = {"ranges": SC.measurement_noise_cov}
case(
    "Filter(gain=bogus)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, SC.bias_set, mn, gain="x"),
)
case(
    "Filter(lam=-1)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, SC.bias_set, mn, lam=-1.0),
)
case(
    "Filter(measurement_noise unknown)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, SC.bias_set, {"bogus": np.eye(3)}),
)
case(
    "Filter(validity_limits bad idx)",
    lambda: sn.SetOfDensitiesFilter(
        SC.model, S0, SC.noise_cov, SC.bias_set, mn, validity_limits={7: 1.0}
    ),
)
case(
    "Filter(validity_limits float idx)",
    lambda: sn.SetOfDensitiesFilter(
        SC.model, S0, SC.noise_cov, SC.bias_set, mn, validity_limits={1.5: 1.0}
    ),
)
case(
    "Filter(validity_limits neg)",
    lambda: sn.SetOfDensitiesFilter(
        SC.model, S0, SC.noise_cov, SC.bias_set, mn, validity_limits={0: -1.0}
    ),
)
case(
    "Filter(validity_kappa nan)",
    lambda: sn.SetOfDensitiesFilter(
        SC.model, S0, SC.noise_cov, SC.bias_set, mn, validity_kappa=NAN
    ),
)
case(
    "Filter(points_per_axis=0)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, SC.bias_set, mn, points_per_axis=0),
)
case(
    "Filter.predict(u=nan)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, SC.bias_set, mn).predict([NAN]),
)
case(
    "Filter.update(z=nan)",
    lambda: sn.SetOfDensitiesFilter(SC.model, S0, SC.noise_cov, SC.bias_set, mn).update(
        [NAN, 1, 1], "ranges"
    ),
)


def ekf(**kw):
    return sn.BiasAugmentedEKF(
        **{
            **dict(
                model=SC.model,
                initial_mean=np.zeros(3),
                initial_cov=np.eye(3),
                noise_cov=SC.noise_cov,
                bias_mean=np.zeros(1),
                bias_cov=np.eye(1),
                bias_random_walk=np.array([0.1]),
                measurement_noise=mn,
            ),
            **kw,
        }
    )


case("EKF(initial_mean=nan)", lambda: ekf(initial_mean=[NAN, 0, 0]))
case("EKF(initial_cov=neg)", lambda: ekf(initial_cov=-np.eye(3)))
case("EKF(bias_cov wrong)", lambda: ekf(bias_cov=np.eye(2)))
# (one matrix for a model with one measurement is allowed; a wrong-sized one is not)
case("EKF(measurement_noise 2x2 for 3 ranges)", lambda: ekf(measurement_noise=np.eye(2)),
     argument="measurement_noise['ranges']")
case("EKF.predict(u=nan)", lambda: ekf().predict([NAN]))
case("EKF.update(z=nan)", lambda: ekf().update([NAN, 1, 1], "ranges"))
case("EKF.update(z short)", lambda: ekf().update([1.0], "ranges"))
# --- geometry ---------------------------------------------------------------------
for k, v in BAD_ARRAY.items():
    case(f"HalfPlane(normal={k})", lambda v=v: HalfPlane(v, 0.0))
for k, v in BAD_FLOAT.items():
    if k != "neg":
        case(f"HalfPlane(offset={k})", lambda v=v: HalfPlane([0, 1], v))
case("HalfPlane(normal=0)", lambda: HalfPlane([0, 0], 0.0))
case("Line(normal=str)", lambda: Line("ab", 0.0))
for k, v in BAD_ARRAY.items():
    case(f"Segment(start={k})", lambda v=v: Segment(v, [1.0, 0.0]))
case("Segment(end dims)", lambda: Segment([0, 0], [1, 0, 0]))
case("Polygon(vertices 2 pts)", lambda: Polygon([[0, 0], [1, 0]]))
case("Polygon(vertices nonconvex)", lambda: Polygon([[0, 0], [2, 0], [1, 0.2], [1, 2]]))
case("Polygon(vertices=str)", lambda: Polygon("abc"))
case("Polygon(vertices=None)", lambda: Polygon(None))
case("Polygon(vertices 3d)", lambda: Polygon([[0, 0, 0], [1, 0, 0], [0, 1, 0]]))
case("Polygon(vertices nan)", lambda: Polygon([[0, 0], [1, NAN], [0, 1]]))
case("from_inequalities(unbounded)", lambda: Polygon.from_inequalities([[1, 0]], [1]))
case(
    "from_inequalities(empty)",
    lambda: Polygon.from_inequalities([[1, 0], [-1, 0], [0, 1], [0, -1]], [-1, -1, 1, 1]),
)
case("from_inequalities(b wrong length)", lambda: Polygon.from_inequalities([[1, 0]], [1, 2]))
case("from_inequalities(A=str)", lambda: Polygon.from_inequalities("a", [1]))
case("Walls(walls=[])", lambda: Walls([]))
case("Walls(walls dims)", lambda: Walls([WALL, HalfPlane([0, 0, 1], 0)]))
case("Walls(walls=None)", lambda: Walls(None))
case("Walls(walls=[1])", lambda: Walls([1]))
case("project(points=str)", lambda: WALL.project("ab"))
case("project(points 3d)", lambda: WALL.project([1, 2, 3]))
case("min_dot(directions=nan)", lambda: WALL.min_dot([NAN, 1]))
case("distance_to(points=None)", lambda: WALL.distance_to(None))
case("contains(tol=-1)", lambda: WALL.contains([0, 1], tol=-1))
# --- distances --------------------------------------------------------------------
case("exact_distance(ellipsoid=array)", lambda: sd.exact_distance(np.eye(2), WALL))
case("exact_distance(wall=array)", lambda: sd.exact_distance(E2, np.eye(2)))
case("exact_distance(method=bogus)", lambda: sd.exact_distance(E2, WALL, method="bogus"))
case("exact_distance(method=center)", lambda: sd.exact_distance(E2, WALL, method="center"))
case("exact_distance(method=edges halfplane)", lambda: sd.exact_distance(E2, WALL, method="edges"))
case("exact_distance(ellipsoid dims)",
     lambda: sd.exact_distance(sn.Ellipsoid([0, 0, 0], np.eye(3)), WALL))
case("exact_distance(full_output=str)", lambda: sd.exact_distance(E2, WALL, full_output="yes"))
case(
    "exact_distance_batch(centers str)",
    lambda: sd.exact_distance_batch("ab", np.eye(2)[None], WALL),
)
case(
    "exact_distance_batch(shapes nonsym tiny)",
    lambda: sd.exact_distance_batch(
        np.zeros((1, 2)), np.array([[[1e-12, 1e-13], [0, 1e-12]]]), WALL
    ),
)
case(
    "exact_distance_batch(shapes neg tiny)",
    lambda: sd.exact_distance_batch(np.zeros((1, 2)), np.array([[[1e-18, 0], [0, -9e-9]]]), WALL),
)
case(
    "exact_distance_batch(fallback=str)",
    lambda: sd.exact_distance_batch(np.zeros((1, 2)), np.eye(2)[None], WALL, fallback="x"),
)
case(
    "exact_distance_batch(strict=str)",
    lambda: sd.exact_distance_batch(np.zeros((1, 2)), np.eye(2)[None], WALL, strict="x"),
)
case(
    "approximate_distance(distance option bogus)",
    lambda: sd.approximate_distance(E2, WALL, "sampled", bogus=1),
)
case(
    "approximate_distance(num_samples=4.5)",
    lambda: sd.approximate_distance(E2, WALL, "sampled", num_samples=4.5),
)
case(
    "approximate_distance(num_samples=2)",
    lambda: sd.approximate_distance(E2, WALL, "sampled", num_samples=2),
)
case("approximate_distance(method=socp)", lambda: sd.approximate_distance(E2, WALL, "socp"))
case(
    "approximate_distance(rng=str)",
    lambda: sd.approximate_distance(
        sn.Ellipsoid([0, 0, 5], np.eye(3)), HalfPlane([0, 0, 1], 0), "sampled", rng="x"
    ),
)
case("distance_function(distance=bogus)", lambda: sd.distance_function("bogus"))
case("random_ellipsoids(n=1.5)", lambda: sd.random_ellipsoids(1.5))
case("random_ellipsoids(dim=0)", lambda: sd.random_ellipsoids(3, dim=0))
case("random_ellipsoids(box=nan)", lambda: sd.random_ellipsoids(3, box=NAN))
case("random_ellipsoids(max_semi_axis=-1)", lambda: sd.random_ellipsoids(3, max_semi_axis=-1))
case("Segment(start=[], end=[])", lambda: Segment([], []))
case("exact_distance_batch(centers ragged)",
     lambda: sd.exact_distance_batch([[0.0, 1.0], [0.0]], np.eye(2)[None], WALL))
case("exact_distance_batch(shapes ragged)",
     lambda: sd.exact_distance_batch(np.zeros((1, 2)), [[[1.0, 0.0], [0.0]]], WALL))
case("approximate_distance(rng=-1) 2-D",
     lambda: sd.approximate_distance(E2, WALL, "sampled", rng=-1))
case("approximate_distance(rng=True)",
     lambda: sd.approximate_distance(E2, WALL, "sampled", rng=True))
case("approximate_distance(rng=-3) 3-D",
     lambda: sd.approximate_distance(sn.Ellipsoid([0, 0, 5], np.eye(3)), HalfPlane([0, 0, 1], 0),
                                     "sampled", rng=-3))
case("compare_distances(walls=[])", lambda: sd.compare_distances(sd.random_ellipsoids(3), []))
case(
    "compare_distances(methods=bogus)",
    lambda: sd.compare_distances(sd.random_ellipsoids(3), [WALL], methods=["bogus"]),
)
case(
    "compare_distances(repeats=0)",
    lambda: sd.compare_distances(sd.random_ellipsoids(3), [WALL], repeats=0),
)
case(
    "compare_distances(exact=center)",
    lambda: sd.compare_distances(sd.random_ellipsoids(3), [WALL], exact="center"),
)


# --- formulations -----------------------------------------------------------------
def rw(**kw):
    return fm.WallFollowingReward(**{**dict(wall=WALL, safety_distance=0.05), **kw})


for k, v in BAD_FLOAT.items():
    case(f"Reward(safety_distance={k})", lambda v=v: rw(safety_distance=v))
    case(f"Reward(alpha={k})", lambda v=v: rw(alpha=v))
    case(f"Reward(kappa={k})", lambda v=v: rw(kappa=v))
    case(f"Reward(penalty_value={k})", lambda v=v: rw(penalty_value=v))
case("Reward(wall=array)", lambda: rw(wall=np.eye(2)))
case("Reward(position_indices float)", lambda: rw(position_indices=(0.7, 1.2)))
case("Reward(position_indices dup)", lambda: rw(position_indices=(0, 0)))
case("Reward(position_indices 3 for 2d wall)", lambda: rw(position_indices=(0, 1, 2)))
case("Reward(heading_index=1.5)", lambda: rw(heading_index=1.5))
case("Reward(penalty=bogus)", lambda: rw(penalty="bogus"))
case("wall_depths(wall=str)", lambda: fm.wall_depths(np.zeros((1, 2)), np.zeros((1, 2, 2)), "w"))
case("wall_depths(centers 3-D, 2-D wall)",
     lambda: fm.wall_depths(np.zeros((1, 3)), np.zeros((1, 3, 3)), HalfPlane([0, 1], 0)))
case("wall_depths(shapes (1, 2))",
     lambda: fm.wall_depths(np.zeros((1, 2)), np.zeros((1, 2)), HalfPlane([0, 1], 0)))
case("wall_depths(centers nan)",
     lambda: fm.wall_depths(np.full((1, 2), NAN), np.zeros((1, 2, 2)), HalfPlane([0, 1], 0)))
case("wall_depths(shapes=str)",
     lambda: fm.wall_depths(np.zeros((1, 2)), "x", HalfPlane([0, 1], 0)))
case("Reward(use=bogus)", lambda: rw(use="bogus"))
case("Reward(heading_cap=-1)", lambda: rw(heading_cap=-1.0))
case("Reward(heading_cap=nan)", lambda: rw(heading_cap=NAN))
case("Reward(wall_heading=nan)", lambda: rw(wall_heading=NAN))
for k, v in BAD_INT.items():
    case(f"Problem(horizon={k})", lambda v=v: problem(horizon=v))
    case(f"Problem(points_per_axis={k})", lambda v=v: problem(points_per_axis=v))
for k, v in BAD_MATRIX3.items():
    case(f"Problem(noise_cov={k})", lambda v=v: problem(noise_cov=v), "noise_cov",
         MATRIX_WHY[k])
case("Problem(model=None)", lambda: problem(model=None))
case("Problem(bias_set=array)", lambda: problem(bias_set=np.zeros(1)))
case("Problem(bias_set dim)", lambda: problem(bias_set=E2))
case("Problem(stage_reward=None)", lambda: problem(stage_reward=None))
case("Problem(stage_reward=fn)", lambda: problem(stage_reward=lambda s: 0))
case("Problem(terminal_reward=1)", lambda: problem(terminal_reward=1))
case("Problem(inputs=[])", lambda: problem(inputs=[]))
case("Problem(inputs=nan)", lambda: problem(inputs=[NAN, 0.0]))
case("Problem(inputs=str)", lambda: problem(inputs="abc"))
case("Problem(inputs wrong nu)", lambda: problem(inputs=np.zeros((3, 2))))
case(
    "Problem(input_bounds=swap)", lambda: problem(input_bounds=(np.array([1.0]), np.array([-1.0])))
)
case("Problem(input_bounds=nan)", lambda: problem(input_bounds=(np.array([NAN]), np.array([1.0]))))
case("Problem(input_bounds=3)", lambda: problem(input_bounds=3))
case("Problem(gain=bogus)", lambda: problem(gain="bogus"))
case("Problem(gain_weight=-1)", lambda: problem(gain_weight=-1.0))
case("Problem(jacobian_weight=nan)", lambda: problem(jacobian_weight=NAN))
case("Problem(inflate=str)", lambda: problem(inflate="no"))
case("Problem(measurements=[1])", lambda: problem(measurements=(1,)))
for k, v in BAD_INT.items():
    if k != "zero":
        case(
            f"Scheduled(step={k})",
            lambda v=v: fm.ScheduledMeasurement(v, "ranges", SC.measurement_noise_cov),
        )
case(
    "Scheduled(name=bogus) in problem",
    lambda: problem(measurements=(fm.ScheduledMeasurement(1, "bogus", np.eye(3)),)),
)
case(
    "Scheduled(step beyond horizon)",
    lambda: problem(measurements=(fm.ScheduledMeasurement(5, "ranges", SC.measurement_noise_cov),)),
)
case("Scheduled(noise_cov neg)", lambda: fm.ScheduledMeasurement(1, "ranges", -np.eye(3)))
case(
    "Scheduled(noise_cov wrong dim) in problem",
    lambda: problem(measurements=(fm.ScheduledMeasurement(1, "ranges", np.eye(2)),)),
)
case("Scheduled(name=1)", lambda: fm.ScheduledMeasurement(1, 1, np.eye(3)))
case(
    "WorstMember(points_per_axis=0)",
    lambda: fm.WorstMemberReward(lambda m, c: m[:, 0], points_per_axis=0),
)
case("WorstMember(member_reward=1)", lambda: fm.WorstMemberReward(1))
case(
    "WorstMember(state_sup=nan)", lambda: fm.WorstMemberReward(lambda m, c: m[:, 0], state_sup=NAN)
)
# --- planners ---------------------------------------------------------------------
case("Discrete(distance=bogus)", lambda: pl.DiscreteMaxMinPlanner(distance="bogus"))
case("Discrete(prune=str)", lambda: pl.DiscreteMaxMinPlanner(prune="no"))
case("Discrete(kernel=bogus)", lambda: pl.DiscreteMaxMinPlanner(kernel="bogus"))
case("Discrete(distance_bounds=bogus)", lambda: pl.DiscreteMaxMinPlanner(distance_bounds="bogus"))
case("Discrete(warm_start=str)", lambda: pl.DiscreteMaxMinPlanner(warm_start="x"))
case("Discrete.solve(problem=None)", lambda: pl.DiscreteMaxMinPlanner().solve(None, S0))
case("Discrete.solve(state_set=ell)", lambda: pl.DiscreteMaxMinPlanner().solve(problem(), E2))
case(
    "Discrete.solve(state_set dim)",
    lambda: pl.DiscreteMaxMinPlanner().solve(problem(), sn.GaussianSet(E2, np.eye(2))),
)
case(
    "Discrete.solve(no inputs)",
    lambda: pl.DiscreteMaxMinPlanner().solve(
        problem(inputs=None, input_bounds=(np.array([-1.0]), np.array([1.0]))), S0
    ),
)
case("Continuous(max_iterations=0)", lambda: pl.ContinuousPlanner(max_iterations=0))
case("Continuous(max_iterations=1.5)", lambda: pl.ContinuousPlanner(max_iterations=1.5))
case("Continuous(tol=nan)", lambda: pl.ContinuousPlanner(tol=NAN))
case("Continuous(smoothing=-1)", lambda: pl.ContinuousPlanner(smoothing=-1.0))
case("Continuous(root_smoothing=0)", lambda: pl.ContinuousPlanner(root_smoothing=0.0))
case("Continuous(ipopt_options=list)", lambda: pl.ContinuousPlanner(ipopt_options=["a"]))
case("Continuous(distance=bogus)", lambda: pl.ContinuousPlanner(distance="bogus"))
case("Continuous.solve(no bounds)", lambda: pl.ContinuousPlanner().solve(problem(), S0))
case("MultiStage(robust_horizon=0)", lambda: pl.MultiStagePlanner(robust_horizon=0))
case("MultiStage(robust_horizon=1.5)", lambda: pl.MultiStagePlanner(robust_horizon=1.5))
case("MultiStage(aggregate=bogus)", lambda: pl.MultiStagePlanner(aggregate="bogus"))
case("MultiStage(branches=nan)", lambda: pl.MultiStagePlanner(branches=[NAN]))
case("MultiStage(branches=str)", lambda: pl.MultiStagePlanner(branches="abc"))
case("MultiStage(branches=[])", lambda: pl.MultiStagePlanner(branches=[]))
case(
    "MultiStage.solve(branches dim)",
    lambda: pl.MultiStagePlanner(branches=np.zeros((2, 3))).solve(problem(), S0),
)
case("branch_values(bias_set=array)", lambda: pl.branch_values(np.zeros(1)))
# --- experiments ------------------------------------------------------------------
for k, v in list(BAD_INT.items()):
    case(f"Settings(steps={k})", lambda v=v: ex.ClosedLoopSettings(steps=v))
    case(f"Settings(bias_jump_min={k})", lambda v=v: ex.ClosedLoopSettings(bias_jump_min=v))
    case(f"Settings(robust_horizon={k})", lambda v=v: ex.ClosedLoopSettings(robust_horizon=v))
for k, v in BAD_FLOAT.items():
    case(f"Settings(margin_kappa={k})", lambda v=v: ex.ClosedLoopSettings(margin_kappa=v))
    case(
        f"Settings(filter_gain_weight={k})", lambda v=v: ex.ClosedLoopSettings(filter_gain_weight=v)
    )
case("Settings(bias_jump_min > bias_jump_max)",
     lambda: ex.ClosedLoopSettings(bias_jump_min=10, bias_jump_max=5))
case("Settings(distance=bogus)", lambda: ex.ClosedLoopSettings(distance="bogus"))

case("Settings(filter_gain=bogus)", lambda: ex.ClosedLoopSettings(filter_gain="bogus"))
case(
    "Settings(multistage_aggregate=bogus)",
    lambda: ex.ClosedLoopSettings(multistage_aggregate="bogus"),
)
case("Settings(stop_on_crash=str)", lambda: ex.ClosedLoopSettings(stop_on_crash="no"))
case("Settings(measurement_aware=1)", lambda: ex.ClosedLoopSettings(measurement_aware=1))
case("simulate(scenario=None)", lambda: ex.simulate(None, "ekf", 0))
case(
    "simulate(controller=bogus)", lambda: ex.simulate(ex.load_scenario("paper").build(), "bogus", 0)
)
case("simulate(seed=1.5)", lambda: ex.simulate(ex.load_scenario("paper").build(), "ekf", 1.5))
case("simulate(seed=-1)", lambda: ex.simulate(ex.load_scenario("paper").build(), "ekf", -1))
case(
    "simulate(settings=dict)",
    lambda: ex.simulate(ex.load_scenario("paper").build(), "ekf", 0, settings={"steps": 3}),
)
case("load_scenario(bogus)", lambda: ex.load_scenario("bogus"), argument="scenario")
case("load_scenario(None)", lambda: ex.load_scenario(None), argument="name_or_path")
case("load_scenario(missing.toml)",
     lambda tmp: ex.load_scenario(str(tmp / "definitely_missing.toml")), argument="scenario")
case("load_scenario(dir)", lambda tmp: ex.load_scenario(str(tmp)), argument="scenario")
case("load_scenario(unimported module)", lambda: ex.load_scenario("nonexistent_mod:fn"),
     argument="factory")
case("load_scenario(bad attr)", lambda: ex.load_scenario("formulations.scenarios:nope"),
     argument="factory")
for name, text, what in [
    ("badtoml", "name = [", "cannot read the scenario file"),
    ("unknown_key", 'name="x"\nbogus=1\n', r"unknown top-level key\(s\) \['bogus'\]"),
    ("bad_param", 'name="x"\n[scenario]\nbogus=1\n', r"\[scenario\] bogus: unknown key"),
    ("bad_setting", 'name="x"\n[simulation]\nbogus=1\n', r"\[simulation\] bogus: unknown key"),
    ("nan_landmark", 'name="x"\n[scenario]\nlandmarks=[[nan,1.0]]\n',
     r"\[scenario\] landmarks must be finite"),
    ("inputs_empty", 'name="x"\n[scenario]\ninputs_deg=[]\n',
     r"\[scenario\] inputs_deg must be a non-empty"),
    ("steps_str", 'name="x"\n[simulation]\nsteps="3"\n',
     r"\[simulation\] steps: expected an integer"),
    ("gain_neg", 'name="x"\n[simulation]\nfilter_gain_weight=-1\n',
     r"\[simulation\] filter_gain_weight must be"),
    ("factory_os_system", 'name="x"\nfactory="os:system"\n[scenario]\ncommand="exit 3"\n',
     r"factory 'os:system' is not a registered scenario factory"),
    ("step_size_neg", 'name="x"\n[scenario]\nstep_size=-0.01\n',
     r"\[scenario\] step_size must be a finite number > 0"),
    ("period_float", 'name="x"\n[scenario]\nmeasurement_period=1.5\n',
     r"\[scenario\] measurement_period: expected an integer"),
    ("start_short", 'name="x"\n[scenario]\nstart=[0.0, 0.1]\n',
     r"\[scenario\] start: expected a list of 3 numbers"),
    ("bias_neg", 'name="x"\n[scenario]\nbias_bound=-1\n',
     r"\[scenario\] bias_bound must be a finite number >= 0"),
]:
    case(f"load_scenario(file {name})",
         lambda tmp, name=name, text=text: ex.load_scenario(
             inputs(tmp, f"{name}.toml", text)).build(), match=what)
case("run_campaign(runs=0)",
     lambda tmp: ex.run_campaign("paper", 0, out_dir=str(tmp / "hc"), progress=False))
case("run_campaign(runs=1.5)",
     lambda tmp: ex.run_campaign("paper", 1.5, out_dir=str(tmp / "hc"), progress=False))
case("run_campaign(seed=str)",
     lambda tmp: ex.run_campaign("paper", 1, seed="a", out_dir=str(tmp / "hc"), progress=False))
case("run_campaign(controllers=[bogus])",
     lambda tmp: ex.run_campaign("paper", 1, out_dir=str(tmp / "hc"), controllers=["bogus"],
                                 progress=False), argument="controller")
case("run_campaign(controllers=[])",
     lambda tmp: ex.run_campaign("paper", 1, out_dir=str(tmp / "hc"), controllers=[],
                                 progress=False))
case("run_campaign(out_dir=file)",
     lambda tmp: ex.run_campaign("paper", 1, out_dir=inputs(tmp, "a-file", "x"), progress=False))
case("run_campaign(workers=0)",
     lambda tmp: ex.run_campaign("paper", 1, out_dir=str(tmp / "hc"), workers=0, progress=False))
case("read_runs(missing)", lambda tmp: ex.read_runs(tmp / "definitely_missing.csv"),
     argument="path")
case("read_runs(dir)", lambda tmp: ex.read_runs(tmp), argument="path")
case("read_runs(bad header)",
     lambda tmp: ex.read_runs(inputs(tmp, "runs.csv", "scenario,seed\npaper,abc\n")),
     match=r"columns \['scenario', 'seed'\] are not")
case("summarize(rows=None)", lambda: ex.summarize(None, "paper", 1, 0, ["ekf"]))
case("register_controller(name=1)", lambda: ex.register_controller(1, lambda *a: None),
     match="a controller name must be a non-empty string")
case("register_scenario(name=2)", lambda: ex.register_scenario(1, 2))


# Cases whose error names an argument other than the label's, or none (a joint
# condition, a key of a file): what each must name instead.
RESTATED = {
    # a 0-vector centre against a 2x2 shape: the mismatch is reported on the shape
    "Ellipsoid(center=empty)": ("argument", "shape"),
    "Filter(measurement_noise unknown)": ("match", r"measurement 'bogus' is not one of"),
    "from_inequalities(unbounded)": ("match", r"A y <= b is unbounded"),
    "from_inequalities(empty)": ("match", r"A y <= b is empty \(infeasible\)"),
    "compare_distances(methods=bogus)": ("match", r"method must be one of .*got 'bogus'"),
    # one joint shape check of centres and shapes, named on the centres
    "wall_depths(shapes (1, 2))": ("match", r"centers must have shape \(B, 2\) and shapes"),
    "Scheduled(name=bogus) in problem": ("match", "the model has no measurement 'bogus'"),
    "Scheduled(step beyond horizon)": ("match", r"step must lie in 1\.\.2, got 5"),
    "Discrete.solve(no inputs)": ("match", r"needs a discrete input set \(problem.inputs\)"),
    "Continuous.solve(no bounds)": ("match", "needs a box of inputs"),
    "simulate(scenario=None)": ("match", "NoneType is not a Scenario"),
}
assert set(RESTATED) <= set(STATED), set(RESTATED) - set(STATED)
STATED.update({label: (value, None) if kind == "argument" else (None, value)
               for label, (kind, value) in RESTATED.items()})
assert all(a is not None or m is not None for a, m in STATED.values()), \
    [label for label, (a, m) in STATED.items() if a is None and m is None]

ROOT = Path(sn.__file__).resolve().parents[1]


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.exists() else []


def _hostile_folders():
    return sorted(p.name for p in Path(tempfile.gettempdir()).glob("setnmpc-hostile-*"))


@pytest.mark.parametrize("label, call", CASES, ids=[label for label, _ in CASES])
def test_bad_input_fails_with_a_typed_error_from_our_code(label, call, tmp_path):
    cwd, cwd_before, temp_before = Path.cwd(), sorted(os.listdir()), _hostile_folders()
    with pytest.raises(SetnmpcError) as info:
        call(tmp_path) if "tmp" in inspect.signature(call).parameters else call()
    origin = Path(info.traceback[-1].path).resolve()
    assert ROOT in origin.parents and ".venv" not in origin.parts, (label, origin)
    assert isinstance(info.value, (ValueError, TypeError, RuntimeError))
    argument, match = STATED[label]
    if argument is not None:
        assert info.value.argument == argument, (label, info.value.argument, str(info.value))
    if match is not None:
        assert re.search(match, str(info.value)), (label, str(info.value))
    # nothing was written: only the case's own inputs exist, the cwd is as it was
    assert [p for p in _tree(tmp_path) if not p.startswith("inputs")] == [], label
    assert Path.cwd() == cwd and sorted(os.listdir()) == cwd_before, label
    assert _hostile_folders() == temp_before


def test_every_case_has_its_own_label():
    labels = [label for label, _ in CASES]
    assert len(set(labels)) == len(labels), [x for x in labels if labels.count(x) > 1]


def test_a_huge_normal_keeps_its_direction():
    """``HalfPlane([1e200, 1e200], 0)`` is ``{x + y ≤ 0}``, not a zero normal."""
    e = sn.Ellipsoid([5.0, 5.0], np.eye(2) * 1e-4)
    d = sd.exact_distance(e, HalfPlane([1e200, 1e200], 0.0))
    assert d == pytest.approx(10 / np.sqrt(2) - 1e-2, rel=1e-12)
    assert sd.exact_distance(e, HalfPlane([1e-200, 1e-200], 0.0)) == pytest.approx(d, rel=1e-12)
