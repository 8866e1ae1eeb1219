"""Every script in ``examples/`` runs with ``--quick`` and prints a result, so none can rot."""

import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))


def _arguments(script: Path, out: Path) -> list[str]:
    """``--quick`` and ``--out DIR`` for the scripts that take them (any example's CLI)."""
    source = script.read_text(encoding="utf-8")
    args = ["--quick"] if '"--quick"' in source else []
    return args + (["--out", str(out)] if '"--out"' in source else [])


def _main(name: str):
    """The ``main`` of ``examples/<name>.py``, loaded without running the script."""
    return runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name=f"example_{name}")["main"]


def test_the_documented_examples_exist():
    names = {s.name for s in SCRIPTS}
    assert {"define_model.py", "plan_once.py", "wall_following.py"} <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda s: s.stem)
def test_example_runs_quick(script, tmp_path):
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    # From an unrelated folder: an example must not depend on the working directory.
    result = subprocess.run([sys.executable, str(script), *_arguments(script, out)],
                            cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip(), "the example printed nothing"
    written = [p for p in out.rglob("*") if p.is_file()] if out.exists() else []
    assert all(p.stat().st_size > 0 for p in written)
    if script.stem == "wall_following":
        assert {p.name for p in written} == {"trajectories.png", "distance_bias.png"}
    if script.stem == "custom_scenario":  # a user's model: closed loop and a 4-run campaign
        assert {p.name for p in written} == {"campaign.json", "runs.csv", "summary.json"}
        assert "| cautious " in result.stdout and "| optimistic " in result.stdout
        assert "ClosedLoopLog(controller='cautious'" in result.stdout


def test_define_model_encloses_the_monte_carlo_means(capsys):
    fractions = _main("define_model")(["--quick"])
    # The inflated prediction must hold every sampled mean pushed through the dynamics.
    assert len(fractions) == 6 and min(fractions) == 1.0
    assert "inside" in capsys.readouterr().out


def test_plan_once_exact_planners_agree(capsys):
    rows = {r["planner"]: r for r in _main("plan_once")(["--quick"])}
    best = rows["discrete / socp"]["exact_value"]
    assert rows["discrete / auto"]["exact_value"] == pytest.approx(best, rel=1e-6)
    assert rows["discrete / auto"]["value"] == pytest.approx(best, rel=1e-6)
    # Each approximation's plan, scored exactly, is no better than the exact optimum,
    # and the continuous planner (over a superset of the inputs) is no worse.
    for name in ("center", "ball", "sampled"):
        assert rows[f"discrete / {name}"]["exact_value"] <= best + 1e-9
    assert rows["continuous (IPOPT)"]["exact_value"] >= best - 1e-6
    assert "exact value" in capsys.readouterr().out
