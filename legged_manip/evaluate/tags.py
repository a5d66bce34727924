"""Simulated AprilTag tracking: a target "seen" by the wrist camera at 10 Hz becomes the EE goal.

The supplementary's Table 2 gives the camera rate (10 Hz) and the Tag/Cam offset (-0.02, -0.03, 0.12) m: the
translation at which the tag should appear in the camera frame when the EE is where it should be. So a detection
``m`` (the tag in the camera frame) asks the EE to move by ``R_cam (m - offset)`` in the world. Here:

- the camera sits at the EE, its optical frame (x right, y down, z forward) fixed to the EE frame: z along the
  gripper's x axis, x along its -y, y along its -z (:data:`CAM_IN_EE`);
- detections happen every ``1 / rate_hz`` seconds; each tag's detection gets independent Gaussian noise of
  ``noise_std`` per axis (camera frame); with ``two_tags`` the target carries two tags ``tag_separation`` apart
  (along the world y axis) and the detection is their average (as the supplementary's Figure 3), which halves the
  noise variance;
- a detection reaches the controller ``latency_s`` later (rounded to control steps); between detections the last
  goal is held.

:class:`TagTracker` is pure torch, batched over N worlds, and never reads the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import torch

from confcheck import Range
from legged_manip.evaluate.checks import check_config

TABLE2_RATE_HZ = 10.0
"""Camera rate of the supplementary's Table 2 [Hz]."""
TABLE2_TAG_CAM_OFFSET: tuple[float, float, float] = (-0.02, -0.03, 0.12)
"""Tag/Cam offset of the supplementary's Table 2 [m], camera frame."""
CAM_IN_EE: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0))
"""Rotation from the camera's optical frame to the EE frame (columns: camera x, y, z in EE coordinates)."""


TAGS_PATH = "tags"
"""Name of a :class:`TagCfg` in messages (``tags.noise_std``)."""
TARGET_PATH = "target"
"""Name of a :class:`TargetPathCfg` in messages (``target.radius``)."""


@dataclass(kw_only=True, frozen=True)
class TagCfg:
    """The simulated camera and tags."""

    rate_hz: Annotated[float, Range(0.0, 1000.0, low_open=True)] = TABLE2_RATE_HZ
    """Detections per second."""
    offset: Annotated[tuple[float, float, float], Range(-10.0, 10.0)] = TABLE2_TAG_CAM_OFFSET
    """Desired tag translation in the camera frame [m]."""
    two_tags: bool = False
    """Average the detections of two tags on the target."""
    tag_separation: Annotated[float, Range(0.0, 10.0)] = 0.1
    """Distance between the two tags [m], centred on the target, along the world y axis."""
    noise_std: Annotated[float, Range(0.0, 10.0)] = 0.0
    """Standard deviation of each tag's detection noise per camera axis [m]."""
    latency_s: Annotated[float, Range(0.0, 60.0)] = 0.0
    """Time from a detection to its use [s]."""
    seed: int = 0
    """Seed of the detection noise."""

    def __post_init__(self) -> None:
        """Check the declared bounds (names ``tags.*``)."""
        check_config(self, TAGS_PATH)


class TagTracker:
    """Turns the true target position into delayed, noisy, 10 Hz EE goals, N worlds at once.

    Call :meth:`update` once per control step (step 0, 1, 2, ...); it returns the goal in force after that step,
    or ``None`` while no detection has arrived yet.
    """

    def __init__(self, cfg: TagCfg, num_envs: int, dt: float, device: torch.device | str = "cpu") -> None:
        """Set up the detection period and the latency line of ``dt``-second control steps."""
        self.cfg = cfg
        self.num_envs = num_envs
        self.dt = dt
        self.device = torch.device(device)
        self.period_steps = max(1, round(1.0 / (cfg.rate_hz * dt)))
        """Control steps between detections (5 at 10 Hz and 50 Hz)."""
        self.latency_steps = round(cfg.latency_s / dt)
        """Control steps from a detection to its use."""
        self.offset = torch.tensor(cfg.offset, device=self.device)
        self.cam_in_ee = torch.tensor(CAM_IN_EE, device=self.device).T  # (3, 3): columns are the camera axes
        self.generator = torch.Generator(device=self.device).manual_seed(cfg.seed)
        self._pending: list[tuple[int, torch.Tensor]] = []  # (release step, goal (N, 3)), oldest first
        self.goal: torch.Tensor | None = None
        """(N, 3) the goal in force [m], world frame (None before the first detection arrives)."""
        self.detections = 0
        """Detections made so far."""

    def tag_positions(self, target_world: torch.Tensor) -> torch.Tensor:
        """World positions (N, T, 3) of the tags on targets (N, 3): one tag at the target, or two around it."""
        if not self.cfg.two_tags:
            return target_world.unsqueeze(1)
        half = torch.tensor((0.0, 0.5 * self.cfg.tag_separation, 0.0), device=target_world.device)
        return torch.stack((target_world - half, target_world + half), dim=1)

    def detect(self, target_world: torch.Tensor, cam_pos: torch.Tensor, cam_rot: torch.Tensor) -> torch.Tensor:
        """One detection: the averaged tag translation in the camera frame (N, 3) [m], noise included.

        Args:
            target_world: (N, 3) target positions [m].
            cam_pos: (N, 3) camera positions [m].
            cam_rot: (N, 3, 3) camera orientations (columns: camera axes in the world).
        """
        tags = self.tag_positions(target_world)  # (N, T, 3)
        in_cam = torch.einsum("nji,ntj->nti", cam_rot, tags - cam_pos.unsqueeze(1))  # R^T (tag - cam)
        if self.cfg.noise_std > 0.0:
            noise = torch.randn(in_cam.shape, generator=self.generator, device=self.device)
            in_cam = in_cam + self.cfg.noise_std * noise.to(in_cam)
        return in_cam.mean(dim=1)

    def camera_pose(self, ee_pos: torch.Tensor, ee_rot: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Camera position (N, 3) and orientation (N, 3, 3) from the EE position and rotation matrices (N, 3, 3)."""
        return ee_pos, ee_rot @ self.cam_in_ee

    def update(self, step: int, target_world: torch.Tensor, cam_pos: torch.Tensor,
               cam_rot: torch.Tensor) -> torch.Tensor | None:
        """Detect when ``step`` is a detection step, release the detections whose latency has passed.

        Args:
            step: Control step index (0 at the start of tracking).
            target_world: (N, 3) true target positions [m] at this step.
            cam_pos: (N, 3) camera positions [m].
            cam_rot: (N, 3, 3) camera orientations (columns: camera axes in the world).

        Returns:
            The goal in force (N, 3) [m], world frame, or ``None`` before the first detection arrives.
        """
        if step % self.period_steps == 0:
            measured = self.detect(target_world, cam_pos, cam_rot)
            goal = cam_pos + torch.einsum("nij,nj->ni", cam_rot, measured - self.offset)
            self._pending.append((step + self.latency_steps, goal))
            self.detections += 1
        while self._pending and self._pending[0][0] <= step:
            self.goal = self._pending.pop(0)[1]
        return self.goal


@dataclass(kw_only=True, frozen=True)
class TargetPathCfg:
    """Where the tagged target moves: a circle in the vertical plane across the robot, in the goal frame of the
    robot's pose when tracking starts (fixed in the world from then on)."""

    center: Annotated[tuple[float, float, float], Range(-5.0, 5.0)] = (0.55, 0.0, 0.05)
    """Centre of the circle (x forward, y left, z up) [m] in the goal frame (origin at the 0.53 m frame height)."""
    radius: Annotated[float, Range(0.0, 5.0)] = 0.15
    """Radius [m]."""
    period_s: Annotated[float, Range(0.0, 3600.0, low_open=True)] = 8.0
    """Time of one lap [s]."""

    def __post_init__(self) -> None:
        """Check the declared bounds (names ``target.*``)."""
        check_config(self, TARGET_PATH)


def target_offset(cfg: TargetPathCfg, t: float) -> tuple[float, float, float]:
    """The target in the goal frame of the start pose at time ``t`` [s]: (x, y, z) [m] on the circle."""
    phase = 2.0 * math.pi * t / cfg.period_s
    cx, cy, cz = cfg.center
    return (cx, cy + cfg.radius * math.sin(phase), cz + cfg.radius * math.cos(phase))
