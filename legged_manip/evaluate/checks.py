"""The config check of the evaluation settings: declared field bounds walked once, messages naming what a user types.

The configs of this package declare their bounds on the fields (``tolerance: Annotated[float, Range(...)]``, the
markers of :mod:`confcheck`) and call :func:`check_config` in ``__post_init__``. It runs the project's
walker (:func:`confcheck.validate`), whose messages name training-style flags by default
(``--gripper.tolerance``); these configs are no tyro configs, so the walk is given :func:`field_names` and its
messages name what a user types instead: the dotted field path (``pickup.gripper.tolerance``) or, for a field that
a command line sets through a flag of its own, that flag (``--tolerance``).

A config that is also a part of a larger one (``GripperCfg`` inside ``PickupCfg``) checks itself when built alone;
built inside :func:`deferred_checks`, it leaves the check to the root config built there, so that the tree is walked
once and every message names the root's flags.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from confcheck import join, validate

_DEFERRED: contextvars.ContextVar[bool] = contextvars.ContextVar("evaluate_deferred_checks", default=False)
"""Whether part configs skip their own check (inside :func:`deferred_checks`)."""

@contextlib.contextmanager
def deferred_checks() -> Iterator[None]:
    """Part configs built inside skip their own check; the root config built inside (which always checks) walks
    the whole tree once, naming its flags."""
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)


def field_names(path: str, flags: Mapping[str, str] | None = None) -> Callable[[str], str]:
    """How messages name a dotted field path below ``path``: the flag of its path relative to ``path`` in ``flags``
    (``{"gripper.tolerance": "--tolerance"}``), else the dotted path itself; index suffixes are kept
    (``pickup.home_sphere[2]``)."""
    flags = dict(flags or {})
    prefix = f"{path}." if path else ""

    def name(field_path: str) -> str:
        base, bracket, rest = field_path.partition("[")
        rel = base[len(prefix):] if base.startswith(prefix) else None
        if rel is not None and rel in flags:
            return flags[rel] + bracket + rest
        return field_path

    return name


def field_paths(cfg: Any, path: str = "") -> list[str]:
    """The dotted path of every field below ``cfg`` (nested configs included), relative to ``path``."""
    out: list[str] = []
    for field in dataclasses.fields(cfg):
        sub = join(path, field.name)
        out.append(sub)
        value = getattr(cfg, field.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out.extend(field_paths(value, sub))
    return out


def check_config(cfg: Any, path: str, flags: Mapping[str, str] | None = None, *, part: bool = False) -> None:
    """Walk the declared bounds of ``cfg`` (and of the configs inside it) once.

    Args:
        cfg: A config dataclass instance.
        path: The dotted name of ``cfg`` in messages (``"pickup"``, ``"gripper"``).
        flags: Field path relative to ``cfg`` -> the command-line flag that sets it (``{"trials": "--trials"}``).
        part: ``cfg`` is also a part of a root config: skip the check inside :func:`deferred_checks`.

    Raises:
        ConfigError: naming the field (its flag or its dotted path) and what it allows.
    """
    if part and _DEFERRED.get():
        return
    validate(cfg, path, names=field_names(path, flags))
