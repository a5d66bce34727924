"""Goal points of the pick-up evaluation: the paper's Table 3, or a user's file.

A point is spherical (l, p, y) in the task's EE command frame (origin (base_x, base_y, 0.53 m), base-yaw axes):
radius [m], pitch (elevation, positive up) [rad] and yaw (positive to the left) [rad], as ``math_utils``.

A points file is CSV with a header naming the columns ``l``, ``p``, ``y`` and, optionally, ``difficulty`` (a row
label in the table, e.g. ``easy``) and ``name``; blank lines and lines starting with ``#`` are skipped::

    name,difficulty,l,p,y
    shelf,hard,0.60,-0.20,0.00
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from confcheck import ConfigError


@dataclass(frozen=True)
class GoalPoint:
    """One goal of the pick-up table."""

    name: str
    difficulty: str
    """Row group of the table (``easy``, ``hard`` or a user's label)."""
    l: float  # noqa: E741 (the paper's name of the radius)
    """Radius [m]."""
    p: float
    """Pitch (elevation, positive up) [rad]."""
    y: float
    """Yaw (azimuth, positive to the left) [rad]."""

    @property
    def sphere(self) -> tuple[float, float, float]:
        """(l, p, y)."""
        return (self.l, self.p, self.y)


TABLE3_POINTS: tuple[GoalPoint, ...] = (
    GoalPoint("easy_1", "easy", 0.62, -1.27, -1.11),
    GoalPoint("easy_2", "easy", 0.57, -1.16, 0.55),
    GoalPoint("easy_3", "easy", 0.58, -1.14, 1.78),
    GoalPoint("hard_1", "hard", 0.72, -0.51, 0.34),
    GoalPoint("hard_2", "hard", 0.55, -0.75, -0.43),
    GoalPoint("hard_3", "hard", 0.56, -0.73, 0.5),
    GoalPoint("hard_4", "hard", 0.45, -0.74, 1.80),
    GoalPoint("hard_5", "hard", 0.45, -0.76, -1.8),
)
"""The 3 easy and 5 hard ground points p^end of the supplementary's Table 3, (l, p, y) as printed there."""

FIELD_RANGES: dict[str, tuple[float, float, str]] = {
    "l": (0.05, 1.5, "m"),
    "p": (-math.pi / 2.0, math.pi / 2.0, "rad"),
    "y": (-math.pi, math.pi, "rad"),
}
"""Allowed range and unit of each numeric column of a points file."""
REQUIRED_COLUMNS = ("l", "p", "y")
"""Columns a points file must have."""


def read_points(path: Path | str) -> tuple[GoalPoint, ...]:
    """The goal points of a CSV file (see the module docstring).

    Raises:
        ConfigError: naming the file, the line and the field, with the allowed range, for any bad row.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"--points: {path} does not exist")
    lines = [ln for ln in path.read_text().splitlines()]
    numbered = [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    if not numbered:
        raise ConfigError(f"--points: {path} holds no header and no points")
    header_line, header = numbered[0]
    columns = [c.strip() for c in next(csv.reader([header]))]
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise ConfigError(f"--points: {path} line {header_line}: the header {columns} lacks the column(s) {missing} "
                          f"(required: {list(REQUIRED_COLUMNS)}; optional: name, difficulty)")
    points: list[GoalPoint] = []
    for line_no, text in numbered[1:]:
        cells = [c.strip() for c in next(csv.reader([text]))]
        if len(cells) != len(columns):
            raise ConfigError(f"--points: {path} line {line_no}: {len(cells)} fields, the header has {len(columns)}")
        row = dict(zip(columns, cells, strict=True))
        values: dict[str, float] = {}
        for name, (low, high, unit) in FIELD_RANGES.items():
            try:
                value = float(row[name])
            except ValueError:
                raise ConfigError(f"--points: {path} line {line_no}: field '{name}' = {row[name]!r} is not a number "
                                  f"(allowed range [{low:.4g}, {high:.4g}] {unit})") from None
            if not (math.isfinite(value) and low <= value <= high):
                raise ConfigError(f"--points: {path} line {line_no}: field '{name}' = {value!r} is outside the "
                                  f"allowed range [{low:.4g}, {high:.4g}] {unit}")
            values[name] = value
        difficulty = row.get("difficulty", "") or "points"
        name = row.get("name", "") or f"point_{len(points) + 1}"
        points.append(GoalPoint(name, difficulty, values["l"], values["p"], values["y"]))
    if not points:
        raise ConfigError(f"--points: {path} has a header but no points")
    return tuple(points)
