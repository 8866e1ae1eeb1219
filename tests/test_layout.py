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


#: The packages of the layout (DESIGN.md §2); inside solvers each room is its own.
PACKAGES = ("setnmpc", "formulations", "solvers")
LIBRARY = sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def _package_of(module: str) -> str:
    """``setnmpc``, ``formulations``, ``solvers`` or ``solvers.<room>`` of a dotted name."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "solvers" and len(parts) > 1 \
        and not parts[1].startswith("_") else parts[0]


def _imports(path: Path) -> list[tuple[int, str, list[str]]]:
    """``(line, absolute module, imported names)`` of every import in ``path``."""
    rel = path.relative_to(ROOT).with_suffix("")
    here = list(rel.parts[:-1])            # the package a relative import starts from
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = here[:len(here) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            out.append((node.lineno, module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name, []) for a in node.names]
    return out


def _private_cross_imports(path: Path) -> list[str]:
    rel = path.relative_to(ROOT).with_suffix("")
    own = _package_of(".".join(rel.parts))
    found = []
    for line, module, names in _imports(path):
        target = _package_of(module)
        # a room of solvers may use the private helpers of solvers itself (_markdown)
        if module.split(".")[0] not in PACKAGES or own == target or own.startswith(target + "."):
            continue
        inner = module.split(".")[1:]
        private = [p for p in inner if p.startswith("_")]
        # a private module, or a private submodule imported by name (from pkg import _mod)
        private += [n for n in names if n.startswith("_")
                    and (ROOT / Path(*module.split(".")) / f"{n}.py").exists()]
        if private:
            found.append(f"{rel}:{line}: {module} {names}")
    return found


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_imports_another_packages_private_module(path):
    assert not _private_cross_imports(path)


def test_the_private_import_scan_sees_a_private_import(monkeypatch):
    # the rule must be able to fail: a formulations module with three private imports
    source = ("from setnmpc._validation import as_int\n"
              "from solvers.planning import _discrete\n"
              "import solvers._markdown\n"
              "from setnmpc import cache\n"
              "from ._private_here import x\n")
    monkeypatch.setattr(Path, "read_text", lambda self, encoding=None: source)
    found = _private_cross_imports(ROOT / "formulations" / "probe.py")
    assert [f.split(":")[1] for f in found] == ["1", "2", "3"]


#: The packages whose modules may not import each other in a circle.
CIRCLE_PACKAGES = ("setnmpc", "setnmpc/prediction", "formulations", "formulations/scenarios",
                   "solvers/distance", "solvers/planning", "solvers/experiments")


def _sibling_imports(path: Path, package: str) -> dict[str, bool]:
    """Sibling modules ``path`` imports at run time: ``{module: at module level}``.

    Imports under ``if TYPE_CHECKING:`` are left out (typing only); imports inside
    functions count too (a deferred import that closes a circle is still one), marked
    ``False``. ``from . import x`` and ``from .x import y`` name sibling ``x``.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    siblings = {p.stem for p in (ROOT / package).glob("*.py")}
    found: dict[str, bool] = {}

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for sub in child.orelse:
                    visit(sub, top)
                continue
            if isinstance(child, ast.ImportFrom) and child.level == 1:
                names = [child.module.split(".")[0]] if child.module else \
                    [a.name for a in child.names]
                for name in names:
                    if name in siblings and name != path.stem:
                        found[name] = found.get(name, False) or top
            inner = top and not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                   ast.Lambda))
            visit(child, inner)

    visit(tree, True)
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every elementary circle's smallest rotation, found by depth-first search."""
    out = set()

    def walk(start: str, node: str, path: list[str]) -> None:
        for nxt in graph.get(node, ()):
            if nxt == start:
                out.add(tuple(path))
            elif nxt not in path and nxt > start:
                walk(start, nxt, [*path, nxt])

    for start in graph:
        walk(start, start, [start])
    return [list(c) for c in sorted(out)]


@pytest.mark.parametrize("package", CIRCLE_PACKAGES)
def test_no_package_has_an_import_circle(package):
    """No module imports, directly or through siblings, a module that imports it back
    (``__init__`` aside: it only re-exports). Deferred imports inside functions count;
    ``if TYPE_CHECKING:`` imports do not."""
    graph = {p.stem: set(_sibling_imports(p, package)) - {"__init__"}
             for p in sorted((ROOT / package).glob("*.py")) if p.stem != "__init__"}
    assert _cycles(graph) == []


def test_the_circle_finder_finds_circles():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
