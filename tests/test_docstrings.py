"""Every public function, class, method and property has a numpydoc docstring.

After python-control's ``docstrings_test.py``: numpydoc's own validation
(:func:`numpydoc.validate.validate`) over the public names of the packages, each
object checked once under the name of the first package that exports it (the API
reference documents it there), and over the public methods and properties of every
public class, each checked once under the first public class that has it.

Functions and methods: a docstring with a one-line summary (``GL08``, ``SS01``,
``SS06``), a ``Parameters`` section that documents every parameter (``PR01``) and
no parameter the signature does not have (``PR02``), a ``Returns`` section when the
code returns a value (``RT01``) and a ``Yields`` section when it is a generator
(``YD01``). Classes: the same checks against the constructor's signature.
Properties: a docstring with a one-line summary. Raises sections: every exception
type one names must be an exception class known by that name (to the defining
module, the builtins or a module of the packages), and every exception class the
code raises itself (a ``raise`` statement in the function's own body, or in a
class's ``__init__`` / ``__post_init__``) must be named there, or a base class of
it (what called functions raise is not followed).

A dataclass or named tuple may document its fields with a docstring under each
field (the settings style of ``STYLE.md``) or in an ``Attributes`` section instead
of ``Parameters``; a protocol class has no parameters of its own.
"""

from __future__ import annotations

import ast
import builtins
import dataclasses
import functools
import importlib
import inspect
import itertools
import re
import sys
import textwrap

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
from numpydoc.docscrape import NumpyDocString  # noqa: E402  (after the skip)

from setnmpc.errors import InvalidInputError  # noqa: E402

#: The packages whose public names are checked, in the order of the layers.
PACKAGES = ("setnmpc", "setnmpc.validation", "setnmpc.cache", "formulations",
            "formulations.scenarios", "solvers.distance", "solvers.planning",
            "solvers.experiments", "solvers")

#: The numpydoc checks enforced on functions, classes and methods
#: (numpydoc.validate.ERROR_MSGS has their wording).
CHECKS = ("GL08", "SS01", "SS06", "PR01", "PR02", "RT01", "YD01")

#: The checks enforced on properties: a docstring with a one-line summary.
PROPERTY_CHECKS = ("GL08", "SS01", "SS06")

#: Objects exempt from the checks: none, every public object passes. An entry added
#: here must fail today, and leaves once it passes (test_exemptions_are_current).
EXEMPT: frozenset[str] = frozenset()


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


def _is_own(klass: type) -> bool:
    """A class defined in one of the checked packages (not stdlib, numpy, typing)."""
    return klass.__module__.split(".")[0] in {p.split(".")[0] for p in PACKAGES}


def _member(value: object) -> tuple[str, object] | None:
    """``("method" | "property", function or property)`` of a class-body value, else None."""
    if isinstance(value, (staticmethod, classmethod)):
        value = value.__func__
    if inspect.isfunction(value):
        return "method", value
    if isinstance(value, (property, functools.cached_property)):
        return "property", value
    return None


def public_members() -> dict[str, tuple[str, object]]:
    """``{qualified name: (kind, object)}`` for the public methods and properties.

    The members of every class in :data:`OBJECTS` that the package itself defines
    (on the class or an own base class; what stdlib, numpy or ``typing`` bases
    bring is not ours to document), each once, under the first public class that
    has it. Private names and dunders are skipped except ``__call__``; the
    dunders a dataclass or named tuple generates are skipped with them, and a
    constructor is documented by its class's docstring.
    """
    found: dict[int, tuple[str, tuple[str, object]]] = {}
    for cls_name, cls in OBJECTS.items():
        if not inspect.isclass(cls):
            continue
        seen: set[str] = set()
        for klass in cls.__mro__:
            if not _is_own(klass):
                continue
            fields = getattr(klass, "__dataclass_fields__", {})
            for attr, value in vars(klass).items():
                if attr in seen or (attr.startswith("_") and attr != "__call__"):
                    continue
                seen.add(attr)
                if attr in fields:  # a field's default value, even a function
                    continue
                member = _member(value)
                if member is not None:
                    found.setdefault(id(member[1]), (f"{cls_name}.{attr}", member))
    return dict(found.values())


MEMBERS = public_members()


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


def _function(obj: object) -> object:
    """The function behind a property (its getter) or the object itself."""
    if isinstance(obj, property):
        return obj.fget
    if isinstance(obj, functools.cached_property):
        return obj.func
    return obj


def _raised_names(obj: object) -> set[str]:
    """The exception names a ``Raises`` section lists (``TypeError, ValueError`` counts both)."""
    doc = NumpyDocString(inspect.getdoc(_function(obj)) or "")
    return {n.strip() for p in doc["Raises"] for n in (p.type or p.name).split(",") if n.strip()}


def _resolve(name: str, module) -> object:
    """``name`` (dotted or not) in ``module``'s namespace, the builtins or a package module."""
    head, *rest = name.split(".")
    tops = {p.split(".")[0] for p in PACKAGES}
    scopes = [vars(module), vars(builtins)] + [
        vars(m) for n, m in sorted(sys.modules.items())
        if m is not None and n.split(".")[0] in tops]
    obj = next((scope[head] for scope in scopes if head in scope), None)
    for part in rest:
        obj = getattr(obj, part, None)
    return obj


def problems(name: str) -> list[str]:
    """The enforced errors of one object.

    numpydoc's, after the dataclass and protocol rules, and the exceptions its own
    code raises that its Raises section misses.
    """
    kind, obj = MEMBERS.get(name, ("object", OBJECTS.get(name)))
    checks = PROPERTY_CHECKS if kind == "property" else CHECKS
    errors = []
    for code, message in numpydoc_validate.validate(name)["errors"]:
        if code not in checks:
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
    undocumented = _undocumented_raises(obj)
    if undocumented:
        errors.append(f"RS (own): raises {undocumented}, which the Raises section does not "
                      "name (nor a base class of them)")
    return errors


def _own_raises(function: object) -> set[str]:
    """Names of the exceptions ``raise X`` / ``raise X(...)`` in the body itself.

    Nested functions and classes are not the function's own code; a bare ``raise``
    re-raises what a caller already knows about.
    """
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(function))).body[0]
    except (OSError, TypeError):
        return set()
    found: set[str] = set()

    def walk(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda,
                                  ast.ClassDef)):
                continue
            if isinstance(child, ast.Raise) and child.exc is not None:
                exc = child.exc.func if isinstance(child.exc, ast.Call) else child.exc
                if isinstance(exc, ast.Name):
                    found.add(exc.id)
                elif isinstance(exc, ast.Attribute):
                    found.add(exc.attr)
            walk(child)

    walk(tree)
    return found


def _undocumented_raises(obj: object) -> list[str]:
    """Exception classes the code of ``obj`` raises itself that its Raises section misses.

    A class's code is its ``__post_init__`` or ``__init__`` (the one it defines);
    an exception counts as documented when the section names it or a base class.
    """
    target = _function(obj)
    if inspect.isclass(target):
        if _is_protocol(target):
            return []
        target = vars(target).get("__post_init__") or vars(target).get("__init__")
        if target is None:
            return []
    if not inspect.isfunction(target):
        return []
    module = sys.modules[target.__module__]
    documented = [_resolve(n, module) for n in _raised_names(obj)]
    missing = []
    for raised in sorted(_own_raises(target)):
        cls = _resolve(raised, module)
        if not (inspect.isclass(cls) and issubclass(cls, BaseException)):
            continue
        if not any(inspect.isclass(d) and issubclass(cls, d) for d in documented):
            missing.append(raised)
    return missing


def test_the_public_names_are_found():
    assert len(OBJECTS) > 90
    assert {"setnmpc.predict", "formulations.PlanningProblem", "solvers.planning.MultiStagePlanner",
            "solvers.experiments.run_campaign"} <= set(OBJECTS)
    assert "solvers.exact_distance" not in OBJECTS  # checked as solvers.distance.exact_distance


def test_the_public_members_are_found():
    methods = {n for n, (kind, _) in MEMBERS.items() if kind == "method"}
    properties = set(MEMBERS) - methods
    assert len(methods) > 100 and len(properties) > 50
    assert {"setnmpc.Ellipsoid.affine", "solvers.planning.MultiStagePlanner.solve",
            "solvers.distance.CountingDistance.__call__",
            "formulations.scenarios.SimulatedPlant.step"} <= methods
    assert "setnmpc.Ellipsoid.dim" in properties
    # Private names, dunders other than __call__, and what dataclasses, named
    # tuples and stdlib bases bring are not checked.
    assert all(not n.rsplit(".", 1)[1].startswith("_") or n.endswith(".__call__")
               for n in MEMBERS)
    assert not any(n.endswith((".count", ".index", ".with_traceback")) for n in MEMBERS)


@pytest.mark.parametrize("name", sorted((set(OBJECTS) | set(MEMBERS)) - EXEMPT))
def test_docstring_matches_the_signature(name):
    errors = problems(name)
    assert not errors, f"{name}:\n  " + "\n  ".join(errors)


def test_exemptions_are_current():
    """The exemption sets name only public objects that still fail."""
    assert EXEMPT <= set(OBJECTS) | set(MEMBERS)
    fixed = sorted(n for n in EXEMPT if not problems(n))
    assert not fixed, f"remove from the exemption sets, they pass now: {fixed}"


@pytest.mark.parametrize("name", sorted(set(OBJECTS) | set(MEMBERS)))
def test_raises_names_exception_types(name):
    obj = MEMBERS[name][1] if name in MEMBERS else OBJECTS[name]
    module = sys.modules[_function(obj).__module__]
    unknown = sorted(n for n in _raised_names(obj)
                     if not (inspect.isclass(found := _resolve(n, module))
                             and issubclass(found, BaseException)))
    assert not unknown, f"{name}: the Raises section names no exception class: {unknown}"


def _raises_documented_by_base(value):
    """Reject negative values.

    Raises
    ------
    ValueError
        For a negative value.
    """
    if value < 0:
        raise InvalidInputError("negative", argument="value")


def _raises_undocumented(value):
    """Reject negative values (but say nothing of how)."""
    def inner():
        raise KeyError("nested code is not the function's own")

    if value < 0:
        raise TypeError("negative")
    try:
        inner()
    except KeyError:
        raise


def test_the_raises_check_reads_the_code():
    assert _undocumented_raises(_raises_documented_by_base) == []
    assert _undocumented_raises(_raises_undocumented) == ["TypeError"]
