"""Sphinx configuration of the setnmpc documentation site.

Build with ``sphinx-build -W --keep-going -b html docs docs/_build/html``. The API
pages under ``docs/api/`` and the gallery under ``docs/auto_examples/`` are generated
at build time (both are git-ignored).
"""

from __future__ import annotations

import importlib
import inspect
import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import setnmpc  # noqa: E402

project = "setnmpc"
author = "setnmpc developers"
copyright = "setnmpc developers"
version = release = setnmpc.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
templates_path = ["_templates"]
# Sources are the pages below; the committed campaign results, scenario files and
# figures next to them are data (figures are included by path); campaign and
# frontier folders live under results/.
exclude_patterns = [
    "_build",
    "_ext",
    "results",
    "scenarios",
    "figures",
    "compare_distances.md",  # included by studies.rst
    "auto_examples/*.ipynb",
    "auto_examples/*.py",
    "auto_examples/*.zip",
    "auto_examples/*.json",
    "auto_examples/*.md5",
]

html_theme = "pydata_sphinx_theme"
html_title = "setnmpc"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path: list[str] = []

myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # the numpydoc sections carry the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()  # tests/test_docstrings.py validates

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    # Execute the fast examples; custom_scenario (a 4-run campaign on worker
    # processes, about 20 s) is shown without running it.
    "filename_pattern": (r"/(compare_distances|define_model|lane_keeping|plan_once"
                         r"|tutorial|wall_following)\.py$"),
    "reset_argv": "gallery_hooks.argv",
    "image_scrapers": ("gallery_hooks.png_scraper",),
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "show_memory": False,
}

#: The packages whose public names the API reference lists, in the order of the layers.
#: An object re-exported by a later package is documented once, where it first appears.
API_PACKAGES = {
    "setnmpc": "Core mathematics: ellipsoids, sets of densities, models, prediction, "
               "update, filters and the typed errors.",
    "setnmpc.validation": "Argument checks that raise typed errors naming the argument, "
                          "for your own walls, rewards and plants.",
    "setnmpc.cache": "The cache of compiled functions and kernels, with hit/miss counters.",
    "formulations": "Problem statements: walls, rewards and the planning problem.",
    "formulations.scenarios": "Ready-made scenarios: the walking robot, the corridor and the lane.",
    "solvers.distance": "Exact and approximate ellipsoid-to-wall distances.",
    "solvers.planning": "The discrete max–min, continuous and multi-stage planners.",
    "solvers.experiments": "Closed loop, campaigns, presets, figures.",
    "solvers": "The solvers' top-level re-exports.",
}


def public_names(module) -> list[str]:
    """``__all__``, or the names an ``__init__`` re-exports."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items()
                 if not n.startswith("_") and not inspect.ismodule(v)
                 and n not in {"annotations"}]
    return list(names)


def _write_api_pages() -> None:
    """One page per package: its docstring, its own names, links to its re-exports."""
    api = HERE / "api"
    shutil.rmtree(api, ignore_errors=True)  # no stale stub of a name since removed
    api.mkdir()
    homes: dict[int, str] = {}
    for package in API_PACKAGES:
        module = importlib.import_module(package)
        own, again = [], []
        for name in public_names(module):
            obj = getattr(module, name)
            home = homes.setdefault(id(obj), f"{package}.{name}")
            (own if home == f"{package}.{name}" else again).append((name, obj, home))
        title = f"``{package}``"
        lines = [title, "=" * len(title), "", f".. automodule:: {package}",
                 "   :no-members:", "", f".. currentmodule:: {package}", ""]
        for label, kinds in (("Classes", "class"), ("Functions", "function")):
            chosen = [n for n, o, _ in own if _kind(o) == kinds]
            if chosen:
                lines += [label, "-" * len(label), "", ".. autosummary::",
                          "   :toctree: generated/", "   :nosignatures:", ""]
                lines += [f"   {n}" for n in chosen] + [""]
        data = [(n, o) for n, o, _ in own if _kind(o) == "data"]
        if data:
            lines += ["Data", "----", ""]
            for name, obj in data:
                lines += _data_entry(package, name, obj)
        if again:
            lines += ["Re-exported names", "-----------------", "",
                      f"Also importable from ``{package}``, documented where they are defined:",
                      ""]
            lines += [f"* ``{package}.{n}`` — {_role(o)}`{home}`" for n, o, home in again]
            lines.append("")
        text = "\n".join(lines)
        (api / f"{package}.rst").write_text(text, encoding="utf-8")


def _data_entry(package: str, name: str, obj) -> list[str]:
    """A ``.. data::`` entry with the ``#:`` comment of the module that defines ``name``."""
    from sphinx.pycode import ModuleAnalyzer

    doc: list[str] = []
    modules = (m for m in sys.modules if m == package or m.startswith(package + "."))
    for module_name in sorted(modules):
        if getattr(sys.modules[module_name], name, None) is not obj:
            continue
        docs = ModuleAnalyzer.for_module(module_name).find_attr_docs()
        if ("", name) in docs:
            doc = [line for line in docs[("", name)] if line.strip() or doc]
            break
    entry = [f".. data:: {name}"]
    text = repr(obj)
    entry += [f"   :value: {text}"] if len(text) <= 120 else []
    entry.append("")
    entry += [f"   {line}".rstrip() for line in doc]
    return [*entry, ""]


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "class"
    return "function" if callable(obj) else "data"


def _role(obj) -> str:
    return {"class": ":class:", "function": ":func:", "data": ":data:"}[_kind(obj)]


_write_api_pages()

# Base classes autodoc names that have no page here: the standard library's ABC (no
# intersphinx: the build runs offline), the private common base of HalfPlane/Line and
# the type variable of the generic Cache (``Generic[V]``).
nitpick_ignore = [
    ("py:class", "abc.ABC"),
    ("py:class", "formulations.geometry._Hyperplane"),
    ("py:obj", "setnmpc.cache.V"),
]
