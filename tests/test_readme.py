"""The README's example runs and its Quick start matches CI; its numbers match the files.

The studies moved from the README to ``docs/``: the long runs (``long_runs.md``),
the corridor (``corridor.md``), the default-point campaigns (``campaigns.md``);
their numbers are checked here against the committed result files too.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: The default-operating-point campaigns moved from the README to their own page.
CAMPAIGNS_PAGE = (ROOT / "docs" / "campaigns.md").read_text(encoding="utf-8")
LONG_RUNS = (ROOT / "docs" / "long_runs.md").read_text(encoding="utf-8")
CORRIDOR = (ROOT / "docs" / "corridor.md").read_text(encoding="utf-8")


def test_python_blocks_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks, "the README should show the API in a python block"
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "readme"})
    assert capsys.readouterr().out.strip()


def test_quick_start_has_two_commands_and_ci_runs_the_test_one():
    quick = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```bash\n(.*?)\n```", quick, flags=re.S)
    assert len(commands) == 2
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    test_cmd = commands[1].replace("python3 -m venv .venv && ", "")
    assert test_cmd in ci


def corridor_rows() -> list[str]:
    """The corridor page's table rows, recomputed from the committed campaign folders."""
    import json

    rows = []
    for folder, distance in (("campaign-corridor", "exact (auto)"),
                             ("campaign-corridor-center", "centre")):
        summary = json.loads((ROOT / "docs" / "results" / folder / "summary.json").read_text())
        for name, m in summary["controllers"].items():
            rows.append(f"| {name} | {distance} | {m['runs']} | {m['crashes']} "
                        f"| {m['runs_with_violation']} | {m['violation_steps']} "
                        f"| {m['deep_violation_runs']} | {100 * m['min_distance']:.2f} "
                        f"| {100 * m['mean_distance']:.2f} |")
    return rows


#: The walking-robot campaign tables of the docs pages: folder under docs/results/.
WALKING_CAMPAIGNS = ("campaign-paper", "campaign-paper-defaults", "campaign-harsh",
                     "campaign-paper-kalman", "campaign-paper-flat", "campaign-long",
                     "campaign-long-seed5000", "campaign-long-mapped")

WALKING_HEADER = ("| controller | runs | crashes | estimate lost (halted) | runs below s "
                  "| deep-violation runs | min distance [cm] | mean distance [cm] "
                  "| mean of run minima [cm] | true position in mean set ⊕ 3σ |")


def campaign_rows(folder: str) -> list[str]:
    """A walking-robot campaign's table rows, recomputed from its summary.json."""
    import json

    summary = json.loads((ROOT / "docs" / "results" / folder / "summary.json").read_text())
    rows = []
    for name, m in summary["controllers"].items():
        rows.append(f"| {name} | {m['runs']} | {m['crashes']} | {m['estimates_lost']} "
                    f"| {m['runs_with_violation']} | {m['deep_violation_runs']} "
                    f"| {100 * m['min_distance']:.2f} | {100 * m['mean_distance']:.2f} "
                    f"| {100 * m['mean_min_distance']:.2f} "
                    f"| {100 * m['containment_rate']:.2f} % |")
    return rows


def test_walking_robot_tables_match_the_campaign_files():
    for folder in WALKING_CAMPAIGNS:
        if not (ROOT / "docs" / "results" / folder / "summary.json").exists():
            raise AssertionError(f"docs/results/{folder}/summary.json is missing")
        for row in campaign_rows(folder):
            assert row in LONG_RUNS + CAMPAIGNS_PAGE, \
                f"docs/long_runs.md and docs/campaigns.md lack the measured row {row!r} of {folder}"
        assert f"--out docs/results/{folder}" in LONG_RUNS + CAMPAIGNS_PAGE


def test_corridor_table_matches_the_campaign_files():
    for row in corridor_rows():
        assert row in CORRIDOR, f"docs/corridor.md lacks the measured row {row!r}"
    for folder in ("campaign-corridor", "campaign-corridor-center"):
        assert f"--out docs/results/{folder}" in CORRIDOR


def test_seed_zero_caption_matches_its_table():
    table = (ROOT / "docs" / "results" / "run-paper-seed0.md").read_text(encoding="utf-8")
    cells = {}
    for line in table.splitlines():
        parts = [p.strip() for p in line.strip("|").split("|")]
        if len(parts) == 8 and parts[0] in ("sets-of-densities", "ekf", "ekf-margin"):
            cells[parts[0]] = (parts[2], parts[4])
    steps, minimum = cells["ekf"]
    assert f"{steps} of 300 steps (minimum {minimum} cm)" in README
    for name in ("sets-of-densities", "ekf-margin"):
        steps, minimum = cells[name]
        assert f"for {steps} steps (minimum {minimum} cm)" in " ".join(README.split())


def test_tightness_numbers_match_their_file():
    import json

    data = json.loads((ROOT / "docs" / "results" / "filter-tightness.json").read_text())
    before = 100 * data["before"]["median_half_width_m"]
    after = 100 * data["after"]["median_half_width_m"]
    assert f"{before:.2f} cm to {after:.2f} cm" in " ".join(LONG_RUNS.split())


def test_long_halt_step_matches_its_campaign():
    import csv
    import statistics

    path = ROOT / "docs" / "results" / "campaign-long" / "runs.csv"
    with path.open(encoding="utf-8") as handle:
        rows = [r for r in csv.DictReader(handle)
                if r["controller"] == "sets-of-densities" and r["crash"] == "False"]
    steps = statistics.median(int(r["steps"]) for r in rows)
    assert f"median step of {steps:g}" in " ".join(LONG_RUNS.split())


def test_long_seed_35_sentence_matches_its_campaign():
    import csv

    path = ROOT / "docs" / "results" / "campaign-long" / "runs.csv"
    with path.open(encoding="utf-8") as handle:
        row = next(r for r in csv.DictReader(handle)
                   if r["controller"] == "sets-of-densities" and r["seed"] == "35")
    assert row["crash"] == "False" and row["violation"] == "False"
    text = " ".join(LONG_RUNS.split())
    assert (f"halts at step {row['steps']} without having gone below the safety distance "
            f"(its minimum {100 * float(row['min_distance [m]']):.2f} cm") in text


def test_rerun_sentence_matches_its_check():
    import json

    check = json.loads((ROOT / "docs" / "results" / "rerun-check.json").read_text())
    total = check["total"]
    assert total["identical"] == total["compared"] > 0
    assert all(f["identical"] == f["compared"] for f in check["folders"].values())
    text = " ".join(LONG_RUNS.split())
    assert f"{total['identical']:,} of {total['compared']:,} rows identical" in text


def test_readme_verdict_on_long_runs_matches_the_campaign():
    import json

    summary = json.loads((ROOT / "docs" / "results" / "campaign-long" / "summary.json")
                         .read_text())["controllers"]
    sets, ekf, margin = summary["sets-of-densities"], summary["ekf"], summary["ekf-margin"]
    assert sets["crashes"] == 0 and ekf["crashes"] == margin["crashes"] == ekf["runs"]
    text = " ".join((ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8").split())
    assert (f"the set controller crashes in none of {sets['runs']} runs and halts in all "
            f"{sets['estimates_lost']} when its estimate is lost; both EKF controllers crash "
            f"in all {ekf['runs']}") in text


def test_readme_is_for_users():
    lines = README.splitlines()
    assert 150 <= len(lines) <= 200
    headings = [line for line in lines if line.startswith("## ")]
    assert headings[0] == "## Quick start"
    for page in ("verdicts", "frontiers", "long_runs", "campaigns", "corridor", "speed",
                 "contributing"):
        assert f"docs/{page}.md" in README, page


def test_the_default_campaign_sentence_matches_its_files():
    import json

    def summary(folder):
        return json.loads((ROOT / "docs" / "results" / folder / "summary.json").read_text())[
            "controllers"]

    new, old = summary("campaign-paper-defaults"), summary("campaign-paper")
    text = " ".join(CAMPAIGNS_PAGE.split())
    assert new["sets-of-densities"]["runs_with_violation"] == 0
    assert new["ekf-margin"]["runs_with_violation"] == 0
    assert (f"({old['sets-of-densities']['runs_with_violation']} and "
            f"{old['ekf-margin']['runs_with_violation']} of 100 went below it before)") in text
    gap = 100 * (new["sets-of-densities"]["mean_distance"] - new["ekf-margin"]["mean_distance"])
    assert f"the set controller {gap:.2f} cm further from the wall than ekf-margin" in text
