"""Every public function and class has a numpydoc docstring that matches its signature.

After python-control's ``docstrings_test.py``: numpydoc's own validation
(:func:`numpydoc.validate.validate`) over the public names of the packages, each
object checked once under the name of the first package that exports it (the API
reference documents it there). Checked: a docstring with a one-line summary
(``GL08``, ``SS01``, ``SS06``), a ``Parameters`` section that documents every
parameter (``PR01``) and no parameter the signature does not have (``PR02``).

A dataclass or named tuple may document its fields with a docstring under each
field (the settings style of ``STYLE.md``) or in an ``Attributes`` section instead
of ``Parameters``; a protocol class has no parameters of its own. Public methods
are not checked yet.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import itertools
import re
import textwrap

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
from numpydoc.docscrape import NumpyDocString  # noqa: E402  (after the skip)

#: The packages whose public names are checked, in the order of the layers.
PACKAGES = ("setnmpc", "formulations", "formulations.scenarios", "solvers.distance",
            "solvers.planning", "solvers.experiments", "solvers")

#: The numpydoc checks enforced (numpydoc.validate.ERROR_MSGS has their wording).
CHECKS = ("GL08", "SS01", "SS06", "PR01", "PR02")

#: Objects whose docstrings still lack what the checks ask for. They live in
#: ``formulations/scenarios/``, which another work item owns; this set must shrink
#: to empty, and an object that passes must leave it (test_known_missing_is_current).
KNOWN_MISSING = frozenset({
    "formulations.scenarios.CorridorScenario",
    "formulations.scenarios.corridor_scenario",
    "formulations.scenarios.paper_scenario",
    "formulations.scenarios.unicycle_model",
    "formulations.scenarios.walking_robot_model",
})


def _public_names(module) -> list[str]:
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items()
                 if not n.startswith("_") and not inspect.ismodule(v) and n != "annotations"]
    return list(names)


def public_objects() -> dict[str, object]:
    """``{qualified name: object}`` for every public function and class, each once."""
    found: dict[int, tuple[str, object]] = {}
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in _public_names(module):
            obj = getattr(module, name)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                found.setdefault(id(obj), (f"{package}.{name}", obj))
    return dict(found.values())


OBJECTS = public_objects()


def _field_docstrings(cls: type) -> set[str]:
    """Names of the class-body fields followed by a string literal (attribute docstrings)."""
    documented = set()
    for klass in cls.__mro__:
        if not _is_record(klass):
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError):
            continue
        body = tree.body[0].body
        for node, after in itertools.pairwise(body):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)):
                documented.add(node.target.id)
    return documented


def _section_names(obj: object, section: str) -> set[str]:
    """Parameter names in a numpydoc section (``a, b : int`` counts both)."""
    doc = NumpyDocString(inspect.getdoc(obj) or "")
    return {n.strip().lstrip("*") for p in doc[section] for n in p.name.split(",")}


def _is_record(obj: object) -> bool:
    """A dataclass or a named tuple: its fields are its parameters."""
    return inspect.isclass(obj) and (dataclasses.is_dataclass(obj)
                                     or (issubclass(obj, tuple) and hasattr(obj, "_fields")))


def _is_protocol(obj: object) -> bool:
    return inspect.isclass(obj) and bool(getattr(obj, "_is_protocol", False))


def problems(name: str) -> list[str]:
    """The enforced numpydoc errors of one object, after the dataclass and protocol rules."""
    obj = OBJECTS[name]
    errors = []
    for code, message in numpydoc_validate.validate(name)["errors"]:
        if code not in CHECKS:
            continue
        if code == "PR01" and _is_protocol(obj):
            continue
        if code == "PR01" and _is_record(obj):
            missing = set(re.findall(r"'\*{0,2}(\w+)'", message))
            missing -= _field_docstrings(obj) | _section_names(obj, "Attributes")
            if not missing:
                continue
            message = f"Parameters {sorted(missing)} not documented"
        errors.append(f"{code}: {message}")
    return errors


def test_the_public_names_are_found():
    assert len(OBJECTS) > 90
    assert {"setnmpc.predict", "formulations.PlanningProblem", "solvers.planning.MultiStagePlanner",
            "solvers.experiments.run_campaign"} <= set(OBJECTS)
    assert "solvers.exact_distance" not in OBJECTS  # checked as solvers.distance.exact_distance


@pytest.mark.parametrize("name", sorted(set(OBJECTS) - KNOWN_MISSING))
def test_docstring_matches_the_signature(name):
    errors = problems(name)
    assert not errors, f"{name}:\n  " + "\n  ".join(errors)


def test_known_missing_is_current():
    """The known-missing set names only public objects that still fail."""
    assert KNOWN_MISSING <= set(OBJECTS)
    fixed = sorted(n for n in KNOWN_MISSING if not problems(n))
    assert not fixed, f"remove from KNOWN_MISSING, they pass now: {fixed}"
