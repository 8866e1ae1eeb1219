"""Every CasADi ``Function`` setnmpc builds has named inputs and outputs.

Callers address them by name, so a reordering cannot silently swap two matrices of
the same shape. Checked twice: in the source (every ``ca.Function(...)`` in
``setnmpc/`` passes input and output names) and at run time (every function that
setnmpc code builds on the way through the model, the prediction on all its paths
and the update carries no CasADi default name ``i0``/``o0``).
"""

import ast
import re
import sys
from pathlib import Path
from typing import ClassVar

import casadi as ca
import numpy as np
import pytest

import setnmpc as sn
from setnmpc.prediction import compiled, symbolic

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "setnmpc").rglob("*.py"))
DEFAULT = re.compile(r"^[io]\d+$")


def _function_calls(tree: ast.AST) -> list[ast.Call]:
    return [node for node in ast.walk(tree) if isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute) and node.func.attr == "Function"
            and isinstance(node.func.value, ast.Name) and node.func.value.id == "ca"]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_function_in_the_source_is_given_names(path):
    for call in _function_calls(ast.parse(path.read_text(encoding="utf-8"))):
        starred = any(isinstance(a, ast.Starred) for a in call.args)
        assert starred or len(call.args) >= 5, \
            f"{path.name}:{call.lineno}: ca.Function without input and output names"


def test_the_source_scan_finds_the_functions():
    # the test above must see the calls it checks (it cannot pass on an empty scan)
    found = {p.name for p in SOURCES
             if _function_calls(ast.parse(p.read_text(encoding="utf-8")))}
    assert {"model.py", "symbolic.py", "compiled.py", "kernel_map.py"} <= found


class _Recorded(ca.Function):
    """``casadi.Function`` that remembers every instance and the module that built it."""

    made: ClassVar[list[tuple[str, ca.Function]]] = []

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        _Recorded.made.append((sys._getframe(1).f_globals.get("__name__", ""), self))


def _model():
    x, u, w, d = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("w", 2), ca.SX.sym("d")
    step = ca.vertcat(x[0] + 0.1 * ca.cos(x[1]) * (1 + d), x[1] + 0.1 * u) + w
    return sn.Model(x, u, w, d, step, {"range": ca.sqrt(x[0] ** 2 + x[1] ** 2 + 1)})


def test_every_function_built_at_run_time_has_names(monkeypatch):
    monkeypatch.setattr(ca, "Function", _Recorded)
    _Recorded.made.clear()
    model = _model()                      # a new model: nothing of it is cached yet
    state = sn.GaussianSet(sn.Ellipsoid([1.0, 0.2], np.diag([1e-2, 4e-3])), 1e-3 * np.eye(2))
    bias = sn.Ellipsoid([0.0], [[1e-2]])
    for weight in (0.0, 1.0):
        for inflate in (False, True):
            sn.predict(state, model, [0.1], 1e-4 * np.eye(2), bias, jacobian_weight=weight,
                       inflate=inflate)
    sn.update(state, model, [1.2], "range", [[1e-3]])
    symbolic.measurement_sx(model, "range")
    built = [(module, f) for module, f in _Recorded.made if module.startswith("setnmpc")]
    modules = {module for module, _ in built}
    # the model, the SX graphs, both compiled parts and the packed kernels were built
    assert {"setnmpc.model", "setnmpc.prediction.symbolic", "setnmpc.prediction.compiled",
            "setnmpc.prediction.kernel_map"} <= modules
    for module, fun in built:
        names = [*fun.name_in(), *fun.name_out()]
        assert not [n for n in names if DEFAULT.match(n)], f"{module}: {fun}"
        assert len(set(fun.name_in())) == fun.n_in() and len(set(fun.name_out())) == fun.n_out()


def test_the_prediction_node_keeps_its_documented_signature():
    node = symbolic.prediction_node(_model(), 1, 1.0)
    assert tuple(node.name_in()) == symbolic.NODE_INPUTS
    assert tuple(node.name_out()) == symbolic.NODE_OUTPUTS
    first, probes = compiled._parts(_model(), 1, 1.0)
    assert tuple(first.name_in()) == compiled.PART_A_INPUTS
    assert tuple(first.name_out()) == (*compiled.COMMON_OUTPUTS, *compiled.TO_PROBES)
    assert tuple(probes.name_in()) == compiled.PART_C_INPUTS
    assert tuple(probes.name_out()) == compiled.FINAL_OUTPUTS
