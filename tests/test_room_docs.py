"""docs/room.md: every number of its campaign table re-derived from the runs file.

The table is parsed from the page; each cell is recomputed here from
``docs/results/campaign-room/runs.csv`` with the csv module and numpy (not through
the library's summaries), and the documented command must be on the page.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGE = (ROOT / "docs" / "room.md").read_text(encoding="utf-8")
FOLDER = ROOT / "docs" / "results" / "campaign-room"
COMMAND = ("setnmpc compare --scenario docs/scenarios/room-round2-defaults.toml --runs 100 "
           "--seed 0 --out docs/results/campaign-room --workers 2")


def _rows() -> dict[str, list[dict[str, str]]]:
    with (FOLDER / "runs.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    by: dict[str, list[dict[str, str]]] = {}
    for r in rows:
        by.setdefault(r["controller"], []).append(r)
    return by


def _table() -> dict[str, list[str]]:
    lines = [line for line in PAGE.splitlines() if line.startswith("|")]
    start = next(i for i, line in enumerate(lines) if "goal reached" in line)
    body = []
    for line in lines[start + 2:]:  # after the header and its |---| line
        cells = [c.strip() for c in line.strip("|").split("|")]
        if not cells[0]:
            break
        body.append(cells)
        if len(body) == 4:
            break
    return {cells[0]: cells[1:] for cells in body}


def _metric(rows, name):
    key = next(k for k in rows[0] if k.split(" [")[0] == name)
    return np.array([float(r[key]) for r in rows])


def test_the_command_is_on_the_page_and_made_the_folder():
    assert COMMAND in PAGE
    record = json.loads((FOLDER / "campaign.json").read_text())
    assert record["name"] == "room" and record["factory"].endswith(":room_scenario")
    assert json.loads((FOLDER / "summary.json").read_text())["runs"] == 100


@pytest.mark.parametrize("controller", ["sets-of-densities", "ekf", "ekf-margin", "ekf-offsets"])
def test_every_cell_matches_the_runs(controller):
    rows = _rows()[controller]
    cells = _table()[controller]
    goal = _metric(rows, "goal_step")
    reached = goal[goal >= 0]
    below = _metric(rows, "violation_steps")
    expected = [
        str(len(rows)),
        str(int(reached.size)),
        f"{reached.mean():.1f}" if reached.size else "–",
        str(int(sum(r["crash"] == "True" for r in rows))),
        str(int(np.count_nonzero(below > 0))),
        str(int(below.sum())),
        f"{100 * _metric(rows, 'min_distance').min():.2f}",
        f"{100 * _metric(rows, 'min_distance').mean():.2f}",
        f"{100 * _metric(rows, 'containment_rate').mean():.1f} %",
    ]
    assert cells == expected


def test_the_prose_numbers_are_the_tables():
    table = _table()
    sets, ekf, margin, offsets = (table[c] for c in
                                  ("sets-of-densities", "ekf", "ekf-margin", "ekf-offsets"))
    prose = PAGE.split("## The campaign", 1)[1].split("## Your own", 1)[0]
    assert f"({sets[6]} cm at worst over 100 runs)" in prose
    assert f"takes {sets[2]} steps on average" in prose
    gaps = [float(sets[2]) - float(c[2]) for c in (ekf, margin, offsets)]
    assert f"arrive {int(np.floor(min(gaps)))}–{int(np.ceil(max(gaps)))}" in prose
    assert f"in {offsets[4]} (`ekf-offsets`) to {ekf[4]} (`ekf`)" in prose
    assert ekf[8] == margin[8] and f"on {ekf[8]} of the steps" in prose
    assert f"about it ({offsets[8]})" in prose
    assert f"goes below `s` in {offsets[4]} runs, down to {offsets[6]} cm" in prose
    assert all(c[1] == "100" for c in (sets, ekf, margin, offsets))  # every run reached it


def test_the_long_runs_are_the_file():
    record = json.loads((ROOT / "docs" / "results" / "room-long.json").read_text())
    runs = {(r["controller"], r["seed"]): r for r in record["runs"]}
    section = PAGE.split("## Beyond the task", 1)[1].split("## Your own", 1)[0]
    s0, s7 = runs[("sets-of-densities", 0)], runs[("sets-of-densities", 7)]
    e0, e7 = runs[("ekf-offsets", 0)], runs[("ekf-offsets", 7)]

    def cm(run, at):
        return f"{100 * run['position_half_width'][at]:.1f}"

    assert f"from {cm(s0, '100')} and {cm(s7, '100')} cm" in section
    assert f"to {cm(s0, '200')} and {cm(s7, '200')} cm at step 200" in section
    assert min(s0["position_half_width"]["last"], s7["position_half_width"]["last"]) > 1.0
    assert f"crashes at\nsteps {s0['crash_step']} and {s7['crash_step']}" in section
    assert cm(e0, "last") == cm(e7, "last") and f"keeps {cm(e0, 'last')} cm" in section
    assert e0["crash_step"] == e7["crash_step"] == -1 and e0["steps"] == record["steps"] == 400
    assert f"runs all {record['steps']}" in section
