"""The one door to a reward's symbolic form: refused when it is not the reward's own.

Planners ask a reward for its CasADi form through :func:`symbolic_form`. It refuses
(:class:`NotSymbolic`, with the reason) a form that a subclass inherits past an
override of a numeric method the form restates (:attr:`SetReward.symbolic_mirrors`;
see :func:`symbolic_mismatch`), so a planner never scores a reward other than the one
it was given: the numeric path scores such a reward instead, and the planner says why
in ``Plan.stats["fallback_reason"]``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .symbolic_rewards import NotSymbolic

if TYPE_CHECKING:
    import casadi as ca

    from .reward_base import SetReward

__all__ = ["overridden_past", "symbolic_form", "symbolic_input_form", "symbolic_mismatch"]


def _owner(cls: type, name: str) -> type | None:
    """The class in ``cls.__mro__`` whose body defines ``name``."""
    return next((k for k in cls.__mro__ if name in vars(k)), None)


def _is_root(cls: type, name: str) -> bool:
    """Whether ``cls`` gives the first definition of ``name`` (the base class's own form,
    which raises its own reason or handles the override itself)."""
    return not any(name in vars(k) for k in cls.__mro__[1:])


def symbolic_mismatch(reward: SetReward) -> str | None:
    """Why ``reward``'s symbolic form is not its own, or ``None``.

    The class that defines :meth:`~SetReward.symbolic` (in the method resolution
    order) must be at least as derived as every class that defines a numeric method
    the form restates (the reward's :attr:`~SetReward.symbolic_mirrors`, e.g.
    ``from_distances`` of the wall-following reward), and likewise
    ``symbolic_input`` for ``input_values``: a subclass that overrides a numeric form
    and inherits the symbolic one would be scored by its parent's reward.

    Parameters
    ----------
    reward : SetReward
        The reward.

    Returns
    -------
    str or None
        The reason, naming the classes and the method; ``None`` when the forms agree
        by construction (or the symbolic form is the base class's, which raises).
    """
    return (overridden_past(reward, "symbolic")
            or overridden_past(reward, "symbolic_input", ("input_values",)))


def overridden_past(reward: SetReward, form: str,
                    mirrors: tuple[str, ...] | None = None) -> str | None:
    """Why ``reward``'s ``form`` (a symbolic form, a declared bound) is inherited past an
    override of a numeric method it stands for, or ``None``.

    Parameters
    ----------
    reward : SetReward
        The reward.
    form : str
        The attribute that restates the numeric methods (``"symbolic"``, ``"state_sup"``).
    mirrors : tuple of str, optional
        The numeric methods; default the reward's ``symbolic_mirrors``.

    Returns
    -------
    str or None
        The reason, naming the classes; ``None`` when ``form`` is defined at least as
        far down the method resolution order as every mirror (or is the root
        definition of ``form``).
    """
    cls = type(reward)
    names = getattr(reward, "symbolic_mirrors", ()) if mirrors is None else mirrors
    owner = _owner(cls, form)
    if owner is None or _is_root(owner, form):
        return None
    for numeric in names:
        num_owner = _owner(cls, numeric)
        if num_owner is not None and num_owner is not owner and issubclass(num_owner, owner):
            return (f"{cls.__name__} overrides {numeric}() (in {num_owner.__name__}) but "
                    f"inherits {form}() from {owner.__name__}: that form scores "
                    f"{owner.__name__}'s reward, not this one")
    return None


def symbolic_form(reward: SetReward, center: ca.SX, shape: ca.SX, cov: ca.SX,
                  time: ca.SX | float | None = None) -> ca.SX:
    """``reward.symbolic(center, shape, cov)`` (with ``time`` when the reward moves), checked.

    Parameters
    ----------
    reward : SetReward
        The reward.
    center, shape, cov : casadi.SX
        The set's symbols.
    time : casadi.SX or float, optional
        The plant's step, passed to a :attr:`~SetReward.time_varying` reward.

    Returns
    -------
    casadi.SX
        ``r(S)``.

    Raises
    ------
    NotSymbolic
        With :func:`symbolic_mismatch`'s reason, or the reward's own.
    """
    reason = symbolic_mismatch(reward)
    if reason is not None:
        raise NotSymbolic(reason)
    if reward.time_varying:
        return reward.symbolic(center, shape, cov, time=time)  # type: ignore[call-arg]
    return reward.symbolic(center, shape, cov)


def symbolic_input_form(reward: SetReward, u: ca.SX) -> ca.SX | float:
    """``reward.symbolic_input(u)``, refused as :func:`symbolic_form` refuses.

    Parameters
    ----------
    reward : SetReward
        The reward.
    u : casadi.SX
        The input.

    Returns
    -------
    casadi.SX or float
        ``q(u)``.

    Raises
    ------
    NotSymbolic
        With the reason.
    """
    reason = symbolic_mismatch(reward)
    if reason is not None:
        raise NotSymbolic(reason)
    return reward.symbolic_input(u)
