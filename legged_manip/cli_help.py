"""The command-line help of the typed configs: plain text and the allowed values of each choice.

The config docstrings are written for the docs, in Sphinx's markup (``` ``x`` ```, ``:mod:`x```); a terminal shows
them as plain text. A ``str`` field marked ``Choice("a", "b")`` (confcheck's marker, which tyro does not know) shows
its values, ``{a,b}``, instead of ``STR``, and tyro refuses any other value on the command line with the list.

Use :func:`help_registry` as ``tyro.cli(..., registry=help_registry())``.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import threading
import typing
from collections.abc import Callable
from typing import Annotated, Any, Literal

from confcheck import Choice

__all__ = ["choice_type", "help_registry", "plain_help"]

_ROLE = re.compile(r":(?:mod|class|attr|func|meth|data|obj|exc|ref|doc|py:\w+):`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def plain_help(text: str | None) -> str | None:
    """``text`` with Sphinx's inline markup removed: ``` ``x`` ``` and ``:role:`x``` become ``x`` (``~a.b.C``:
    ``C``); None stays None."""
    if text is None:
        return None

    def role(match: re.Match[str]) -> str:
        target = match.group(1)
        return target.rsplit(".", 1)[-1] if match.group(0).count("`~") else target

    return _LITERAL.sub(r"\1", _ROLE.sub(role, text))


def choice_type(hint: Any) -> Any:
    """The command-line type of a field type ``hint``: ``Annotated[str, Choice(...)]`` (also ``str | None`` and
    ``tuple[str, ...]``) with ``str`` replaced by a ``Literal`` of the options, the markers kept; any other hint
    unchanged."""
    if typing.get_origin(hint) is not Annotated:
        return hint
    base, *markers = typing.get_args(hint)
    choices = [m for m in markers if isinstance(m, Choice)]
    if not choices or not all(isinstance(o, str) for o in choices[0].options):
        return hint
    literal = Literal[tuple(choices[0].options)]  # type: ignore[valid-type]
    if base is str:
        new: Any = literal
    elif base == (str | None) or base == typing.Optional[str]:  # noqa: UP045 - either spelling may appear
        new = literal | None
    elif typing.get_origin(base) is tuple and typing.get_args(base) == (str, Ellipsis):
        new = tuple[literal, ...]  # type: ignore[valid-type]
    else:
        return hint
    return Annotated[(new, *markers)]


_inside = threading.local()


def _class_help(cls: Any) -> str | None:
    """The docstring of a config dataclass as plain text; None for none or the one ``dataclass`` writes."""
    doc = inspect.getdoc(cls) if dataclasses.is_dataclass(cls) else None
    if not doc or doc.startswith(f"{cls.__name__}("):
        return None
    return plain_help(doc)


def _lazy_plain(helptext: str | Callable[[], str | None] | None, field_type: Any) -> Callable[[], str | None]:
    """A lazy help text: ``helptext`` (or the field type's class docstring) as plain text."""

    def text() -> str | None:
        value = helptext() if callable(helptext) else helptext
        if value is None:
            inner = typing.get_args(field_type)[0] if typing.get_origin(field_type) is Annotated else field_type
            return _class_help(inner)
        return plain_help(value)

    return text


def help_registry() -> Any:
    """A tyro ``ConstructorRegistry`` whose dataclass fields have plain help texts and whose ``Choice`` fields
    list their values (:func:`choice_type`)."""
    from tyro.constructors import ConstructorRegistry, StructConstructorSpec

    registry = ConstructorRegistry()

    @registry.struct_rule
    def plain_dataclass(info: Any) -> Any:
        if not dataclasses.is_dataclass(info.type) or getattr(_inside, "active", False):
            return None
        _inside.active = True
        try:
            spec = ConstructorRegistry.get_struct_spec(info)  # tyro's own dataclass rule
        finally:
            _inside.active = False
        if not isinstance(spec, StructConstructorSpec):
            return spec
        fields = tuple(dataclasses.replace(f, type=choice_type(f.type), helptext=_lazy_plain(f.helptext, f.type))
                       for f in spec.fields)
        return StructConstructorSpec(instantiate=spec.instantiate, fields=fields)

    return registry
