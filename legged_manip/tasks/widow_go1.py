"""The Go1 + WidowX 250s whole-body task: the paper's settings and the authors' released settings.

``widow_go1`` follows the paper's supplementary material where it gives a value; ``widow_go1_release`` starts
from it and changes exactly the fields where the authors' public code differs (see the project's decisions table).
"""

from __future__ import annotations

import dataclasses

from legged_manip.envs.config import EnvCfg, TerminationCfg
from legged_manip.robot import get_robot
from legged_manip.sim.config import PDCfg, SimCfg

ROBOT = get_robot("widow_go1")
"""The robot of both tasks (:func:`legged_manip.robot.widow_go1`)."""

RELEASE_LEG_DELTA_PER_LEG: tuple[float, float, float] = (0.4, 0.45, 0.45)
"""Leg action scales [rad] of the reference code: hip, thigh, calf, the same on every leg."""
RELEASE_ARM_DELTA: tuple[float, ...] = (2.1, 0.6, 0.6, 0.0, 0.0, 0.0)
"""Arm action scales [rad] of the reference code: the three wrist joints are locked at their default."""
SETTLED_STAND_HEIGHT = 0.297
"""Base height [m] of this model standing with zero actions on flat ground, settled (measured: 4 envs, no
randomization, 0.2978 m after 150 policy steps, 0.2972 m after 300)."""
REFERENCE_HEIGHT_MARGIN = 0.07
"""How far below the settled stand the authors' height termination sat [m]: their robots started on a terrain patch
about 0.094 m high, so the absolute 0.325 m threshold was about 0.07 m under a stand of about 0.30 m there."""
BASE_HEIGHT_TERMINATION = round(SETTLED_STAND_HEIGHT - REFERENCE_HEIGHT_MARGIN, 2)
"""Height termination of both tasks [m] above the ground under the robot: the authors' margin below this model's
settled stand (0.23 m). The paper's literal 0.28 m ends standing robots (``--env.termination.base-height 0.28``)."""


def widow_go1_env_cfg(num_envs: int = 8, device: str = "cpu") -> EnvCfg:
    """The paper's task: the config defaults (0.45 leg deltas, all six arm joints driven, 20 s episodes, the
    supplementary's values), with the one task-level choice: the height termination keeps the authors' margin
    below the stand (:data:`BASE_HEIGHT_TERMINATION`).

    Args:
        num_envs: Number of parallel envs.
        device: ``"cpu"`` or a CUDA device.
    """
    return EnvCfg(
        sim=SimCfg(num_envs=num_envs, device=device, robot=ROBOT.name, pd=PDCfg.for_robot(ROBOT)),
        termination=TerminationCfg(base_height=BASE_HEIGHT_TERMINATION),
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
        leg_delta_range=RELEASE_LEG_DELTA_PER_LEG * ROBOT.num_legs,
        # The code drives only waist, shoulder and elbow (scales 2.1, 0.6, 0.6); the wrist is held at 0
        arm_delta_range=RELEASE_ARM_DELTA,
    )
    termination = dataclasses.replace(
        cfg.termination,
        # The code's episodes are 500 steps (10 s) instead of the paper's 1000 (20 s); its absolute 0.325 m height
        # limit sat about 7 cm under its robots' stand, the margin the paper task's limit keeps, so base_height stays
        episode_length_s=10.0,
    )
    return dataclasses.replace(cfg, control=control, termination=termination)
