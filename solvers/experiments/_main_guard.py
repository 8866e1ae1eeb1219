"""The ``if __name__ == "__main__":`` guard a campaign script needs, checked before a pool starts.

A campaign's local pool starts its workers with ``spawn``: each worker imports the
script that started the campaign (as ``__mp_main__``) before it runs a task. A call
of :func:`~solvers.experiments.run_campaign` at the top level of that script then
runs again in every worker, which finds the campaign folder locked and dies, and
the parent sees a ``BrokenProcessPool``. Three checks turn that into a
:class:`~setnmpc.errors.CampaignError` that says what to do:

* in the parent, before the pool starts: the line of the script that leads to the
  campaign is not inside an ``if __name__ == "__main__":`` block (read from the
  script's source with :mod:`ast`; an interactive session, a notebook and a
  package run with ``python -m pkg`` are not checked, as their workers do not
  import them again);
* in the parent, before the pool starts: the main module names a file that does
  not exist (a script piped to ``python -``), so no worker could import it;
* in a worker, while it imports the script (``multiprocessing``'s own test for a
  process that has not finished bootstrapping);
* in the parent, when the pool breaks anyway.
"""

from __future__ import annotations

import ast
import multiprocessing
import sys
from functools import cache
from pathlib import Path
from types import FrameType

from setnmpc.errors import CampaignError

__all__ = ["broken_pool_error", "check_main_guard"]

#: Why the guard is needed and what to do: every message ends with it.
FIX = ("the pool starts its workers with multiprocessing's 'spawn', and each worker "
       "imports the script again before it runs a task; put the campaign call under "
       "`if __name__ == \"__main__\":`")


def check_main_guard(what: str) -> None:
    """Refuse a campaign that its pool's workers would start again.

    Parameters
    ----------
    what : str
        The function that is about to start a local process pool (for the message).

    Raises
    ------
    CampaignError
        With ``reason="main-guard"`` in a spawned worker that is still importing the
        main script, or when the main script calls ``what`` from a line outside an
        ``if __name__ == "__main__":`` block; with ``reason="main-file"`` when the main
        module names a file that does not exist (``python - < script.py``), which no
        worker could import.
    """
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise CampaignError(
            f"{what} was called in a worker process of a campaign while the worker imported "
            f"the script that started the campaign, which calls it at its top level: {FIX}",
            reason="main-guard")
    how = _how_workers_import_main()
    if how is None:
        return
    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    if how == "path" and isinstance(main_file, str) and not Path(main_file).is_file():
        raise CampaignError(
            f"{what} cannot start its pool's workers: they import the main module, and its "
            f"file {main_file!r} does not exist (a script read from standard input, say); "
            "run the campaign from a script file, or give an executor of your own",
            reason="main-file")
    line = _unguarded_main_line()
    if line is not None:
        path, number = line
        raise CampaignError(
            f"{what} is called from {path}, line {number}, outside "
            f"`if __name__ == \"__main__\":`, so every worker of the campaign's pool would "
            f"run that line and start the campaign again: {FIX}",
            reason="main-guard")


def broken_pool_error(what: str, exc: BaseException) -> CampaignError:
    """The error to raise when a worker of the local pool ended before returning.

    Parameters
    ----------
    what : str
        The campaign function whose pool broke.
    exc : BaseException
        The pool's ``BrokenProcessPool``.

    Returns
    -------
    CampaignError
        With ``reason="worker-died"``.
    """
    return CampaignError(
        f"a worker process of {what}'s pool ended before returning a result ({exc}). "
        "When the campaign is started from a script, the usual cause is a call outside "
        f"`if __name__ == \"__main__\":`: {FIX}. Otherwise a worker was killed (out of "
        "memory, a signal); its own error, if any, is printed above", reason="worker-died")


def _how_workers_import_main() -> str | None:
    """How a spawned worker imports the main module: ``"path"``, ``"module"`` or not at all.

    As :mod:`multiprocessing.spawn` decides it: a main module with a spec (``python -m
    name``) is run again by name, except a package's ``__main__`` (``python -m pkg``),
    which the workers skip; one without a spec (``python script.py``) by its file.
    """
    main = sys.modules.get("__main__")
    if main is None:
        return None
    spec = getattr(main, "__spec__", None)
    name = getattr(spec, "name", None)
    if name is not None:
        return None if name == "__main__" or name.endswith(".__main__") else "module"
    return "path" if isinstance(getattr(main, "__file__", None), str) else None


def _unguarded_main_line() -> tuple[str, int] | None:
    """``(script, line)`` when the running main script reaches here from an unguarded line."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not isinstance(path, str) or not path.endswith(".py"):
        return None
    frame: FrameType | None = sys._getframe(1)
    while frame is not None:
        if (frame.f_globals is main.__dict__ and frame.f_code.co_name == "<module>"
                and Path(frame.f_code.co_filename).resolve() == Path(path).resolve()):
            number = frame.f_lineno
            guarded = _guarded_lines(str(Path(path).resolve()))
            if guarded is None or number in guarded:
                return None
            return path, number
        frame = frame.f_back
    return None


@cache
def _guarded_lines(path: str) -> frozenset[int] | None:
    """The lines of ``path`` inside ``if __name__ == "__main__":`` blocks.

    ``None`` (not checked) when the file cannot be read or parsed, or when it tests
    ``__name__`` some other way (``!=``, in a function): the guard may then be one
    this reading does not see.
    """
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"), filename=path)
    except (OSError, SyntaxError, ValueError):
        return None
    lines: set[int] = set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.Compare) or not _compares_main(node):
            continue
        if not isinstance(node.ops[0], ast.Eq) or len(node.ops) != 1:
            return None
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and any(
                isinstance(n, ast.Compare) and _compares_main(n) for n in ast.walk(node.test)):
            for stmt in node.body:
                lines.update(range(stmt.lineno, (stmt.end_lineno or stmt.lineno) + 1))
    return frozenset(lines)


def _compares_main(test: ast.Compare) -> bool:
    """A comparison of ``__name__`` with ``"__main__"`` (either order)."""
    sides = [test.left, *test.comparators]
    return (any(isinstance(s, ast.Name) and s.id == "__name__" for s in sides)
            and any(isinstance(s, ast.Constant) and s.value == "__main__" for s in sides))
