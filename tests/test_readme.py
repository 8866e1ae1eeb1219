"""The README's Python example runs as written, and its Quick start matches CI."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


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
    """The README's corridor table rows, recomputed from the committed campaign folders."""
    import json

    rows = []
    for folder, distance in (("campaign-corridor", "exact (auto)"),
                             ("campaign-corridor-center", "centre")):
        summary = json.loads((ROOT / "docs" / folder / "summary.json").read_text())
        for name, m in summary["controllers"].items():
            rows.append(f"| {name} | {distance} | {m['runs']} | {m['crashes']} "
                        f"| {m['runs_with_violation']} | {m['violation_steps']} "
                        f"| {m['deep_violation_runs']} | {100 * m['min_distance']:.2f} "
                        f"| {100 * m['mean_distance']:.2f} |")
    return rows


def test_corridor_table_matches_the_campaign_files():
    for row in corridor_rows():
        assert row in README, f"README lacks the measured row {row!r}"
    for folder in ("campaign-corridor", "campaign-corridor-center"):
        assert f"--out docs/{folder}" in README
