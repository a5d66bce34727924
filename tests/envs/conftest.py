"""Fixtures of the task-side tests."""

from __future__ import annotations

import pytest

from legged_manip import robot


@pytest.fixture
def sim_urdf() -> str:
    """The robot description the task configs use by default."""
    return str(robot.URDF_PATH)
