"""References to module-level functions as ``"package.module:function"`` strings (serialisable, as rsl-rl names
its classes), and their resolution. Used by the reward-term configs; imports nothing of the project."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

TermFunc = str | Callable[..., Any]
"""A function given by its ``"package.module:function"`` reference or as the function itself."""


class FuncRefError(ValueError):
    """A reference that names no function (the config layer reports it as a ``ConfigError``)."""


def func_ref(func: Callable[..., Any]) -> str:
    """The ``"package.module:function"`` reference of a module-level function."""
    return f"{func.__module__}:{func.__qualname__}"


def resolve_func(func: TermFunc) -> Callable[..., Any]:
    """The function a :data:`TermFunc` names (a callable is returned as it is); raises :class:`FuncRefError` if
    it names none."""
    if callable(func):
        return func
    module_name, sep, name = str(func).partition(":")
    if not sep or not module_name or not name:
        raise FuncRefError(f"{func!r} is not a 'package.module:function' reference")
    try:
        target: Any = importlib.import_module(module_name)
    except ImportError as err:
        raise FuncRefError(f"{func!r}: cannot import {module_name!r} ({err})") from None
    for part in name.split("."):
        target = getattr(target, part, None)
    if not callable(target):
        raise FuncRefError(f"{func!r}: {module_name} has no function {name!r}")
    return target
