"""Config validation of the project: re-exports :mod:`rsl_rl_ext.validation` (one ``ConfigError`` class for the
task and the learner; ``rsl_rl_ext`` imports nothing from ``legged_manip``).

Configs declare bounds on their fields (``Annotated[float, Range(0.0, 1.0)]``) and a root config calls
:func:`validate` with its flag prefix; the ``check_*`` functions check a single value under a given name.
"""

from __future__ import annotations

from rsl_rl_ext.validation import (
    Check,
    Choice,
    ConfigError,
    Fields,
    Length,
    Pair,
    Range,
    check_number,
    flag,
    join,
    validate,
    validate_params,
)

__all__ = [
    "Check",
    "Choice",
    "ConfigError",
    "Fields",
    "Length",
    "Pair",
    "Range",
    "check_number",
    "flag",
    "join",
    "validate",
    "validate_params",
]
