"""The rendered video's parts without the simulator: the coloured primitives, the scene's ground and pose, one
rendered frame, the camera's heading, the GL choice, the writers, the flags."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
import torch

from confcheck import ConfigError
from legged_manip import play, rendering, video
from legged_manip.geometry import ARM_RGBA, LEG_RGBA, robot_primitives
from legged_manip.robot import widow_go1
from legged_manip.sim.config import SimCfg, TerrainCfg
from legged_manip.sim.mjcf import MujocoSimCfg, build_model
from legged_manip.sim.terrain import TerrainSampler, fractal_heights
from tests.images import gif_frames, shaded_pixels

ROBOT = widow_go1()
"""The robot of the default task."""
SHIPPED = str(Path(__file__).resolve().parents[1] / "resources" / "policies" / "widow_go1")
"""The shipped policy's run directory."""
STAND = np.array(ROBOT.default_leg_pos + ROBOT.default_arm_pos + (ROBOT.finger_open, -ROBOT.finger_open))
"""Joint positions of the default pose, policy order."""


def test_primitives_cover_every_body_in_two_colours() -> None:
    """Every body of the collapsed model has primitives; the arm's are in the arm colour, the legs' in the other."""
    prims = robot_primitives(ROBOT)
    bodies = {p.body for p in prims}
    m = build_model(ROBOT, MujocoSimCfg())  # the bodies both backends keep (fixed joints collapsed)
    assert bodies == {m.body(b).name for b in range(1, m.nbody)}
    assert {ROBOT.base_body, ROBOT.gripper_body, *ROBOT.calf_bodies, "left_finger_link"} <= bodies
    assert {p.kind for p in prims} == {"box", "cylinder", "sphere"}
    colours = {p.body: p.rgba for p in prims if p.body != ROBOT.base_body}
    assert all(colours[c] == pytest.approx(LEG_RGBA) for c in ROBOT.calf_bodies)
    assert colours[ROBOT.gripper_body] == pytest.approx(ARM_RGBA)
    trunk = [p.rgba for p in prims if p.body == ROBOT.base_body]
    assert pytest.approx(ARM_RGBA) in trunk and pytest.approx(LEG_RGBA) in trunk  # the arm's base link is fused in


def test_rough_ground_patches_follow_the_terrain() -> None:
    """The patches of rough ground have the terrain's heights at its grid points, and a new patch starts where the
    base gets past ``ground_recentre`` from the last centre."""
    cfg = SimCfg(terrain=TerrainCfg(kind="rough"))
    path = np.array([[1.0, -2.0], [1.5, -2.0], [4.0, -2.0]])
    scene = rendering.RobotScene(cfg, ROBOT, path_xy=path)
    assert scene.num_patches == 2
    assert rendering.ground_windows(path, 1.5, 0.05) == [(1.0, -2.0), (4.0, -2.0)]
    scene.set_pose(np.array([1.0, -2.0, 5.0]), np.array([0.0, 0.0, 0.0, 1.0]), STAND)  # the robot above the rays
    sampler = TerrainSampler(torch.as_tensor(fractal_heights(cfg.terrain)), (20.0, 20.0))
    geom = np.zeros(1, dtype=np.int32)
    for x, y in [(0.0, -2.0), (1.05, -3.5), (2.4, -0.6)]:
        dist = mujoco.mj_ray(scene.model, scene.data, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1,
                             -1, geom)
        expected = float(sampler.height_at(torch.tensor([x, y])))
        assert 2.0 - dist == pytest.approx(expected, abs=1e-4), (x, y)


def test_one_rendered_frame_shows_the_robot_and_the_markers() -> None:
    """A small frame of the standing robot on flat ground has pixels of both robot colours, the goal and both
    arrows."""
    scene = rendering.RobotScene(SimCfg(), ROBOT, rendering.RenderCfg(width=320, height=240))
    scene.set_pose(np.array([0.0, 0.0, 0.33]), np.array([0.0, 0.0, 0.0, 1.0]), STAND)
    try:
        image = scene.render(goal=scene.ee_pos() + np.array([0.0, 0.25, 0.0]), ee=scene.ee_pos(),
                             command_velocity=np.array([0.8, 0.0, 0.0]), measured_velocity=np.array([0.0, 0.6, 0.0]),
                             camera_yaw=0.0)
    finally:
        scene.close()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    for rgba, floor in ((LEG_RGBA, 800), (ARM_RGBA, 200), (rendering.GOAL_RGBA, 20), (rendering.COMMAND_RGBA, 20),
                        (rendering.MEASURED_RGBA, 20)):
        assert shaded_pixels(image, rgba) >= floor, rgba


def test_camera_follows_the_wrapped_heading() -> None:
    """The camera's yaw moves a share of the wrapped difference each frame and jumps at an episode's first frame."""
    yaws = rendering.follow_yaw([3.1, -3.1, -3.1, 0.5], [False, False, False, True], alpha=0.5)
    step = math.remainder(-3.1 - 3.1, 2.0 * math.pi)  # +0.083: across pi, not the long way round
    assert yaws[:3] == pytest.approx([3.1, 3.1 + 0.5 * step, 3.1 + 0.75 * step])
    assert yaws[3] == 0.5


def test_camera_keeps_the_episode_heading() -> None:
    """By default the camera follows the position only: its yaw is the heading of the episode's first frame."""
    assert rendering.episode_yaw([0.2, 0.9, 1.6, -1.0, 0.3], [False, False, False, True, False]) == \
        [0.2, 0.2, 0.2, -1.0, -1.0]
    assert rendering.RenderCfg().follow_heading is False


def test_yaw_arc_turns_the_commanded_way() -> None:
    """The arc starts at the heading on a circle around its centre and sweeps yaw rate x arc_s, counter-clockwise
    for a left turn; a zero rate is a single point; the sweep stops short of a full circle."""
    centre = np.array([1.0, 2.0, 0.5])
    arc = rendering.yaw_arc(centre, heading=0.0, yaw_rate=0.5, arc_s=3.0, radius=0.3)
    assert arc[0] == pytest.approx([1.3, 2.0, 0.5])
    assert np.linalg.norm(arc[:, :2] - centre[:2], axis=1) == pytest.approx([0.3] * len(arc))
    assert arc[-1] == pytest.approx([1.0 + 0.3 * math.cos(1.5), 2.0 + 0.3 * math.sin(1.5), 0.5])
    assert len(arc) == 1 + math.ceil(1.5 / math.pi * rendering.ARC_SEGMENTS)
    right = rendering.yaw_arc(centre, heading=math.pi / 2, yaw_rate=-0.5, arc_s=1.0, radius=0.3)
    assert right[-1][0] > centre[0]  # heading +y, turning right: towards +x
    assert len(rendering.yaw_arc(centre, 0.0, 0.0, 3.0)) == 1
    full = rendering.yaw_arc(centre, 0.0, 10.0, 10.0)
    assert math.atan2(full[-1][1] - 2.0, full[-1][0] - 1.0) == pytest.approx(math.remainder(1.9 * math.pi, 2 * math.pi))


def test_a_turning_command_draws_its_arc() -> None:
    """A yaw command adds pixels of the command's colour (its arc) to the frame, and the goal marker is wide."""
    scene = rendering.RobotScene(SimCfg(), ROBOT, rendering.RenderCfg(width=320, height=240))
    scene.set_pose(np.array([0.0, 0.0, 0.33]), np.array([0.0, 0.0, 0.0, 1.0]), STAND)
    common = {"goal": scene.ee_pos() + np.array([0.0, 0.25, 0.0]), "ee": scene.ee_pos(),
              "command_velocity": np.array([0.4, 0.0, 0.0]), "measured_velocity": np.zeros(3), "camera_yaw": 0.0}
    try:
        straight = scene.render(**common)
        turning = scene.render(**common, command_yaw_rate=0.8)
    finally:
        scene.close()
    assert shaded_pixels(turning, rendering.COMMAND_RGBA) > shaded_pixels(straight, rendering.COMMAND_RGBA) + 50
    assert rendering.GOAL_RADIUS >= 0.05


def test_gl_backend_respects_mujoco_gl(monkeypatch: pytest.MonkeyPatch) -> None:
    """``MUJOCO_GL`` decides when set; otherwise a headless backend is chosen."""
    monkeypatch.setenv("MUJOCO_GL", "EGL")
    assert rendering.gl_backend() == "egl"
    monkeypatch.delenv("MUJOCO_GL")
    assert rendering.gl_backend() in rendering.GL_BACKENDS
    monkeypatch.setenv("MUJOCO_GL", "wgl")
    with pytest.raises(rendering.NoGLError, match="MUJOCO_GL='wgl'"):
        rendering.open_renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16)


def test_skeleton_uses_the_backends_link_pairs() -> None:
    """The MuJoCo C backend's ``link_pairs`` give the stick figure's links (pairs outside the bodies dropped)."""
    sim = SimpleNamespace(body_names=("trunk", "hip", "thigh"), link_pairs=[(0, 1), (1, 2), (0, 7)])
    assert video.skeleton_links(sim) == [(0, 1), (1, 2)]
    assert video.skeleton_links(SimpleNamespace(body_names=("trunk",))) == []


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_writer_writes_frames(tmp_path: Path, suffix: str) -> None:
    """The writer makes a GIF with one image per frame, or an MP4 with ffmpeg."""
    path = tmp_path / f"clip{suffix}"
    with video.VideoWriter(path, fps=25) as writer:
        for k in range(3):
            writer.add(np.full((32, 48, 3), 80 * k, dtype=np.uint8))
    head = path.read_bytes()[:12]
    assert head.startswith(b"GIF8") if suffix == ".gif" else head[4:8] == b"ftyp"
    if suffix == ".gif":
        assert [int(f[0, 0, 0]) for f in gif_frames(path)] == [0, 80, 160]


def test_bad_settings_name_their_flag_or_field() -> None:
    """``--frame`` needs ``--video`` and a PNG; a render setting out of range names its field."""
    with pytest.raises(ConfigError, match=r"^--frame: f\.png is a frame of the video"):
        play.check_args(play.PlayArgs(run_dir=SHIPPED, frame="f.png"))
    with pytest.raises(ConfigError, match=r"^--frame: f\.jpg must end in \.png"):
        play.check_args(play.PlayArgs(run_dir=SHIPPED, video="v.gif", frame="f.jpg"))
    with pytest.raises(ValueError, match=r"^RenderCfg\.width: 641"):
        rendering.RenderCfg(width=641)
    with pytest.raises(ValueError, match=r"^RenderCfg\.haze"):
        rendering.RenderCfg(haze=(4.0, 2.0))
