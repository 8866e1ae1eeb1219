"""The numbers of docs/lane.md, recomputed from the committed result files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = (ROOT / "docs" / "lane.md").read_text(encoding="utf-8")
TEXT = " ".join(PAGE.split())


def summary(folder: str) -> dict:
    return json.loads((RESULTS / folder / "summary.json").read_text(encoding="utf-8"))


def campaign_rows(folder: str) -> list[str]:
    """The page's table rows of a campaign, from its summary.json."""
    return [f"| {name} | {m['runs']} | {m['crashes']} | {m['runs_with_violation']} "
            f"| {m['violation_steps']} | {m['deep_violation_runs']} "
            f"| {100 * m['min_distance']:.2f} | {100 * m['mean_distance']:.2f} "
            f"| {100 * m['mean_min_distance']:.2f} | {100 * m['containment_rate']:.2f} % |"
            for name, m in summary(folder)["controllers"].items()]


def width_rows() -> list[str]:
    """The page's rows of docs/results/lane-widths.json."""
    variants = json.loads((RESULTS / "lane-widths.json").read_text(encoding="utf-8"))
    return [f"| {name} | {100 * v['half_width_m']:.1f} | {100 * v['sigma_m']:.1f} "
            f"| {v['heading_half_width_deg']:.2f} | {100 * v['mean_distance_m']:.2f} "
            f"| {v['violation_steps']} |" for name, v in variants["variants"].items()]


def test_campaign_tables_match_their_files():
    for folder in ("campaign-lane", "campaign-lane-per-step", "campaign-lane-kappa0"):
        for row in campaign_rows(folder):
            assert row in PAGE, f"docs/lane.md lacks the measured row {row!r} of {folder}"
        assert f"--out docs/results/{folder}" in PAGE


def test_width_table_matches_its_file():
    for row in width_rows():
        assert row in PAGE, f"docs/lane.md lacks the measured row {row!r}"
    assert "python docs/lane_widths.py" in PAGE


def test_prose_numbers_match_the_campaign():
    c = summary("campaign-lane")["controllers"]
    sets, ekf, margin = c["sets-of-densities"], c["ekf"], c["ekf-margin"]
    assert sets["runs_with_violation"] == 0 and sets["containment_rate"] == 1.0
    assert ekf["runs_with_violation"] == ekf["runs"] == 50
    assert f"{ekf['deep_violation_runs']} of 50 by more than its own 3σ" in TEXT
    assert f"at {100 * ekf['containment_rate']:.2f} % of the steps" in TEXT
    gap = 100 * (sets["mean_distance"] - margin["mean_distance"])
    assert (f"{100 * sets['mean_distance']:.2f} cm from the marking where 25 cm are asked, "
            f"{gap:.2f} cm more than **ekf-margin**") in TEXT
    assert f"about {gap:.0f} cm of lane" in TEXT
    assert (f"{margin['runs_with_violation']} of 50 runs dip below `s` "
            f"({margin['violation_steps']} steps in all)") in TEXT


def test_kappa0_sentence_matches_its_campaign():
    m = summary("campaign-lane-kappa0")["controllers"]["sets-of-densities"]
    assert (f"still keeps {100 * m['mean_distance']:.2f} cm from the marking on average, "
            f"and goes below `s` in {m['runs_with_violation']} of 50 runs "
            f"({m['violation_steps']} steps)") in TEXT


def test_width_sentences_match_their_file():
    v = json.loads((RESULTS / "lane-widths.json").read_text(encoding="utf-8"))["variants"]
    learned = v["learned Constant offset (the preset)"]
    shipped, no_e, no_d = (v["per-step offset (before)"], v["per-step, e_max = 1 mm"],
                           v["per-step, d_max = 0.001°"])
    # "the mean set's half-width along Y is about e_max" (10 cm) and falls with e_max
    assert 0.08 < shipped["half_width_m"] < 0.15 and no_e["half_width_m"] < 0.01
    # "the steering offset hardly widens the estimate": the heading stays below 0.2°
    assert shipped["heading_half_width_deg"] < 0.2
    # "shrinking d_max moves the car closer to the marking than shrinking e_max does"
    assert no_d["mean_distance_m"] < no_e["mean_distance_m"] < shipped["mean_distance_m"]
    gain = 100 * (shipped["mean_distance_m"] - learned["mean_distance_m"])
    assert f"the car drives {gain:.0f} cm nearer on this seed" in TEXT
    assert (f"({100 * learned['half_width_m']:.1f} against {100 * shipped['half_width_m']:.1f} "
            "cm") in TEXT
    extra = 100 * (learned["mean_distance_m"] - no_d["mean_distance_m"])
    assert f"so it stays {extra:.0f} cm further out than a known offset" in TEXT


def test_learning_sentence_matches_the_campaigns():
    now = summary("campaign-lane")["controllers"]["sets-of-densities"]
    before = summary("campaign-lane-per-step")["controllers"]["sets-of-densities"]
    assert (f"from {100 * before['mean_distance']:.2f} to {100 * now['mean_distance']:.2f} cm "
            "from the marking") in TEXT
    assert now["runs_with_violation"] == 0 and now["containment_rate"] == 1.0
    assert now["mean_distance"] > 0.50  # "the target ... (<= 50 cm) is missed"


def test_long_run_sentences_match_their_file():
    v = json.loads((RESULTS / "lane-long.json").read_text(encoding="utf-8"))
    assert v["command"] == "python docs/lane_long.py --steps 1500" and v["blas_kernel"]
    learned = v["variants"]["learned Constant offset (the preset)"]
    per_step = v["variants"]["per-step offset (before)"]
    assert f"the car crashes at step {per_step['crash_step']}" in TEXT
    assert learned["crash_step"] == -1 and learned["steps_run"] == 1500
    assert (f"goes below `s` on {learned['violation_steps']} of them (minimum "
            f"{100 * learned['min_distance_m']:.2f} cm)") in TEXT
    at = {e["step"]: e for e in learned["every_100"]}
    assert (f"from {100 * at[100]['half_width_y_m']:.1f} cm at step 100 to "
            f"{at[1000]['half_width_y_m']:.2f} m at step 1,000") in TEXT
    assert f"±{at[100]['offset_half_width_deg']:.3f}° at step 100" in TEXT
    assert at[200]["offset_half_width_deg"] == pytest.approx(0.5)
    assert (f"{100 * learned['mean_distance_after_200_m']:.2f} cm from the nearer marking on "
            f"average over steps 200 on (learned) and "
            f"{100 * per_step['mean_distance_after_200_m']:.2f} cm (per step)") in TEXT
    assert all(abs(e["center_y_m"]) < 0.2 for e in learned["every_100"] if e["step"] >= 200)
