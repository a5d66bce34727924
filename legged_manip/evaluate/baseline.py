"""The "legs + IK" baseline: legs hold the standing pose, the arm follows damped-least-squares IK at 50 Hz.

This stands in for the supplementary's MPC+IK, which ran on the real robot (an MPC walking controller and the arm's
own IK); here nothing moves the legs. Every control step the goal is expressed in the base frame of the measured
base pose, a few warm-started DLS iterations (``ik.iters_per_step``) update the IK solution, and the arm's joint
targets follow it. The simulated arm servo is the task's soft PD (Kp 5 N·m/rad on the WidowX), which sags under
gravity, so an integral term on the joint error lets the measured joints reach the IK angles (a position-controlled
real arm does this inside its servos). Actions go through the env as the policy's do (same delay, same
motor-strength randomization). The robot (joint slices, the arm chain) is the env's description, ``env.robot``.

IK failure (per trial): once the command has reached the goal point, the warm-started solver never comes within
``ik.tolerance`` of it (its residual, :attr:`IKBaseline.residual`, is checked every step); the IK ignores
collisions, so a converged solution may still drive the arm into the legs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any

import torch

from confcheck import Range
from legged_manip import math_utils as mu
from legged_manip.evaluate.checks import check_config
from legged_manip.evaluate.kinematics import ArmKinematics, IKCfg, solve_ik

BASELINE_PATH = "baseline"
"""Name of an :class:`IKBaselineCfg` built alone in messages (``baseline.integral_gain``)."""


@dataclass(kw_only=True, frozen=True)
class IKBaselineCfg:
    """Settings of the legs + IK baseline."""

    ik: IKCfg = field(default_factory=IKCfg)
    """The DLS solver (tolerance, iterations; the IK-failure rule)."""
    integral_gain: Annotated[float, Range(0.0, 1000.0)] = 4.0
    """Gain of the integral on the arm's joint error [1/s] (0: plain IK targets)."""
    integral_limit: Annotated[float, Range(0.0, 10.0)] = 1.0
    """Bound of the integral term per joint [rad]."""

    def __post_init__(self) -> None:
        """Check the declared bounds, ``ik`` included (names ``baseline.*``; left to the root inside
        ``deferred_checks``)."""
        check_config(self, BASELINE_PATH, part=True)


class IKBaseline:
    """The controller: ``actions = baseline.act(goal_world)`` each step of an env of N worlds."""

    def __init__(self, env: Any, cfg: IKBaselineCfg) -> None:
        """Bind to ``env`` (a ``WidowGo1Env``; its robot description ``env.robot``) and start from its measured arm
        configuration."""
        self.env = env
        self.cfg = cfg
        self.robot = env.robot
        """The robot description of the env (joint slices, the arm chain)."""
        self.kin = ArmKinematics(self.robot, device=env.device, urdf_path=env.sim.cfg.resolved_urdf_path)
        n, dev, arm = env.num_envs, env.device, self.robot.arm_slice
        self.default_arm = env.default_q[arm]
        self.arm_scale = env.action_scale[arm]
        self.q_ik = env.sim.joint_pos[:, arm].clone()
        """(N, A) the current IK solution [rad], A = ``robot.num_arm_joints``."""
        self.integral = torch.zeros(n, self.robot.num_arm_joints, device=dev)
        """(N, A) the integral term of the arm targets [rad]."""
        self.residual = torch.full((n,), float("inf"), device=dev)
        """(N,) EE distance of the current IK solution to the last goal given to :meth:`act` [m]."""

    def goal_in_trunk(self, goal_world: torch.Tensor) -> torch.Tensor:
        """EE goals (N, 3) from the world frame into the base frame of the measured base pose [m]."""
        sim = self.env.sim
        return mu.quat_rotate_inverse(sim.root_quat, goal_world - sim.root_pos)

    def reset(self, mask: torch.Tensor) -> None:
        """Restart the worlds of ``mask`` (N,) bool from their measured arm configuration, integral zero."""
        measured = self.env.sim.joint_pos[:, self.robot.arm_slice]
        self.q_ik = torch.where(mask.unsqueeze(-1), measured, self.q_ik)
        self.integral.masked_fill_(mask.unsqueeze(-1), 0.0)

    def act(self, goal_world: torch.Tensor) -> torch.Tensor:
        """Actions (N, ``robot.num_actuated``) of one 50 Hz step towards EE goals ``goal_world`` (N, 3) [m]: legs 0
        (the default pose), arm targets from the IK solution plus the integral term, as actions of the env's scale."""
        cfg, env = self.cfg, self.env
        self.q_ik, self.residual = solve_ik(self.kin, self.goal_in_trunk(goal_world), self.q_ik, cfg.ik,
                                            iters=cfg.ik.iters_per_step)
        arm = self.robot.arm_slice
        measured = env.sim.joint_pos[:, arm]
        self.integral = (self.integral + cfg.integral_gain * env.dt * (self.q_ik - measured)).clamp(
            -cfg.integral_limit, cfg.integral_limit)
        target = (self.q_ik + self.integral).clamp(self.kin.lower, self.kin.upper)
        actions = torch.zeros(env.num_envs, self.robot.num_actuated, device=env.device)
        actions[:, arm] = (target - self.default_arm) / self.arm_scale
        return actions
