"""The config check of the evaluation settings: declared field bounds walked once, messages naming what a user types.

The configs of this package declare their bounds on the fields (``tolerance: Annotated[float, Range(...)]``, the
markers of :mod:`legged_manip.validation`) and call :func:`check_config` in ``__post_init__``. It runs the project's
walker (:func:`legged_manip.validation.validate`), whose messages name training-style flags (``--gripper.tolerance``);
these configs are no tyro configs, so the messages are renamed to what a user types instead: the dotted field path
(``pickup.gripper.tolerance``) or, for a field that a command line sets through a flag of its own, that flag
(``--tolerance``).

A config that is also a part of a larger one (``GripperCfg`` inside ``PickupCfg``) checks itself when built alone;
built inside :func:`deferred_checks`, it leaves the check to the root config built there, so that the tree is walked
once and every message names the root's flags.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import re
from collections.abc import Iterator, Mapping
from typing import Any

from legged_manip.validation import ConfigError, flag, join, validate

_DEFERRED: contextvars.ContextVar[bool] = contextvars.ContextVar("evaluate_deferred_checks", default=False)
"""Whether part configs skip their own check (inside :func:`deferred_checks`)."""

_NAME = re.compile(r"(--[^\[\]:]*)((?:\[\d+\])*)")
"""The name at the start of a walker message: a flag, then index suffixes (``--pickup.home-sphere[2]``)."""


@contextlib.contextmanager
def deferred_checks() -> Iterator[None]:
    """Part configs built inside skip their own check; the root config built inside (which always checks) walks
    the whole tree once, naming its flags."""
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)


def display_names(cfg: Any, path: str, flags: Mapping[str, str] | None = None) -> dict[str, str]:
    """Walker name -> shown name of every field below ``cfg``: the flag of a field path relative to ``cfg`` in
    ``flags`` (``{"gripper.tolerance": "--tolerance"}``), else the dotted path under ``path``."""
    flags = flags or {}
    names: dict[str, str] = {flag(path): path} if path else {}

    def visit(obj: Any, rel: str) -> None:
        for field in dataclasses.fields(obj):
            sub = join(rel, field.name)
            names[flag(join(path, sub))] = flags.get(sub, join(path, sub))
            value = getattr(obj, field.name)
            if dataclasses.is_dataclass(value) and not isinstance(value, type):
                visit(value, sub)

    visit(cfg, "")
    return names


def rename(message: str, names: Mapping[str, str]) -> str:
    """``message`` with its leading walker name (and index suffix) replaced by its entry in ``names``."""
    match = _NAME.match(message)
    if match is None or match[1] not in names or message[match.end():match.end() + 1] != ":":
        return message
    return names[match[1]] + match[2] + message[match.end():]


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
    try:
        validate(cfg, path)
    except ConfigError as err:
        raise ConfigError(rename(str(err), display_names(cfg, path, flags))) from None
