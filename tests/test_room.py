"""The room: a unicycle to a goal among convex obstacles, one of them moving.

Checked from outside the code: the goal step and the clearance are recomputed from
the logged true states with numpy geometry written here (point-to-polygon
distances, the moving box translated by hand), not through the library's walls.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from formulations.moving import wall_at
from formulations.scenarios import RoomParameters, room_scenario
from setnmpc.errors import InvalidInputError
from solvers.experiments import ClosedLoopLog, ClosedLoopSettings, simulate
from solvers.experiments.cli import main


def _segment_distance(p, a, b):
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def _polygon_distance(p, vertices):
    """Distance from ``p`` to a convex polygon (0 inside), by its edges and half-planes."""
    v = np.asarray(vertices, dtype=float)
    edges = [(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]
    cross = [(b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) for a, b in edges]
    if all(c >= 0 for c in cross):  # counter-clockwise vertices: inside
        return 0.0
    return min(_segment_distance(p, a, b) for a, b in edges)


def _clearance(p, par: RoomParameters, time: int) -> float:
    """Distance of ``p`` to the room walls and every obstacle at ``time``, by hand."""
    box = np.asarray(par.moving_obstacle) + time * np.asarray(par.obstacle_velocity)
    sides = [p[0], par.width - p[0], p[1], par.depth - p[1]]
    inside = [max(s, 0.0) for s in sides]
    return min(*inside, *(_polygon_distance(p, o) for o in par.obstacles),
               _polygon_distance(p, box))


@pytest.fixture(scope="module")
def run():
    return simulate("room", "sets-of-densities", 0, ClosedLoopSettings(steps=150))


def test_the_set_controller_reaches_the_goal_safely(run):
    sc = room_scenario()
    par = sc.parameters
    m = run.metrics()
    pos = np.asarray(run.true_states)[:, :2]
    dist_goal = np.linalg.norm(pos - np.asarray(par.goal), axis=1)
    first = int(np.flatnonzero(dist_goal <= par.goal_radius)[0])
    assert m["goal_step"] == first > 0
    assert not run.crashed and m["violation_steps"] == 0
    # the logged distances are to the walls at the plant's time (the box moves)
    by_hand = [_clearance(p, par, k) for k, p in enumerate(pos)]
    np.testing.assert_allclose(run.true_distances, by_hand, rtol=1e-7, atol=1e-9)
    assert m["min_distance"] == pytest.approx(min(by_hand[1:]), rel=1e-7)


def test_the_moving_box_is_measured_where_it_stands():
    sc = room_scenario()
    par = sc.parameters
    p = np.array([2.7, 1.0])  # above the box at time 0, inside it at time 100
    box_top_0 = par.moving_obstacle[2][1]
    assert wall_at(sc.wall, 0).distance_to(p[None])[0] == pytest.approx(p[1] - box_top_0)
    assert wall_at(sc.wall, 100).distance_to(p[None])[0] == pytest.approx(
        _clearance(p, par, 100))
    assert _clearance(p, par, 100) == 0.0


def test_planning_happens_at_the_plant_time(run):
    # the controller planned every step at time k: a plan's predicted sets stand
    # against the box at k + i, which only the time-varying problem knows
    sc = room_scenario()
    assert sc.problem().time_varying
    assert all(stats.get("path") == "batched" for stats in run.plan_stats)


def test_the_log_keeps_the_goal_through_save_and_load(run, tmp_path):
    back = ClosedLoopLog.load(run.save(tmp_path / "room.npz"))
    assert back.goal == run.goal and back.goal_radius == run.goal_radius
    assert back.metrics()["goal_step"] == run.metrics()["goal_step"]


def test_a_campaign_counts_the_goal(tmp_path, capsys):
    out = tmp_path / "room"
    assert main(["compare", "--scenario", "room", "--runs", "2", "--steps", "40",
                 "--controller", "ekf", "--workers", "1", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())["controllers"]["ekf"]
    with (out / "runs.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    steps = [int(r["goal_step"]) for r in rows]
    assert steps == [-1, -1]  # 40 steps are too few to cross the room
    assert summary["goal_reached_runs"] == 0 and summary["mean_goal_step"] is None
    capsys.readouterr()


@pytest.mark.parametrize("folder", ["campaign-corridor", "campaign-paper"])
def test_campaigns_without_a_goal_summarize_as_committed(folder):
    # files made before goal_step existed read with the cell empty, and summarize to
    # exactly the committed summary (no goal keys, no non-finite cells counted)
    from pathlib import Path

    from solvers.experiments import read_runs, summarize

    path = Path(__file__).resolve().parent.parent / "docs" / "results" / folder
    stored = json.loads((path / "summary.json").read_text())
    rows = read_runs(path / "runs.csv")
    assert all(r["goal_step"] is None for r in rows)
    again = summarize(rows, stored["scenario"], stored["runs"], stored["seed"],
                      list(stored["controllers"]))
    again = json.loads(json.dumps(again))
    for name, numbers in stored["controllers"].items():
        mine = again["controllers"][name]
        assert "goal_reached_runs" not in mine and "mean_goal_step" not in mine
        # older summaries may lack keys added since; every key they have is unchanged
        assert {k: mine[k] for k in numbers} == numbers


@pytest.mark.parametrize(("field", "value"), [
    ("goal", (4.5, 1.0)), ("start", (-0.1, 1.0, 0.0)), ("obstacle_velocity", (np.nan, 0.0)),
    ("goal_radius", 0.0), ("horizon", 0)])
def test_bad_parameters_are_refused_naming_the_field(field, value):
    with pytest.raises(InvalidInputError) as err:
        room_scenario(**{field: value})
    assert err.value.argument == field
