"""Termination rules on fabricated states, including the EE-side-dependent roll and pitch rule."""

from __future__ import annotations

import math

import pytest
import torch

from legged_manip.envs.config import TerminationCfg
from legged_manip.envs.terminations import height_terminated, nonfinite_mask, tilt_terminated, time_out

# (roll, pitch, goal pitch, goal yaw, terminated)
TILT_CASES = [
    # roll > 0.2 (left side up): terminates when the goal is on the left (yaw >= 0)
    (0.3, 0.0, 0.0, 0.5, True),
    (0.3, 0.0, 0.0, 0.0, True),
    (0.3, 0.0, 0.0, -0.5, False),  # leaning towards a goal on the right helps
    # roll < -0.2 (right side up): terminates when the goal is on the right (yaw <= 0)
    (-0.3, 0.0, 0.0, -0.5, True),
    (-0.3, 0.0, 0.0, 0.0, True),
    (-0.3, 0.0, 0.0, 0.5, False),
    # pitch > 0.2 (nose down): terminates when the goal is above (pitch >= 0)
    (0.0, 0.3, 0.2, 0.1, True),
    (0.0, 0.3, 0.0, 0.1, True),
    (0.0, 0.3, -0.2, 0.1, False),  # leaning down towards a goal below helps
    # pitch < -0.2 (nose up): terminates when the goal is below (pitch <= 0)
    (0.0, -0.3, -0.2, 0.1, True),
    (0.0, -0.3, 0.0, 0.1, True),
    (0.0, -0.3, 0.2, 0.1, False),
    # within the limits: never
    (0.19, -0.19, 0.0, 0.0, False),
    (-0.2, 0.2, 0.0, 0.0, False),  # exactly at the limit is not beyond it
]


@pytest.mark.parametrize(("roll", "pitch", "goal_p", "goal_y", "terminated"), TILT_CASES)
def test_tilt_rule_each_case(roll: float, pitch: float, goal_p: float, goal_y: float, terminated: bool) -> None:
    """One env per case."""
    goal = torch.tensor([[0.5, goal_p, goal_y]])
    out = tilt_terminated(torch.tensor([roll]), torch.tensor([pitch]), goal, TerminationCfg())
    assert out.tolist() == [terminated]


def test_tilt_rule_batched_and_limits_from_cfg() -> None:
    """All cases in one batch give the same answers; the limits come from the config."""
    table = torch.tensor([c[:4] for c in TILT_CASES])
    goal = torch.stack((torch.full((len(TILT_CASES),), 0.5), table[:, 2], table[:, 3]), dim=-1)
    out = tilt_terminated(table[:, 0], table[:, 1], goal, TerminationCfg())
    assert out.tolist() == [c[4] for c in TILT_CASES]
    loose = TerminationCfg(roll_limit=0.5, pitch_limit=0.5)
    assert not tilt_terminated(table[:, 0], table[:, 1], goal, loose).any()


def test_height_rule() -> None:
    """Below 0.28 m above the terrain terminates; at or above does not."""
    heights = torch.tensor([0.27, 0.28, 0.30])
    assert height_terminated(heights, TerminationCfg()).tolist() == [True, False, False]
    assert height_terminated(heights, TerminationCfg(base_height=0.325)).tolist() == [True, True, True]


def test_time_out() -> None:
    """An episode lasts at most max_len steps."""
    assert time_out(torch.tensor([0, 999, 1000, 1001]), 1000).tolist() == [False, False, True, True]


def test_nonfinite_mask() -> None:
    """Any NaN or inf in any tensor flags its env."""
    a = torch.zeros(4, 3)
    b = torch.zeros(4)
    c = torch.zeros(4, 2, 2)
    a[1, 2] = math.nan
    b[2] = math.inf
    c[3, 1, 0] = -math.inf
    assert nonfinite_mask(a, b, c).tolist() == [False, True, True, True]
    assert nonfinite_mask(torch.zeros(2, 5)).tolist() == [False, False]
    with pytest.raises(ValueError):
        nonfinite_mask()
