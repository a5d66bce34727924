"""Config validation declared on the fields and walked once, for both packages (``legged_manip`` and ``rsl_rl_ext``
import it; it imports neither, so the task and the learner share one :class:`ConfigError`).

A config dataclass declares the bounds of a field in its annotation, ``x: Annotated[float, Range(0.0, 1.0)] = 0.5``,
with the markers of this module (:class:`Range`, :class:`Pair`, :class:`Length`, :class:`Choice`, :class:`Fields`,
:class:`Check`). :func:`validate` walks a config tree: it checks every field's type and markers and calls each
config's ``cross_checks(path)`` (checks that tie several fields together), building every path from the real
nesting. A root config (one the command line exposes as a whole, e.g. ``env`` or ``agent``) calls
``validate(self, "<its flag prefix>")`` in its ``__post_init__``, so a bad value fails at construction and the
message names the flag a user types: ``--env.sim.terrain.horizontal-scale: 0.3 is outside the allowed range``.

The small ``check_*`` functions check one value under a given name, for cross checks and for code outside configs.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any


class ConfigError(ValueError):
    """A config field holds a value outside what it allows."""


def flag(path: str) -> str:
    """The command-line flag of a dotted field path: ``env.sim.terrain.horizontal_scale`` ->
    ``--env.sim.terrain.horizontal-scale`` (an index suffix such as ``[3]`` is kept)."""
    return "--" + path.replace("_", "-")


def join(path: str, name: str | int) -> str:
    """The path of field (or key) ``name`` below ``path``; an int is an index (``path[3]``)."""
    if isinstance(name, int):
        return f"{path}[{name}]"
    return f"{path}.{name}" if path else str(name)


# ---------------------------------------------------------------------------------------------------------------------
# Checks of one value under a display name
# ---------------------------------------------------------------------------------------------------------------------


def check_number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                 low_inclusive: bool = True, integer: bool = False) -> None:
    """Check that ``value`` is a finite number (an int when ``integer``) inside [low, high].

    Args:
        name: The field's name as shown in the message (a flag or a dotted name).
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
        name: The field's name as shown in the message.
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


def _is_sequence(value: Any) -> bool:
    """Whether ``value`` is a tuple or a list."""
    return isinstance(value, tuple | list)


@dataclass(frozen=True)
class Range:
    """A number inside [low, high] (``(low, high]`` with ``low_open``); on a tuple, every element."""

    low: float | None = None
    """Lower bound, or None for none."""
    high: float | None = None
    """Upper bound (inclusive), or None for none."""
    low_open: bool = False
    """Exclude ``low`` itself."""
    integer: bool = False
    """Require an int."""

    def check(self, path: str, value: Any, names: Callable[[str], str] = flag) -> None:
        """Raise a ConfigError naming ``path``'s flag unless ``value`` (or each element of it) is inside."""
        items = enumerate(value) if _is_sequence(value) else [(None, value)]
        for i, v in items:
            name = names(path if i is None else join(path, i))
            check_number(name, v, low=self.low, high=self.high, low_inclusive=not self.low_open, integer=self.integer)


@dataclass(frozen=True)
class Pair:
    """A ``(min, max)`` pair of finite numbers inside [low, high] with min <= max (min < max unless
    ``allow_empty``)."""

    low: float | None = None
    """Smallest value allowed for min, or None."""
    high: float | None = None
    """Largest value allowed for max, or None."""
    allow_empty: bool = True
    """Allow min == max (a fixed value)."""

    def check(self, path: str, value: Any, names: Callable[[str], str] = flag) -> None:
        """Raise a ConfigError naming ``path``'s flag unless ``value`` is such a pair."""
        check_range(names(path), value, low=self.low, high=self.high, allow_empty=self.allow_empty)


@dataclass(frozen=True)
class Length:
    """A tuple of exactly ``n`` entries, or of at least ``min`` entries."""

    n: int | None = None
    """Required length, or None."""
    min: int = 0
    """Smallest length allowed."""

    def check(self, path: str, value: Any, names: Callable[[str], str] = flag) -> None:
        """Raise a ConfigError naming ``path``'s flag unless ``value`` has the required length."""
        if not _is_sequence(value):
            return  # a scalar where a scalar is allowed (e.g. ``float | tuple[float, ...]``)
        if self.n is not None and len(value) != self.n:
            raise ConfigError(f"{names(path)}: expected {self.n} values, got {len(value)}: {value!r}")
        if len(value) < self.min:
            raise ConfigError(f"{names(path)}: needs at least {self.min} entries, got {value!r}")


class Choice:
    """One of the given values; on a tuple, every element."""

    def __init__(self, *options: Any) -> None:
        """Allow exactly ``options``."""
        self.options: tuple[Any, ...] = options
        """The allowed values."""

    def __repr__(self) -> str:
        """``Choice('a', 'b')``."""
        return f"Choice{self.options!r}"

    def check(self, path: str, value: Any, names: Callable[[str], str] = flag) -> None:
        """Raise a ConfigError naming ``path``'s flag unless ``value`` (or each element of it) is an option."""
        items = enumerate(value) if _is_sequence(value) else [(None, value)]
        for i, v in items:
            check_choice(names(path if i is None else join(path, i)), v, self.options)


class Fields:
    """Markers on fields of a nested config that hold only where this field uses it, e.g. a schedule whose values
    must stay in [0, 1]: ``Annotated[LinearSchedule, Fields(start=Range(0, 1), end=Range(0, 1))]``."""

    def __init__(self, **markers: Any) -> None:
        """One marker (or a tuple of markers) per sub-field name."""
        self.markers: dict[str, tuple[Any, ...]] = {
            k: tuple(m) if isinstance(m, tuple) else (m,) for k, m in markers.items()
        }
        """Sub-field name -> markers."""

    def __repr__(self) -> str:
        """``Fields(start=..., end=...)``."""
        return f"Fields({self.markers!r})"

    def check(self, path: str, value: Any, names: Callable[[str], str] = flag) -> None:
        """Check each named sub-field of ``value`` against its markers."""
        for name, markers in self.markers.items():
            for marker in markers:
                marker.check(join(path, name), getattr(value, name), names)


class Check:
    """A field check that is no bound: ``func(value)`` returns an error text (``None`` when the value is fine)."""

    def __init__(self, func: Callable[[Any], str | None]) -> None:
        """Wrap ``func``."""
        self.func = func
        """The check."""

    def __repr__(self) -> str:
        """``Check(<name>)``."""
        return f"Check({getattr(self.func, '__name__', self.func)!r})"

    def check(self, path: str, value: Any, names: Callable[[str], str] = flag) -> None:
        """Raise a ConfigError naming ``path``'s flag with ``func``'s text if it returns one."""
        problem = self.func(value)
        if problem is not None:
            raise ConfigError(f"{names(path)}: {problem}")


MARKERS = (Range, Pair, Length, Choice, Fields, Check)
"""The marker types :func:`validate` applies."""


# ---------------------------------------------------------------------------------------------------------------------
# The walker
# ---------------------------------------------------------------------------------------------------------------------


def _split_annotated(hint: Any) -> tuple[Any, tuple[Any, ...]]:
    """``(base type, markers)`` of an annotation (markers from ``Annotated[...]``, also inside ``X | None``)."""
    markers: list[Any] = []
    if typing.get_origin(hint) is typing.Annotated:
        base, *meta = typing.get_args(hint)
        markers.extend(m for m in meta if isinstance(m, MARKERS))
        hint = base
    return hint, tuple(markers)


def validate(cfg: Any, path: str = "", names: Callable[[str], str] | None = None) -> None:
    """Check a config tree: every field's type and declared markers, nested configs (also the values of dicts of
    configs) and each config's ``cross_checks(path)``; every message names the field's flag.

    Args:
        cfg: A dataclass instance.
        path: The dotted path of ``cfg`` on the command line (``"env"``, ``"agent"``, ``"env.sim"``).
        names: How messages name a dotted field path (e.g. ``pickup.trials`` -> ``--trials``); default :func:`flag`.
            The declared markers follow it; ``cross_checks`` methods name their fields themselves.
    """
    names = names or flag
    hints = typing.get_type_hints(type(cfg), include_extras=True)
    for field in dataclasses.fields(cfg):
        sub = join(path, field.name)
        value = getattr(cfg, field.name)
        _check_value(sub, value, hints[field.name], names)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            validate(value, sub, names)
        elif isinstance(value, dict):
            for key, item in value.items():
                if dataclasses.is_dataclass(item) and not isinstance(item, type):
                    validate(item, join(sub, str(key)), names)
    cross = getattr(cfg, "cross_checks", None)
    if cross is not None:
        cross(path)


def _check_value(path: str, value: Any, annotation: Any, names: Callable[[str], str] = flag) -> None:
    """Check one value against its annotation: the type, then the declared markers (not on None)."""
    hint, markers = _split_annotated(annotation)
    _check_type(path, value, hint, names)
    if value is not None:
        for marker in markers:
            marker.check(path, value, names)


_SCALARS: dict[type, tuple[str, type | types.UnionType]] = {
    bool: ("a", bool), int: ("an", int), float: ("a", int | float), str: ("a", str)}
"""Scalar annotations: the article of their name in messages and the Python types they accept (a bool is never an
int or a float here)."""


def _check_type(path: str, value: Any, hint: Any, names: Callable[[str], str] = flag) -> None:
    """Check ``value`` against a simple annotation (bool, int, float, str, tuples, unions, configs, Literal)."""
    name = names(path)
    hint, _ = _split_annotated(hint)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        for option in typing.get_args(hint):
            try:
                _check_type(path, value, option, names)
                return
            except ConfigError:
                pass
        raise ConfigError(f"{name}: {value!r} does not match {hint}")
    if hint is type(None):
        if value is not None:
            raise ConfigError(f"{name}: expected None, got {value!r}")
        return
    if hint in _SCALARS:
        article, accepted = _SCALARS[hint]
        if (isinstance(value, bool) and hint is not bool) or not isinstance(value, accepted):
            raise ConfigError(f"{name}: expected {article} {hint.__name__}, got {type(value).__name__} {value!r}")
        return
    if origin is tuple:
        if not isinstance(value, tuple | list):
            raise ConfigError(f"{name}: expected a tuple, got {type(value).__name__} {value!r}")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            for i, v in enumerate(value):
                _check_type(join(path, i), v, args[0], names)
        elif args:
            if len(value) != len(args):
                raise ConfigError(f"{name}: expected {len(args)} values, got {len(value)}: {value!r}")
            for i, (v, a) in enumerate(zip(value, args, strict=True)):
                _check_type(join(path, i), v, a, names)
        return
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{name}: expected a dict, got {type(value).__name__} {value!r}")
        args = typing.get_args(hint)
        if len(args) == 2:
            for key, item in value.items():
                _check_type(join(path, str(key)), item, args[1], names)
        return
    if dataclasses.is_dataclass(hint) and not isinstance(value, hint):
        raise ConfigError(f"{name}: expected a {hint.__name__}, got {type(value).__name__}")
    if origin is typing.Literal:
        check_choice(name, value, typing.get_args(hint))



def validate_fields(cls: type, values: dict[str, Any], path: str) -> None:
    """Check values against the declared annotations and markers of the same-named fields of the dataclass ``cls``
    (for code that receives a config's values one by one, e.g. from a plain dict, instead of the config).

    Raises:
        KeyError: when ``cls`` has no field of a given name.
    """
    hints = typing.get_type_hints(cls, include_extras=True)
    for name, value in values.items():
        if name not in hints:
            raise KeyError(f"{cls.__name__} has no field {name!r}")
        _check_value(join(path, name), value, hints[name])


def validate_params(func: Callable[..., Any], params: dict[str, Any], path: str,
                    names: Callable[[str], str] = flag) -> None:
    """Check keyword arguments for ``func``: each names a keyword parameter of it, every parameter without a
    default is given, and each value matches the parameter's annotation and its declared markers
    (``sigma: Annotated[float, Range(0.0, None, low_open=True)]``).

    Args:
        func: The function the parameters are passed to (its first parameter is not a keyword argument).
        params: Parameter name -> value.
        path: The dotted path of ``params`` on the command line.
        names: How messages name a dotted field path (default: its flag).
    """
    signature = inspect.signature(func)
    keywords = {
        name: p for name, p in list(signature.parameters.items())[1:]
        if p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    }
    unknown = sorted(set(params) - set(keywords))
    if unknown:
        raise ConfigError(f"{names(path)}: {unknown} are not parameters of {func.__name__}; it takes {list(keywords)}")
    missing = [n for n, p in keywords.items() if p.default is inspect.Parameter.empty and n not in params]
    if missing:
        raise ConfigError(f"{names(path)}: {func.__name__} needs the parameters {missing}")
    hints = typing.get_type_hints(func, include_extras=True)
    for name, value in params.items():
        if name in hints:
            _check_value(join(path, name), value, hints[name], names)
