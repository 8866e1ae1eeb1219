"""docs/round3.md: its table and prose re-derived from the frontier folders' runs files."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGE = (ROOT / "docs" / "round3.md").read_text(encoding="utf-8")
RESULTS = ROOT / "docs" / "results"


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval, written out here (not the library's)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _points(folder: str):
    root = RESULTS / folder
    for point in json.loads((root / "frontier.json").read_text())["points"]:
        with (root / point["folder"] / "runs.csv").open(newline="") as handle:
            yield point, list(csv.DictReader(handle))


def _mean_distance(rows) -> float:
    return float(np.mean([float(r["mean_distance [m]"]) for r in rows]))


FOLDERS = sorted(p.name for p in RESULTS.glob("round3-*") if p.is_dir())


def test_every_round_three_folder_has_its_table():
    assert len(FOLDERS) >= 5
    for folder in FOLDERS:
        assert f"<!-- table {folder} -->" in PAGE, folder


@pytest.mark.parametrize("folder", FOLDERS)
def test_the_tables_match_the_runs(folder):
    assert f"--runs 200 --seed 50000 --out docs/results/{folder}" in PAGE
    for point, rows in _points(folder):
        below = sum(int(r["violation_steps"]) > 0 for r in rows)
        lo, hi = _wilson(below, len(rows))
        knob = ", ".join(f"{k} {v}" for k, v in point["knobs"].items())
        line = (f"| {point['controller']} | {knob} | {len(rows)} | {below} "
                f"({100 * below / len(rows):.1f} %) | {100 * lo:.1f}–{100 * hi:.1f} % | "
                f"{100 * _mean_distance(rows):.2f} |")
        assert line in PAGE, line
        assert {int(r["seed"]) for r in rows} == set(range(50000, 50200))


def test_the_comparison_with_round_two_is_the_files():
    def at(folder, kappa):
        return {p["controller"]: f"{100 * _mean_distance(rows):.2f}"
                for p, rows in _points(folder) if kappa in p["knobs"].values()}

    new, old = at("round3-landmark-bias-baselines", 3.5), at("fresh-landmark-bias", 3.5)
    assert (f"keep {new['ekf-margin']} and {new['multi-stage']} cm from the wall" in PAGE)
    assert f"against {old['ekf-margin']} and {old['multi-stage']} cm" in PAGE


def test_the_one_configuration_table_is_the_files():
    block = PAGE.split("<!-- table one-configuration -->")[1].split("<!-- end")[0]
    lines = [ln for ln in block.strip().splitlines()[2:] if ln.startswith("| ")]
    points = {"sets-of-densities": ("set-one", {"set_kappa": 3.0, "filter_gain": "kalman"}),
              "ekf-margin": ("baselines", {"margin_kappa": 3.5}),
              "multi-stage": ("baselines", {"multistage_kappa": 3.5})}
    header = [c.strip() for c in block.strip().splitlines()[0].strip("|").split("|")]
    assert header == ["scenario", *points]
    scenarios = [ln.strip("|").split("|")[0].strip() for ln in lines]
    have = [f.removeprefix("round3-").removesuffix("-set-one") for f in FOLDERS
            if f.endswith("-set-one")]
    assert sorted(scenarios) == sorted(have) and len(scenarios) >= 3
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for cell, (controller, (suffix, knobs)) in zip(cells[1:], points.items(), strict=True):
            folder = f"round3-{cells[0]}-{suffix}"
            found = [rows for p, rows in _points(folder)
                     if p["controller"] == controller and p["knobs"] == knobs] if (
                RESULTS / folder / "frontier.json").exists() else []
            if not found:
                assert cell == "—"
                continue
            rows = found[0]
            below = sum(int(r["violation_steps"]) > 0 for r in rows)
            lo, hi = _wilson(below, len(rows))
            assert cell == (f"{below}/{len(rows)} [{100 * lo:.1f}–{100 * hi:.1f} %] at "
                            f"{100 * _mean_distance(rows):.2f} cm"), (cells[0], controller)


def test_the_learned_against_carried_sentence_is_the_files():
    def one(folder):
        (rows,) = [rows for _, rows in _points(folder)]
        return sum(int(r["violation_steps"]) > 0 for r in rows), 100 * _mean_distance(rows)

    (b_c, d_c), (b_l, d_l) = one("round3-adversarial-set-one-carried"), one(
        "round3-adversarial-set-one")
    text = " ".join(PAGE.split())
    assert (f"from {b_c} runs of 200 below `s` at {d_c:.2f} cm to {b_l} at {d_l:.2f} cm" in text)
    assert b_l < b_c and 0.5 < d_l - d_c < 1.5  # "safer, and about 1 cm further"


def test_learning_the_offsets_changes_no_run_on_fresh_seeds():
    def metrics(folder):
        (rows,) = [rows for _, rows in _points(folder)]
        return {r["seed"]: {k: v for k, v in r.items()
                            if "seconds" not in k and k not in ("campaign", "goal_step")}
                for r in rows}

    assert metrics("round3-landmark-bias-set-one") == metrics(
        "round3-landmark-bias-set-one-carried")
    assert "On `landmark-bias` learning the offsets changes no run" in " ".join(PAGE.split())
