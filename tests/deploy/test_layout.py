"""The deploy package and the env share one s_t layout, and the deploy defaults equal the task's."""

from __future__ import annotations

import numpy as np

from legged_manip import obs_layout
from legged_manip.deploy import layout
from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime, PolicySpec, RobotObservation
from legged_manip.envs import observations
from legged_manip.envs.config import ControlCfg, EnvCfg
from legged_manip.robot import DEFAULT_ROBOT, get_robot
from legged_manip.sim.config import PDCfg

ROBOT = get_robot(DEFAULT_ROBOT)
LAYOUTS = layout.deploy_layouts(ROBOT)
ENV_LAYOUTS = observations.obs_layouts(ROBOT)


def test_policy_layout_and_scales_equal_the_env() -> None:
    """Block names, widths and order, the observation scales and the waist index are the env's: one definition."""
    assert layout.policy_blocks is obs_layout.policy_blocks and layout.BlockLayout is observations.BlockLayout
    assert ENV_LAYOUTS.policy.blocks == LAYOUTS.policy.blocks == obs_layout.policy_blocks(ROBOT)
    assert LAYOUTS.policy.dim == ENV_LAYOUTS.policy.dim == 75
    assert layout.JOINT_VEL_SCALE == observations.JOINT_VEL_SCALE
    assert layout.ANG_VEL_SCALE == observations.ANG_VEL_SCALE
    assert ROBOT.wrapped_index == ENV_LAYOUTS.wrapped_index == ROBOT.all_joints.index("widow_waist")


def test_robot_observation_covers_every_block_but_the_policy_side_ones() -> None:
    """The robot sends every s_t block except the last action (kept by the runtime) and the always-zero delta."""
    policy_side = {"last_actions", "ee_goal_orn_delta"}
    assert set(LAYOUTS.robot_obs.names) == set(LAYOUTS.policy.names) - policy_side
    for name in LAYOUTS.robot_obs.names:
        assert LAYOUTS.robot_obs.width(name) == ENV_LAYOUTS.policy.width(name)
    assert (LAYOUTS.robot_obs.dim, LAYOUTS.action.dim) == (54, 18)


def test_deploy_defaults_equal_the_task_defaults() -> None:
    """Action clip and finger opening default to the task's values."""
    assert DeployCfg().action_clip == ControlCfg().action_clip == EnvCfg().control.action_clip
    assert DeployCfg().finger_opening_for(ROBOT) == PDCfg.for_robot(ROBOT).finger_opening == ROBOT.finger_open


def test_policy_state_equals_the_env_assembly() -> None:
    """The runtime's s_t equals ``compute_policy_obs`` on the same raw readings (random values, waist wrap)."""
    import torch

    from tests.deploy.test_runtime import RecordingBackend, metadata

    rng = np.random.default_rng(1)
    runtime = PolicyRuntime(RecordingBackend([]), PolicySpec.from_metadata(metadata()))
    obs = RobotObservation.from_array(rng.normal(0.0, 2.0, LAYOUTS.robot_obs.dim).astype(np.float32), ROBOT)
    obs.foot_contacts = (obs.foot_contacts > 0).astype(np.float32)
    runtime.last_action[:] = rng.normal(0.0, 1.0, 18)
    t = lambda a: torch.from_numpy(np.asarray(a, np.float32))[None]  # noqa: E731
    expected = observations.compute_policy_obs(
        ENV_LAYOUTS, roll=t(obs.base_roll_pitch[:1])[0], pitch=t(obs.base_roll_pitch[1:])[0],
        base_ang_vel_b=t(obs.base_ang_vel), joint_pos=t(obs.joint_pos),
        default_joint_pos=torch.from_numpy(runtime.default_joint_pos),
        joint_vel=t(obs.joint_vel), last_actions=t(runtime.last_action), foot_contacts=t(obs.foot_contacts),
        vel_commands=t(obs.vel_commands), ee_goal_sphere=t(obs.ee_goal_sphere))
    np.testing.assert_allclose(runtime.policy_state(obs), expected[0].numpy(), atol=1e-6, rtol=0)

