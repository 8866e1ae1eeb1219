"""The typed exceptions every layer of setnmpc raises.

One family under :class:`SetnmpcError`. Each class also derives from the built-in
exception callers already catch (``ValueError``, ``TypeError``, ``RuntimeError``),
so ``except ValueError`` keeps working. What a caller may need to act on (the
argument, the batch item, the solver status) is carried in attributes, never to
be parsed back out of the message.
"""

from __future__ import annotations

__all__ = ["BatchError", "CampaignError", "DimensionError", "InvalidInputError", "InvalidTypeError",
           "MissingDependencyError", "PlanningError", "SetnmpcError", "SolverError"]


class SetnmpcError(Exception):
    """Base class of every error setnmpc raises on purpose.

    Errors pickle with their fields (campaign workers send them to the parent
    process), whatever their constructor's signature.
    """

    def __reduce__(self) -> tuple:
        return _rebuild, (type(self), self.args, self.__dict__)


def _rebuild(cls: type[SetnmpcError], args: tuple, fields: dict) -> SetnmpcError:
    """Unpickle without calling ``cls.__init__`` (its signature may differ from ``args``)."""
    err = cls.__new__(cls)
    err.args = args
    err.__dict__.update(fields)
    return err


class InvalidInputError(SetnmpcError, ValueError):
    """A value given to a public function or constructor is not acceptable.

    Parameters
    ----------
    message : str
        What was wrong, naming the argument.
    argument : str, optional
        The argument's name.

    Attributes
    ----------
    argument : str or None
    """

    def __init__(self, message: str, *, argument: str | None = None) -> None:
        super().__init__(message)
        self.argument = argument


class InvalidTypeError(InvalidInputError, TypeError):
    """A value of the wrong type (e.g. a float where an integer index is needed).

    Parameters
    ----------
    message, argument : str
        As in :class:`InvalidInputError` (``argument`` optional, a keyword); the
        message names the argument, the type expected and the type given.
    """


class DimensionError(InvalidInputError):
    """An array has the wrong number of dimensions or the wrong size.

    Parameters
    ----------
    message : str
        What was wrong: the argument, the shape expected and the shape given.
    argument : str, optional
        The array argument's name, kept as the attribute ``argument``.
    """


class MissingDependencyError(SetnmpcError, ImportError):
    """An optional package a feature needs is not installed.

    Parameters
    ----------
    message : str
        What is missing and the ``pip install`` line that installs it.
    package : str
        The missing package's import name (``"pandas"``, ``"do_mpc"``).
    extra : str
        The extra of ``setnmpc`` that installs it (``pip install 'setnmpc[extra]'`` from
        PyPI, ``pip install ".[extra]"`` in a clone).

    Attributes
    ----------
    package, extra : str
    """

    def __init__(self, message: str, *, package: str, extra: str) -> None:
        super().__init__(message)
        self.package = package
        self.extra = extra


def require_optional(package: str, extra: str, feature: str) -> object:
    """Import an optional ``package``, or raise :class:`MissingDependencyError` naming ``extra``.

    Parameters
    ----------
    package : str
        The import name.
    extra : str
        The ``setnmpc`` extra that installs it.
    feature : str
        What needs it, for the message.

    Returns
    -------
    module
        The imported package.

    Raises
    ------
    MissingDependencyError
        If the import fails.
    """
    import importlib

    try:
        return importlib.import_module(package)
    except ImportError as err:
        raise MissingDependencyError(
            f"{feature} needs the optional package {package!r}: pip install 'setnmpc[{extra}]' "
            f"(from PyPI) or pip install \".[{extra}]\" (in a clone of the repository)",
            package=package, extra=extra) from err


class BatchError(SetnmpcError, ValueError):
    """One item of a batch is invalid: an input, or a result computed from it.

    Parameters
    ----------
    message : str
        What was wrong (it names the batch index too, for people).
    batch_index : int
        The first offending item.
    argument : str, optional
        The batched quantity (``"centers"``, ``"predicted covariance"``, ...).

    Attributes
    ----------
    batch_index : int
    argument : str or None
    """

    def __init__(self, message: str, *, batch_index: int,
                 argument: str | None = None) -> None:
        super().__init__(message)
        self.batch_index = int(batch_index)
        self.argument = argument


class SolverError(SetnmpcError, RuntimeError):
    """A numerical solver did not return a result that can be trusted.

    Parameters
    ----------
    message : str
        What happened (solver, status and, where possible, a reproducer).
    status : str, optional
        The solver's own status string (e.g. ``"optimal_inaccurate"``).
    method : str, optional
        The method of setnmpc that ran the solver (e.g. ``"socp"``).
    solver : str, optional
        The numerical engine (e.g. ``"CLARABEL (via cvxpy)"``).
    batch_index : int, optional
        The first batch item concerned, when the solve was batched.

    Attributes
    ----------
    status, method, solver : str or None
    batch_index : int or None
    """

    def __init__(self, message: str, *, status: str | None = None, method: str | None = None,
                 solver: str | None = None, batch_index: int | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.method = method
        self.solver = solver
        self.batch_index = None if batch_index is None else int(batch_index)


class PlanningError(SetnmpcError, RuntimeError):
    """A prediction or reward failed inside a planner's search tree.

    Parameters
    ----------
    message : str
        What failed; ``(input prefix …)`` is appended.
    prefix : tuple
        The input prefix (values of the inputs) whose prediction or reward failed.
    argument : str, optional
        The argument at fault, when one is (``"stage_reward"`` for a reward that
        returned a value that is not finite).

    Attributes
    ----------
    prefix : tuple
    argument : str or None
    """

    def __init__(self, message: str, prefix: tuple, *, argument: str | None = None) -> None:
        super().__init__(f"{message} (input prefix {prefix})")
        self.prefix = prefix
        self.argument = argument


class CampaignError(SetnmpcError, RuntimeError):
    """A campaign cannot run its simulations in worker processes.

    Most often a script that starts a campaign without ``if __name__ == "__main__":``:
    the local pool's workers are started with ``spawn``, so each one imports the
    script again, and an unguarded campaign call would run once more in every worker.

    Parameters
    ----------
    message : str
        What happened and how to fix it.
    reason : {"main-guard", "main-file", "worker-died"}
        ``"main-guard"``: the call was made where a worker would repeat it (at the top
        level of a script, or in a worker while it imports that script);
        ``"main-file"``: the main module's file does not exist, so no worker can
        import it; ``"worker-died"``: a worker of the pool ended before returning a
        result.

    Attributes
    ----------
    reason : str
    """

    def __init__(self, message: str, *, reason: str) -> None:
        super().__init__(message)
        self.reason = reason
