"""A scripted open-loop trot: what the simulated robot can do without a policy.

It answers two questions a learning curve cannot: does the simulator let this robot walk at all (contacts,
friction, PD gains and action scales), and what does the task's reward pay for a gait against standing still
(``python -m legged_manip.diagnose <task> --actions trot``, ``docs/fidelity.md``)? The diagonal legs move together
(front-right with rear-left); each thigh swings as a sine and each calf flexes during the half period its foot
swings forward, lifting it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import torch

from confcheck import Range
from legged_manip.robot import RobotDescription


@dataclass(kw_only=True, frozen=True)
class TrotCfg:
    """An open-loop trot around the default leg pose."""

    frequency_hz: Annotated[float, Range(0.0, 10.0, low_open=True)] = 2.0
    """Stride frequency [Hz]."""
    thigh_amplitude: Annotated[float, Range(0.0, 1.0)] = 0.3
    """Thigh swing amplitude [rad] (forward walking swings the foot forward while it is lifted)."""
    calf_lift: Annotated[float, Range(0.0, 1.5)] = 0.6
    """Peak extra calf flexion in swing [rad]."""
    ramp_s: Annotated[float, Range(0.0, 60.0)] = 1.0
    """The amplitudes grow linearly from 0 over this time [s] (no jump at the start)."""


def trot_phases(robot: RobotDescription) -> torch.Tensor:
    """(num_legs,) phase of each leg [rad]: 0 for the legs whose nominal foot x and y have opposite signs
    (front-right and rear-left), pi for the other diagonal."""
    return torch.tensor([0.0 if x * y < 0.0 else math.pi for x, y in robot.nominal_feet_xy])


def trot_offsets(t: float, robot: RobotDescription, cfg: TrotCfg = TrotCfg()) -> torch.Tensor:
    """(num_leg_joints,) leg joint-target offsets [rad] from the default pose at time ``t`` [s], policy order.

    Hips stay at 0; thigh ``-A sin(2 pi f t + phase)``; calf ``-L max(0, cos(2 pi f t + phase))`` (flexed while
    the thigh swings forward); both scaled by ``min(1, t / ramp_s)``.
    """
    ramp = 1.0 if cfg.ramp_s == 0.0 else min(1.0, t / cfg.ramp_s)
    angle = 2.0 * math.pi * cfg.frequency_hz * t + trot_phases(robot)
    offsets = torch.zeros(robot.num_legs, len(robot.leg_joint_kinds))
    offsets[:, robot.leg_joint_kinds.index("thigh")] = -ramp * cfg.thigh_amplitude * torch.sin(angle)
    offsets[:, robot.leg_joint_kinds.index("calf")] = -ramp * cfg.calf_lift * torch.cos(angle).clamp(min=0.0)
    return offsets.reshape(-1)
