"""Linear schedules of the update counter: the advantage-mixing beta and the ROA coefficient lambda."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Annotated, Any

from confcheck import ConfigError, Range, validate

_STEP = Range(0, None, integer=True)
"""An update count >= 0."""


@dataclass(kw_only=True, frozen=True)
class LinearSchedule:
    """``value(step) = start + clip((step - begin_step) / duration, 0, 1) * (end - start)``.

    This is the reference code's ``[v0, v1, begin, duration]`` curriculum. ``duration = 0`` gives a step from ``start``
    to ``end`` at ``begin_step``.

    A schedule is validated where it is used: by the config that holds it, or by :meth:`coerce`.
    """

    start: Annotated[float, Range()] = 0.0
    """Value up to ``begin_step``."""
    end: Annotated[float, Range()] = 1.0
    """Value from ``begin_step + duration`` on."""
    begin_step: Annotated[int, _STEP] = 0
    """Update count at which the ramp starts."""
    duration: Annotated[int, _STEP] = 1
    """Number of updates the ramp takes (0: an immediate step)."""

    def __call__(self, step: int) -> float:
        """The value at update count ``step``."""
        if self.duration == 0:
            progress = 1.0 if step >= self.begin_step else 0.0
        else:
            progress = min(max((step - self.begin_step) / self.duration, 0.0), 1.0)
        return float(self.start + progress * (self.end - self.start))

    def to_dict(self) -> dict[str, Any]:
        """A plain dict (for the rsl_rl runner dict, YAML and W&B)."""
        return dataclasses.asdict(self)

    @classmethod
    def coerce(cls, value: LinearSchedule | dict[str, Any], name: str = "schedule") -> LinearSchedule:
        """Accept a schedule or the dict :meth:`to_dict` produced, validated (messages name ``name``'s fields)."""
        if isinstance(value, dict):
            unknown = set(value) - {f.name for f in dataclasses.fields(cls)}
            if unknown:
                raise ConfigError(f"{name}: unknown keys {sorted(unknown)}; expected start, end, begin_step, duration")
            value = cls(**value)
        if not isinstance(value, cls):
            raise ConfigError(f"{name}: expected a LinearSchedule or a dict, got {type(value).__name__} {value!r}")
        validate(value, name)
        return value


def beta_ramp() -> LinearSchedule:
    """Advantage-mixing beta: 0 to 1 over the first 3000 updates (reference code, ``mixing_schedule=[1, 0, 3000]``;
    the paper gives no schedule)."""
    return LinearSchedule(start=0.0, end=1.0, begin_step=0, duration=3000)


def paper_roa_lambda() -> LinearSchedule:
    """ROA lambda of the paper: ``min(max((itr - 5000) / 5000, 0), 1)`` (supplementary section 2)."""
    return LinearSchedule(start=0.0, end=1.0, begin_step=5000, duration=5000)


def release_roa_lambda() -> LinearSchedule:
    """ROA lambda of the reference code: 0 until update 3000, then linear to 0.1 at 10000
    (``priv_reg_coef_schedual=[0, 0.1, 3000, 7000]``)."""
    return LinearSchedule(start=0.0, end=0.1, begin_step=3000, duration=7000)
