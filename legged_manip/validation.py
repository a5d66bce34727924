"""Small validators shared by every config dataclass.

Each raises ``ConfigError`` with the field's dotted name and the allowed range, so a bad config fails at
construction, before any simulation is built.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Sequence
from typing import Any


class ConfigError(ValueError):
    """A config field holds a value outside what it allows."""


def check_number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                 low_inclusive: bool = True, integer: bool = False) -> None:
    """Check that ``value`` is a finite number (an int when ``integer``) inside [low, high].

    Args:
        name: The field's dotted name, used in the message.
        value: The value to check.
        low: Lower bound, or None for no bound.
        high: Upper bound (inclusive), or None for no bound.
        low_inclusive: Whether ``low`` itself is allowed.
        integer: Require an ``int`` (``bool`` is rejected).
    """
    kind = "an integer" if integer else "a number"
    ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
    if isinstance(value, bool) or not ok_type:
        raise ConfigError(f"{name}: expected {kind}, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{name}: expected a finite number, got {value!r}")
    lo_txt = "(" if not low_inclusive else "["
    allowed = f"{lo_txt}{'-inf' if low is None else low}, {'inf' if high is None else high}]"
    if low is not None and (value < low or (not low_inclusive and value == low)):
        raise ConfigError(f"{name}: {value!r} is outside the allowed range {allowed}")
    if high is not None and value > high:
        raise ConfigError(f"{name}: {value!r} is outside the allowed range {allowed}")


def check_range(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                allow_empty: bool = True) -> None:
    """Check a ``(min, max)`` pair: two finite numbers with min <= max (min < max if not ``allow_empty``).

    Args:
        name: The field's dotted name.
        value: The pair.
        low: Smallest value allowed for min, or None.
        high: Largest value allowed for max, or None.
        allow_empty: Allow min == max (a fixed value).
    """
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise ConfigError(f"{name}: expected a (min, max) pair, got {value!r}")
    lo, hi = value
    check_number(f"{name}[0]", lo, low=low, high=high)
    check_number(f"{name}[1]", hi, low=low, high=high)
    if lo > hi:
        raise ConfigError(f"{name}: inverted range ({lo}, {hi}); min must be <= max")
    if not allow_empty and lo == hi:
        raise ConfigError(f"{name}: empty range ({lo}, {hi}); min must be < max")


def check_choice(name: str, value: Any, choices: Sequence[Any]) -> None:
    """Check that ``value`` is one of ``choices``."""
    if value not in choices:
        raise ConfigError(f"{name}: {value!r} is not one of {list(choices)}")


def check_vector(name: str, value: Any, length: int, *, low: float | None = None, high: float | None = None) -> None:
    """Check a sequence of ``length`` finite numbers, each inside [low, high]."""
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != length:
        raise ConfigError(f"{name}: expected {length} numbers, got {value!r}")
    for i, v in enumerate(value):
        check_number(f"{name}[{i}]", v, low=low, high=high)


def check_field_types(cfg: Any, prefix: str = "") -> None:
    """Check every field of a dataclass against its annotation (bool, int, float, str, tuples, nested configs).

    Only simple annotations are checked; anything else is left to the dataclass's own ``__post_init__``.
    """
    hints = typing.get_type_hints(type(cfg))
    for field in dataclasses.fields(cfg):
        name = f"{prefix}{field.name}"
        _check_type(name, getattr(cfg, field.name), hints[field.name])


def _check_type(name: str, value: Any, hint: Any) -> None:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for option in typing.get_args(hint):
            try:
                _check_type(name, value, option)
                return
            except ConfigError as err:
                errors.append(str(err))
        raise ConfigError(f"{name}: {value!r} does not match {hint}")
    if hint is type(None):
        if value is not None:
            raise ConfigError(f"{name}: expected None, got {value!r}")
        return
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name}: expected a bool, got {type(value).__name__} {value!r}")
        return
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name}: expected an int, got {type(value).__name__} {value!r}")
        return
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{name}: expected a float, got {type(value).__name__} {value!r}")
        return
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name}: expected a str, got {type(value).__name__} {value!r}")
        return
    if origin is tuple:
        if not isinstance(value, tuple | list):
            raise ConfigError(f"{name}: expected a tuple, got {type(value).__name__} {value!r}")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            for i, v in enumerate(value):
                _check_type(f"{name}[{i}]", v, args[0])
        elif args:
            if len(value) != len(args):
                raise ConfigError(f"{name}: expected {len(args)} values, got {len(value)}: {value!r}")
            for i, (v, a) in enumerate(zip(value, args, strict=True)):
                _check_type(f"{name}[{i}]", v, a)
        return
    if dataclasses.is_dataclass(hint) and not isinstance(value, hint):
        raise ConfigError(f"{name}: expected a {hint.__name__}, got {type(value).__name__}")
    if typing.get_origin(hint) is typing.Literal:
        check_choice(name, value, typing.get_args(hint))
