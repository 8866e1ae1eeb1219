"""Scenario-file tables to typed keyword arguments: unknown keys and wrong types named."""

from __future__ import annotations

import math
import types
import typing
from dataclasses import fields

from setnmpc.errors import InvalidInputError, InvalidTypeError

_DEG = math.pi / 180.0


def table_of(data: dict[str, object], key: str) -> dict[str, object]:
    table = data.get(key, {})
    if not isinstance(table, dict):
        raise InvalidInputError(f"{key}: expected a table [{key}], got {table!r}")
    return table


def parameter_overrides(table: dict[str, object], ptype: type | None) -> dict[str, object]:
    """``[scenario]`` entries as keywords of the factory (degrees converted, types checked)."""
    if ptype is None:
        return dict(table)
    table = dict(table)
    for angle in getattr(ptype, "angle_fields", ()):
        deg_key = f"{angle}_deg"
        if deg_key in table:
            if angle in table:
                raise InvalidInputError(f"[scenario] {deg_key}: give {angle} (radians) or "
                                        f"{deg_key} (degrees), not both", argument=deg_key)
            value = _coerce(table.pop(deg_key), float, f"[scenario] {deg_key}")
            table[angle] = value * _DEG  # type: ignore[operator]
    return overrides(table, ptype, "[scenario]")


def overrides(table: dict[str, object], cls: type, where: str) -> dict[str, object]:
    hints = typing.get_type_hints(cls)
    names = [f.name for f in fields(cls)]
    out = {}
    for key, value in table.items():
        if key not in names:
            extra = [f"{a}_deg" for a in getattr(cls, "angle_fields", ())]
            raise InvalidInputError(f"{where} {key}: unknown key; known: {sorted(names + extra)}",
                                    argument=key)
        out[key] = _coerce(value, hints[key], f"{where} {key}")
    return out


def _describe(hint: object) -> str:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list, each item {_describe(args[0])}"
        return f"a list of {len(args)} numbers"
    if origin in (typing.Union, types.UnionType):
        return " or ".join([_describe(a) for a in args if a is not type(None)] + ["false"])
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    return {bool: "true or false", int: "an integer", float: "a number",
            str: "a string"}.get(hint, str(hint))  # type: ignore[call-overload]


def _coerce(value: object, hint: object, key: str) -> object:
    """``value`` as the field type ``hint`` (TOML lists become tuples), or an
    :class:`~setnmpc.InvalidTypeError` (a ``ValueError`` and a ``TypeError``) naming the field."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    ok = True
    if origin in (typing.Union, types.UnionType) and type(None) in args:
        if value is False:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        try:
            return _coerce(value, inner, key)
        except ValueError:
            ok = False
    elif origin is tuple:
        variadic = len(args) == 2 and args[1] is Ellipsis
        ok = isinstance(value, list) and (variadic or len(value) == len(args))
        if ok and isinstance(value, list):
            items = [args[0]] * len(value) if variadic else list(args)
            return tuple(_coerce(v, h, f"{key}[{i}]")
                         for i, (v, h) in enumerate(zip(value, items, strict=True)))
    elif hint is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok:
            return float(value)  # type: ignore[arg-type]
    elif hint is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif hint in (bool, str):
        ok = isinstance(value, hint)
    elif origin is typing.Literal:
        ok = value in args
    else:  # a field type without a check here: the dataclass validates the value
        return value
    if not ok:
        # the field's name (``[scenario] start[0]`` → ``start``), as the dataclass names it
        field_name = key.rsplit(" ", 1)[-1].split("[", 1)[0]
        raise InvalidTypeError(f"{key}: expected {_describe(hint)}, got {value!r}",
                               argument=field_name)
    return value
