"""The Go1 + WidowX 250s whole-body task: the paper's settings and the authors' released settings.

``widow_go1`` follows the paper's supplementary material where it gives a value; ``widow_go1_release`` starts
from it and changes exactly the fields where the authors' public code differs (see the project's decisions table).
"""

from __future__ import annotations

import dataclasses
import math

from legged_manip.envs import rewards as rw
from legged_manip.envs.config import ControlCfg, EnvCfg, RewardsCfg, RewardTermCfg, TerminationCfg
from legged_manip.funcref import func_ref
from legged_manip.robot import get_robot
from legged_manip.sim.config import SimCfg
from rsl_rl_ext.config import PAPER_MIN_STD, ActorCfg, AlgorithmCfg, RunnerCfg
from rsl_rl_ext.schedules import beta_ramp, paper_roa_lambda, release_roa_lambda

ROBOT = get_robot("widow_go1")
"""The robot of both tasks (:func:`legged_manip.robot.widow_go1`)."""

PAPER_LEG_DELTA = 0.45
"""Leg action scale [rad per unit action] of every leg joint (paper supplementary section 3)."""
PAPER_ARM_DELTA: tuple[float, ...] = (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
"""Arm action scales [rad per unit action]: waist, shoulder, elbow, forearm_roll, wrist_angle, wrist_rotate (paper
supplementary section 3)."""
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


def reward_terms() -> dict[str, RewardTermCfg]:
    """The reward terms of both tasks: both streams with the reference code's weights (the paper's reward table is
    unavailable).

    The manipulation terms come first; the order is the order of evaluation and of the logged terms.
    """
    return {
        # exp(-sum_k w_k |ee_k - goal_k|) in spherical coordinates (reference code: 0.55); the weights of the
        # (l [1/m], p [1/rad], y [1/rad]) errors: reference code 1 / (0.7 - 0.2), 1 / (3 pi/5), 1 / (6 pi/5)
        "tracking_ee_sphere": RewardTermCfg(
            func=func_ref(rw.tracking_ee_sphere), weight=0.55, stream="manip",
            params={"weights": (2.0, 1.0 / (3.0 * math.pi / 5.0), 1.0 / (6.0 * math.pi / 5.0))},
        ),
        # sum over the 6 arm joints of |tau q_dot| [W] (reference code: -0.004)
        "arm_energy_abs_sum": RewardTermCfg(func=func_ref(rw.arm_energy_abs_sum), weight=-0.004, stream="manip"),
        # exp(-|x_ee - x_goal| / sigma), the Cartesian distance [m] on a kernel of a few centimetres (ours; off)
        "tracking_ee_cartesian_exp": RewardTermCfg(func=func_ref(rw.tracking_ee_cartesian_exp), weight=0.0,
                                                   stream="manip", params={"sigma": 0.05}),
        # 1 while an arm link touches the trunk or a leg, the pick-up trials' self-collision (ours; off)
        "arm_self_contact": RewardTermCfg(func=func_ref(rw.arm_self_contact), weight=0.0, stream="manip"),
        # |v_x^cmd| - |v_x^cmd - v_x| (reference code: 0.5); under a zero v_x command the drift cost -|v_x| times
        # zero_command_scale (reference: 1)
        "tracking_lin_vel_x_l1": RewardTermCfg(func=func_ref(rw.tracking_lin_vel_x_l1), weight=0.5, stream="loco",
                                               params={"zero_command_scale": 1.0}),
        # exp(-|w^cmd - w_z| / sigma) (reference code: 0.15, ``tracking_sigma`` 1 [rad/s])
        "tracking_ang_vel_yaw_exp": RewardTermCfg(
            func=func_ref(rw.tracking_ang_vel_yaw_exp), weight=0.15, stream="loco", params={"sigma": 1.0},
        ),
        # |w^cmd| - |w^cmd - w_z|, a linear yaw tracking term beside the kernel (ours; off)
        "tracking_ang_vel_yaw_l1": RewardTermCfg(func=func_ref(rw.tracking_ang_vel_yaw_l1), weight=0.0,
                                                 stream="loco"),
        # 1 per step (reference code: 0.2)
        "survive": RewardTermCfg(func=func_ref(rw.survive), weight=0.2, stream="loco"),
        # sum over the 12 leg joints of (tau q_dot)^2 [W^2] (reference code: -6e-5)
        "energy_square": RewardTermCfg(func=func_ref(rw.energy_square), weight=-6e-5, stream="loco"),
        # sum of the squared applied actions of the 4 hip joints (reference code: -0.01)
        "hip_action_l2": RewardTermCfg(func=func_ref(rw.hip_action_l2), weight=-0.01, stream="loco"),
        # sum over the 4 feet of the squared foot-frame force-sensor z [N^2]: the net force on the foot, as the
        # reference's default-option sensors read it (reference code: -1e-4)
        "foot_contacts_z": RewardTermCfg(func=func_ref(rw.foot_contacts_z), weight=-1e-4, stream="loco"),
        # the same on the support force instead of the sensor (ours, for comparison: off)
        "foot_support_z": RewardTermCfg(func=func_ref(rw.foot_support_z), weight=0.0, stream="loco"),
        # sum over the feet that touched down of (air time - 0.25 s: half a 2 Hz trot cycle; legged_gym's ANYmal
        # uses 0.5 s) while a command is active (legged_gym's feet_air_time; ours, for the walking comparison: off)
        "feet_air_time": RewardTermCfg(func=func_ref(rw.feet_air_time), weight=0.0, stream="loco",
                                       params={"target": 0.25}),
        # sum over the feet in the air of min(clearance, target) / target under an active command: a high swing
        # (ours; off; target 0.08 m, just above the rough ground's highest bumps, +0.075 m over its mean)
        "feet_clearance": RewardTermCfg(func=func_ref(rw.feet_clearance), weight=0.0, stream="loco",
                                        params={"target": 0.08}),
        # 1 while all four feet are down under an active command: standing where asked to move (ours; off)
        "stance_under_command": RewardTermCfg(func=func_ref(rw.stance_under_command), weight=0.0, stream="loco"),
        # |v_xy| under a zero command: drifting or walking off while asked to stand (ours; off)
        "standing_drift": RewardTermCfg(func=func_ref(rw.standing_drift), weight=0.0, stream="loco"),
        # min(distance from where the goal frame froze, cap) under a zero command, goals held in the world: walking
        # off while asked to stand, charged by the displacement rather than the speed (ours; off; cap 0.5 m)
        "standing_travel": RewardTermCfg(func=func_ref(rw.standing_travel), weight=0.0, stream="loco",
                                         params={"cap": 0.5}),
        # sum over the 12 leg joints of the squared change of the policy's action (legged_gym's action_rate; off)
        "leg_action_rate": RewardTermCfg(func=func_ref(rw.leg_action_rate), weight=0.0, stream="loco"),
        # how many trunk and leg bodies (not the feet) press on the ground: legged_gym's collision term (ours; off)
        "body_ground_contact": RewardTermCfg(func=func_ref(rw.body_ground_contact), weight=0.0, stream="loco"),
    }


def widow_go1_env_cfg(num_envs: int = 8, device: str = "cpu") -> EnvCfg:
    """The paper's task: the robot's action scales (0.45 on every leg joint, all six arm joints driven) and the
    reference weights of the reward terms (:func:`reward_terms`) on the config defaults (20 s episodes, the
    supplementary's values), with one task-level choice: the height termination keeps the authors' margin below the
    stand (:data:`BASE_HEIGHT_TERMINATION`).

    Args:
        num_envs: Number of parallel envs.
        device: ``"cpu"`` or a CUDA device.
    """
    return EnvCfg(
        sim=SimCfg(num_envs=num_envs, device=device, robot=ROBOT.name),  # the PD gains: the robot's
        control=ControlCfg(leg_delta_range=(PAPER_LEG_DELTA,) * ROBOT.num_leg_joints, arm_delta_range=PAPER_ARM_DELTA),
        rewards=RewardsCfg(terms=reward_terms()),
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


HEAD_SIZES: tuple[int, int] = (ROBOT.num_leg_joints, ROBOT.num_arm_joints)
"""Actions of the policy's leg and arm heads (``rsl_rl_ext.layout.HEADS``): 12 and 6 (supplementary section 4)."""
REFERENCE_LEG_INIT_STD: dict[str, float] = {"hip": 0.8, "thigh": 1.0, "calf": 1.0}
"""Initial action std of each leg joint kind (reference code ``init_std``); every arm joint starts at 1."""
RELEASE_LEG_MIN_STD: dict[str, float] = {"hip": 0.15, "thigh": 0.25, "calf": 0.25}
"""Minimum std of each leg joint kind (reference code ``min_policy_std``)."""
RELEASE_ARM_MIN_STD: tuple[float, ...] = (0.2, 0.2, 0.2, 0.05, 0.05, 0.05)
"""Minimum std of the arm joints (reference code): waist, shoulder, elbow, then the three wrist joints."""


def per_leg_joint(values: dict[str, float]) -> tuple[float, ...]:
    """One value per leg joint in policy order, from a value per joint kind (hip, thigh, calf)."""
    return tuple(values[kind] for _ in ROBOT.legs for kind in ROBOT.leg_joint_kinds)


REFERENCE_INIT_STD: tuple[float, ...] = per_leg_joint(REFERENCE_LEG_INIT_STD) + (1.0,) * ROBOT.num_arm_joints
"""Initial action std in policy order: [0.8, 1, 1] per leg, 1 per arm joint (reference code)."""
RELEASE_MIN_STD: tuple[float, ...] = per_leg_joint(RELEASE_LEG_MIN_STD) + RELEASE_ARM_MIN_STD
"""Per-joint minimum std of the reference code, in policy order."""


def paper_agent_cfg() -> RunnerCfg:
    """The paper's agent (task ``widow_go1``): lambda = min(max((itr - 5000) / 5000, 0), 1), minimum std 0.2 on every
    action, 10000 iterations (supplementary sections 2, 4 and Table 1); beta and the initial std as the reference
    code; the heads sized by the robot."""
    return RunnerCfg(
        max_iterations=10_000,
        experiment_name="widow_go1",
        algorithm=AlgorithmCfg(roa_lambda_schedule=paper_roa_lambda(), beta_schedule=beta_ramp()),
        actor=ActorCfg(head_sizes=HEAD_SIZES, init_std=REFERENCE_INIT_STD, min_std=PAPER_MIN_STD),
    )


def release_agent_cfg() -> RunnerCfg:
    """The reference code's agent (task ``widow_go1_release``): lambda 0 until 3000 then to 0.1 at 10000, the
    per-joint minimum std. The reference trained 40000 iterations (``--agent.max-iterations 40000``); the presets set
    the length of a run."""
    return RunnerCfg(
        experiment_name="widow_go1_release",
        algorithm=AlgorithmCfg(roa_lambda_schedule=release_roa_lambda(), beta_schedule=beta_ramp()),
        actor=ActorCfg(head_sizes=HEAD_SIZES, init_std=REFERENCE_INIT_STD, min_std=RELEASE_MIN_STD),
    )
