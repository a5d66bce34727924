"""The interactive modes of ``play``: keyboard teleoperation and simulated tag tracking.

``play`` calls :func:`make_mode` once, then :meth:`InteractiveMode.before_step` before every policy step (the mode
writes the EE goal, the velocity command and the finger command into the env) and
:meth:`InteractiveMode.after_step` after it (status, recording; True stops the replay), and
:meth:`InteractiveMode.close` at the end.
"""

from __future__ import annotations

import sys
from typing import Any

import torch

from legged_manip.evaluate.drive import CommandDriver
from legged_manip.evaluate.tags import TagCfg, TagTracker, TargetPathCfg, target_offset
from legged_manip.evaluate.teleop import HELP, TeleopCfg, TerminalKeys, apply_keys, initial_state, status_line
from legged_manip.evaluate.trials import ScriptedGripper
from legged_manip.robot import RobotDescription

MODES = ("replay", "teleop", "tags")
"""Values of ``play --mode``: the task's own commands, the keyboard, or a tagged target."""
TAG_GRIPPER_TOLERANCE = 0.05
"""The tag mode's scripted gripper closes within this of the goal [m] ..."""
TAG_GRIPPER_DWELL_S = 1.0
"""... after this long there [s] (supplementary: 1 s)."""


def quat_to_matrix(quat: torch.Tensor) -> torch.Tensor:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4), xyzw."""
    x, y, z, w = quat.unbind(dim=-1)
    return torch.stack((
        torch.stack((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)), dim=-1),
        torch.stack((2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)), dim=-1),
        torch.stack((2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)), dim=-1),
    ), dim=-2)


def finger_opening(closed: torch.Tensor, robot: RobotDescription) -> torch.Tensor:
    """Finger slide commands (N,) [m] of ``robot`` for close commands ``closed`` (N,) bool: ``robot.finger_closed``
    where True, ``robot.finger_open`` elsewhere."""
    return torch.where(closed, torch.full(closed.shape, robot.finger_closed, device=closed.device),
                       torch.full(closed.shape, robot.finger_open, device=closed.device))


class InteractiveMode:
    """Base of the modes: a command driver on the env; subclasses fill the hooks."""

    def __init__(self, env: Any) -> None:
        """Bind to ``env`` (a ``WidowGo1Env`` whose commands come from outside, see ``evaluation_env_cfg``; its robot
        description ``env.robot`` gives the finger positions)."""
        self.env = env
        self.robot: RobotDescription = env.robot
        """The robot description of the env."""
        self.driver = CommandDriver(env)

    def before_step(self, step: int) -> None:
        """Write this step's commands into the env."""

    def after_step(self, step: int, recorder: Any | None) -> bool:
        """React to the step just simulated; True ends the replay."""
        return False

    def close(self) -> None:
        """Release what the mode holds (the terminal)."""


class TeleopMode(InteractiveMode):
    """World 0 follows the keyboard: EE goal, base velocity and gripper (the other worlds get the same commands)."""

    def __init__(self, env: Any, cfg: TeleopCfg | None = None, keys: TerminalKeys | None = None) -> None:
        """Start from :func:`initial_state`; read keys from ``keys`` (the terminal by default)."""
        super().__init__(env)
        self.cfg = cfg or TeleopCfg()
        self.state = initial_state(self.cfg)
        self.keys = keys if keys is not None else TerminalKeys()
        self.keys.__enter__()
        print(HELP, flush=True)

    def before_step(self, step: int) -> None:
        """Apply the keys typed since the last step and write the commands."""
        self.state = apply_keys(self.state, self.keys.read(), self.cfg)
        n, dev = self.env.num_envs, self.env.device
        self.driver.set_goal_sphere(torch.tensor(self.state.sphere, device=dev).expand(n, 3))
        self.driver.set_velocity(torch.tensor(self.state.velocity, device=dev))
        closed = torch.full((n,), self.state.gripper_closed, device=dev)
        self.env.sim.set_finger_opening(finger_opening(closed, self.robot))

    def after_step(self, step: int, recorder: Any | None) -> bool:
        """Show the commands and world 0's EE error on one terminal line; stop on quit."""
        error = float((self.env.sim.ee_pos()[0] - self.env.ee_goal_world()[0]).norm())
        sys.stdout.write("\r" + status_line(self.state, error))
        sys.stdout.flush()
        return self.state.quit

    def close(self) -> None:
        """Restore the terminal."""
        self.keys.__exit__(None, None, None)
        print()


class TagMode(InteractiveMode):
    """Every world tracks a tagged target moving on a circle, seen through :class:`TagTracker`."""

    def __init__(self, env: Any, tag_cfg: TagCfg | None = None, path_cfg: TargetPathCfg | None = None) -> None:
        """The target path is fixed in the world at the robots' poses of this moment."""
        super().__init__(env)
        self.tag_cfg = tag_cfg or TagCfg()
        self.path_cfg = path_cfg or TargetPathCfg()
        n, dev = env.num_envs, env.device
        self.tracker = TagTracker(self.tag_cfg, n, float(env.dt), dev)
        self.gripper = ScriptedGripper(TAG_GRIPPER_TOLERANCE, round(TAG_GRIPPER_DWELL_S / float(env.dt)), n, dev)
        sim = env.sim
        self._start_pos = sim.root_pos.clone()
        self._start_yaw = self.driver.base_yaw().clone()
        self.target = self.target_at(0.0)
        """(N, 3) true target positions [m] at the current step."""
        self._home = torch.tensor(TeleopCfg().home, device=dev).expand(n, 3)
        self._error_sum = torch.zeros(n, device=dev)
        self._error_steps = 0
        print(f"tags: target on a {self.path_cfg.radius} m circle, camera {self.tag_cfg.rate_hz:g} Hz, offset "
              f"{self.tag_cfg.offset}, noise {self.tag_cfg.noise_std} m, latency {self.tag_cfg.latency_s} s, "
              f"{'two tags' if self.tag_cfg.two_tags else 'one tag'}", flush=True)

    def target_at(self, t: float) -> torch.Tensor:
        """(N, 3) world target positions at tracking time ``t`` [s]."""
        from legged_manip import math_utils as mu

        local = torch.tensor(target_offset(self.path_cfg, t), device=self.env.device).expand(self.env.num_envs, 3)
        return mu.goal_frame_to_world(local, self._start_pos, self._start_yaw, self.driver.frame_height)

    def before_step(self, step: int) -> None:
        """Move the target, let the camera see it, and command the resulting goal (home until the first one)."""
        sim = self.env.sim
        self.target = self.target_at(step * float(self.env.dt))
        cam_pos, cam_rot = self.tracker.camera_pose(sim.ee_pos(), quat_to_matrix(sim.ee_quat()))
        goal = self.tracker.update(step, self.target, cam_pos, cam_rot)
        if goal is None:
            self.driver.set_goal_sphere(self._home)
        else:
            self.driver.set_goal_world(goal)
        self.driver.set_velocity(torch.zeros(2, device=self.env.device))

    def after_step(self, step: int, recorder: Any | None) -> bool:
        """Run the scripted gripper and draw the target (and its tags) in the recording."""
        error = (self.env.sim.ee_pos() - self.env.ee_goal_world()).norm(dim=-1)
        self.env.sim.set_finger_opening(finger_opening(self.gripper.update(error), self.robot))
        if self.tracker.goal is not None:
            self._error_sum += error
            self._error_steps += 1
        if recorder is not None and getattr(recorder, "n", 0):
            rr = recorder.rr
            tags = self.tracker.tag_positions(self.target)[: recorder.n].detach().cpu()
            for i in range(recorder.n):
                recorder.rec.log(f"world/env_{i}/tag_target", rr.Points3D([self.target[i].tolist()], radii=0.025,
                                                                           colors=[40, 200, 80]))
                recorder.rec.log(f"world/env_{i}/tags", rr.Points3D(tags[i].numpy(), radii=0.012,
                                                                     colors=[20, 120, 40]))
        return False


    def close(self) -> None:
        """Print the mean distance of the EE to the tag-given goal over the steps since the first detection."""
        if self._error_steps:
            mean = 100.0 * float(self._error_sum.mean()) / self._error_steps
            print(f"tags: EE to the tag-given goal {mean:.1f} cm on average over {self._error_steps} steps "
                  f"and {self.env.num_envs} world(s)")


def make_mode(name: str, env: Any, tag_cfg: TagCfg | None = None) -> InteractiveMode | None:
    """The mode ``name`` of :data:`MODES` bound to ``env`` (None for ``replay``)."""
    if name == "replay":
        return None
    if name == "teleop":
        return TeleopMode(env)
    if name == "tags":
        return TagMode(env, tag_cfg)
    raise ValueError(f"--mode: {name!r} must be one of {list(MODES)}")
