"""One short simulation smoke test of the evaluation: body-pair contacts, a pick-up run, the tag mode (2 worlds)."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
import torch

from legged_manip.evaluate.baseline import IKBaseline, IKBaselineCfg
from legged_manip.evaluate.drive import evaluation_env_cfg
from legged_manip.evaluate.interactive import TagMode
from legged_manip.evaluate.pickup import PickupCfg, run_trials
from legged_manip.evaluate.points import GoalPoint
from legged_manip.evaluate.trials import GripperCfg
from legged_manip.robot import arm_and_body_indices
from legged_manip.tasks.registry import make_env
from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

FOLDED_BACK = (0.0, -1.88, 1.6, 0.0, 0.0, 0.0)
"""Arm leaning back to its shoulder limit with the elbow folded: the upper arm lies on the trunk."""


@pytest.fixture(scope="module")
def env() -> Any:
    cfg = evaluation_env_cfg(widow_go1_env_cfg(), num_envs=2, device="cpu", seed=0, randomize_dynamics=False,
                             episode_length_s=5.0)
    return make_env(cfg)


def test_the_env_and_the_sim_share_one_robot_description(env: Any) -> None:
    assert env.robot is env.sim.robot and env.robot.name == "widow_go1"


def test_bodies_touching_sees_the_arm_on_the_trunk(env: Any) -> None:
    sim, robot = env.sim, env.robot
    n = env.num_envs
    arm, body = arm_and_body_indices(sim.body_names, robot)
    assert [sim.body_names[i] for i in arm][:2] == ["shoulder_link", "upper_arm_link"]
    assert "trunk" in [sim.body_names[i] for i in body] and len(body) == 1 + 3 * len(robot.legs)
    # World 0 stands with the default arm; world 1 starts with the arm folded back onto the trunk.
    q = env.default_joint_pos.repeat(n, 1)
    q[1, robot.arm_slice] = torch.tensor(FOLDED_BACK)
    pose = torch.tensor([[0.0, 0.0, 0.33, 0.0, 0.0, 0.0, 1.0]]).repeat(n, 1)
    sim.reset_worlds(torch.ones(n, dtype=torch.bool), pose, torch.zeros(n, 6), q, torch.zeros(n, robot.num_joints))
    sim.q_target.copy_(q[:, : robot.num_actuated])
    for _ in range(3):
        sim.step()
    assert sim.bodies_touching(arm, body).tolist() == [False, True]
    assert sim.bodies_touching(arm, [sim.body_names.index("trunk")]).tolist() == [False, True]
    assert sim.bodies_touching(arm, []).tolist() == [False, False]
    env.reset()


def test_pickup_trials_with_the_ik_baseline(env: Any) -> None:
    # 1 point x 2 trials: 0.1 s settle (5 steps), 0.2 s limit (10 steps); nobody can close the gripper in time.
    cfg = PickupCfg(trials=2, settle_s=0.1, ramp_s=0.1, gripper=GripperCfg(time_limit_s=0.2))
    point = GoalPoint("front", "easy", 0.55, -0.3, 0.0)
    baseline = IKBaseline(env, IKBaselineCfg())
    tracker, targets = run_trials(env, lambda obs, goal: baseline.act(goal), [point], cfg, log=lambda s: None)
    assert tracker.steps == 10
    assert [r["end"] for r in tracker.records()] == ["time_limit", "time_limit"]
    # The world target is the point in the goal frame of the base pose when the trials began: at the height
    # 0.53 + 0.55 sin(-0.3) = 0.3675 m whatever the pose, 0.55 cos(0.3) = 0.525 m ahead of the base then (the base
    # has moved by centimetres since: the reset velocity and the landing)
    assert targets[:, 2].tolist() == pytest.approx([0.3675, 0.3675], abs=1e-4)
    ahead = (targets[:, :2] - env.sim.root_pos[:, :2]).norm(dim=-1)
    assert ahead.tolist() == pytest.approx([0.525, 0.525], abs=0.05)
    assert torch.isfinite(baseline.residual).all()


def test_tag_mode_commands_the_detected_goal(env: Any) -> None:
    mode = TagMode(env)
    actions = torch.zeros(env.num_envs, env.robot.num_actuated)
    with torch.inference_mode():  # as in play (the env's lazily made buffers are inference tensors by now)
        for step in range(3):
            mode.before_step(step)
            env.step(actions)
            mode.after_step(step, None)
    goal = mode.tracker.goal
    assert goal is not None and mode.tracker.detections == 1  # one detection at step 0 (5 steps between them)
    # The env's goal is the detected one, up to the base motion since it was written
    torch.testing.assert_close(env.ee_goal_world(), goal, atol=0.02, rtol=0.0)
    assert dataclasses.asdict(mode.tag_cfg)["offset"] == (-0.02, -0.03, 0.12)
