"""The tree shows distance, planning and experiments, and the experiment layer stays generic."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = sorted((ROOT / "solvers" / "experiments").glob("*.py"))

#: Sensor names and parameters of the shipped scenarios: the scenarios supply them.
SCENARIO_SPECIFIC = {"ranges", "beacons", "landmarks", "bias_bound", "range_sigma",
                     "bearing_sigma", "step_size", "heading_cap_deg", "inputs_deg",
                     "turn_rates_deg", "speeds", "measurement_period", "ekf_bias_walk_factor",
                     "measurement_noise_cov", "walking_robot", "paper_scenario",
                     "corridor_scenario"}


def test_solvers_has_three_rooms_with_a_face():
    for room in ("distance", "planning", "experiments"):
        init = ROOT / "solvers" / room / "__init__.py"
        tree = ast.parse(init.read_text(encoding="utf-8"))
        assert ast.get_docstring(tree), f"solvers/{room}/__init__.py needs a docstring"
        imports = [n for n in tree.body if isinstance(n, ast.ImportFrom)]
        assert imports and all(n.level == 1 and n.module.startswith("_") for n in imports)
    top = {p.name for p in (ROOT / "solvers").glob("*.py")}
    assert top == {"__init__.py", "_markdown.py"}


def _code_names(tree: ast.AST) -> set[str]:
    """Identifiers and string constants of the code, docstrings left out."""
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                                       ast.AsyncFunctionDef))
                  and node.body and isinstance(node.body[0], ast.Expr)
                  and isinstance(node.body[0].value, ast.Constant)}
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docstrings:
            names.add(node.value)
        elif isinstance(node, ast.Attribute):
            names.add(node.attr)
        elif isinstance(node, ast.Name):
            names.add(node.id)
        elif isinstance(node, ast.keyword) and node.arg:
            names.add(node.arg)
        elif isinstance(node, ast.alias):
            names.add(node.name.split(".")[-1])
    return names


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.name)
def test_experiment_modules_name_no_sensor_or_scenario_parameter(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    assert not _code_names(tree) & SCENARIO_SPECIFIC
