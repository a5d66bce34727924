"""Fixtures of the task-side tests."""

from __future__ import annotations

import pytest

from legged_manip.robot import widow_go1

ROBOT = widow_go1()
"""The robot of the default task."""


@pytest.fixture
def sim_urdf() -> str:
    """The robot description the task configs use by default."""
    return str(ROBOT.urdf_path)
