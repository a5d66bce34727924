"""The Go1 + WidowX 250s whole-body task: the paper's settings and the authors' released settings.

``widow_go1`` follows the paper's supplementary material where it gives a value; ``widow_go1_release`` starts
from it and changes exactly the fields where the authors' public code differs (see the project's decisions table).
"""

from __future__ import annotations

import dataclasses

from legged_manip import robot
from legged_manip.envs.config import ControlCfg, EnvCfg, TerminationCfg
from legged_manip.sim.config import SimCfg

PAPER_LEG_DELTA = 0.45
"""Leg action delta range [rad] on every leg joint (paper supplementary section 3)."""
PAPER_ARM_DELTA: tuple[float, ...] = (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
"""Arm action delta ranges [rad], waist to wrist_rotate (paper supplementary section 3)."""
RELEASE_LEG_DELTA_PER_LEG: tuple[float, float, float] = (0.4, 0.45, 0.45)
"""Leg action scales [rad] of the reference code: hip, thigh, calf, the same on every leg."""
RELEASE_ARM_DELTA: tuple[float, ...] = (2.1, 0.6, 0.6, 0.0, 0.0, 0.0)
"""Arm action scales [rad] of the reference code: the three wrist joints are locked at their default."""


def widow_go1_env_cfg(num_envs: int = 8, device: str = "cpu") -> EnvCfg:
    """The paper's task: 0.45 leg deltas, all six arm joints driven, 0.28 m base height, 20 s episodes.

    Args:
        num_envs: Number of parallel envs.
        device: ``"cpu"`` or a CUDA device.
    """
    return EnvCfg(
        sim=SimCfg(num_envs=num_envs, device=device),
        control=ControlCfg(
            leg_delta_range=(PAPER_LEG_DELTA,) * robot.NUM_LEG_JOINTS,
            arm_delta_range=PAPER_ARM_DELTA,
        ),
        termination=TerminationCfg(base_height=0.28, episode_length_s=20.0),
    )


def widow_go1_release_env_cfg(num_envs: int = 8, device: str = "cpu") -> EnvCfg:
    """The authors' released settings: the paper's task with the reference code's action scales and limits.

    Args:
        num_envs: Number of parallel envs.
        device: ``"cpu"`` or a CUDA device.
    """
    cfg = widow_go1_env_cfg(num_envs=num_envs, device=device)
    control = dataclasses.replace(
        cfg.control,
        # The code scales hips by 0.4 and thighs and calves by 0.45, on every leg
        leg_delta_range=RELEASE_LEG_DELTA_PER_LEG * len(robot.LEGS),
        # The code drives only waist, shoulder and elbow (scales 2.1, 0.6, 0.6); the wrist is held at 0
        arm_delta_range=RELEASE_ARM_DELTA,
    )
    termination = dataclasses.replace(
        cfg.termination,
        # The code terminates below 0.325 m instead of the paper's 0.28 m
        base_height=0.325,
        # The code's episodes are 500 steps (10 s) instead of the paper's 1000 (20 s)
        episode_length_s=10.0,
    )
    return dataclasses.replace(cfg, control=control, termination=termination)
