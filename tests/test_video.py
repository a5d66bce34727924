"""The offscreen replay video: each frame shows the state of its own step, across episode ends, rendered by MuJoCo
(the robot's pixels in every frame, its pose that of the simulation), or drawn as the stick figure without OpenGL;
the rerun recording of the same replay holds every body's primitives."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from legged_manip import play, rendering, video
from legged_manip.geometry import ARM_RGBA, LEG_RGBA
from tests.images import gif_frames, shaded_pixels

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

POLICY = Path(__file__).resolve().parents[1] / "resources" / "policies" / "widow_go1"
"""The shipped policy's run directory."""
ROBOT_TOLERANCE = 25
"""Largest per-channel difference [0-255] from ``video.ROBOT_COLOR`` of a pixel counted as the stick figure's."""
MIN_ROBOT_PIXELS = 250
"""Stick-figure pixels a frame needs to show the robot (the stick figure covers ~500-1400 pixels of a 640x480
frame; a frame without it has at most the ~60 of the blue EE marker in the legend)."""
MIN_LEG_PIXELS = 3000
"""Trunk-and-leg pixels a rendered 640x480 frame needs (the robot at the camera's 1.9 m covers ~10,000)."""
MIN_ARM_PIXELS = 1000
"""Arm pixels a rendered frame needs (~3,000-5,000)."""
POSE_TOLERANCE = 1e-3
"""Largest distance [m] between a foot or EE of the rendered model and of the simulation."""


def robot_pixels(rgb: np.ndarray) -> int:
    """Pixels of an (H, W, 3) uint8 image within :data:`ROBOT_TOLERANCE` of the colour of the stick figure."""
    target = 255.0 * np.asarray(video.ROBOT_COLOR)
    return int((np.abs(rgb.astype(float) - target).max(axis=-1) <= ROBOT_TOLERANCE).sum())


@pytest.fixture(scope="module")
def replay(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Two 0.24-s episodes of one world rendered to a GIF (and its middle frame to a PNG), with the recorded frames,
    the env's state at each (base, command, feet, EE) and the recorder."""
    tmp = tmp_path_factory.mktemp("video")
    seen: dict[str, Any] = {"frames": None, "state": []}
    log_step, close = video.VideoRecorder.log_step, video.VideoRecorder.close

    def spy_log_step(self: video.VideoRecorder, step: int) -> None:
        log_step(self, step)
        if step % self.every == 0:
            i, sim = self.env_id, self.env.sim
            seen["state"].append((sim.root_pos[i].clone(), self.env.vel_commands[i].clone(),
                                  sim.foot_pos()[i].clone(), sim.ee_pos()[i].clone()))

    def spy_close(self: video.VideoRecorder) -> Path | None:
        seen["frames"], seen["recorder"] = list(self.frames), self
        return close(self)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(video.VideoRecorder, "log_step", spy_log_step)
        mp.setattr(video.VideoRecorder, "close", spy_close)
        gif = tmp / "replay.gif"
        result = play.main([str(POLICY), "--num-envs", "1", "--episodes", "2", "--episode-length-s", "0.24",
                            "--out", str(tmp / "replay.rrd"), "--video", str(gif), "--video-every", "2",
                            "--frame", str(tmp / "frame.png")])
    seen["result"], seen["gif"], seen["png"], seen["rrd"] = result, gif, tmp / "frame.png", tmp / "replay.rrd"
    return seen


def test_snapshot_is_a_copy() -> None:
    """A snapshot of a CPU tensor (or of a view of one) keeps its values when the tensor changes."""
    state = torch.zeros(2, 3)
    kept = video.snapshot(state[0])
    state[0] = 1.0
    assert kept.tolist() == [0.0, 0.0, 0.0]
    assert not np.shares_memory(kept, state.numpy())


def test_frames_keep_their_own_step(replay: dict[str, Any]) -> None:
    """Every frame holds the base and command of its step, not the live state after the last reset."""
    frames, state = replay["frames"], replay["state"]
    assert [r["steps"] for r in replay["result"]["episodes"]] == [12, 12]
    assert len(frames) == len(state) == 13  # steps 0, 2, ..., 24; episodes end at steps 12 and 24
    for f, (base, command, _, _) in zip(frames, state, strict=True):
        np.testing.assert_allclose(f.base, base.numpy(), atol=1e-6)
        np.testing.assert_allclose(f.command, command.numpy(), atol=1e-6)
        assert np.isfinite(f.segments).all()
    # The reset moved the robot to a new spawn: a jump between frames 5 and 6 (0.04 s apart) larger than 0.1 m and than
    # any move between two frames inside an episode (frames 0-5 and 6-11; at walking speed about 0.04 m)
    moves = [float(np.linalg.norm(frames[i].base - frames[i + 1].base)) for i in (*range(5), *range(6, 11))]
    jump = float(np.linalg.norm(frames[5].base - frames[6].base))
    assert jump > 0.1 and jump > 3.0 * max(moves), (jump, moves)


def test_captions_follow_the_command(replay: dict[str, Any]) -> None:
    """Captions restart the clock at each episode end and show the command of their episode."""
    captions = [video.caption(f) for f in replay["frames"]]
    assert [c.split("s ")[0] for c in (captions[0], captions[6], captions[12])] == ["t =  0.00 "] * 3
    commands = [c.split("command ")[1].split(" rad/s")[0] for c in captions]
    assert len(set(commands)) >= 2, commands  # the time-outs resampled the command
    for f, c in zip(replay["frames"], commands, strict=True):
        assert c == f"v_x {f.command[0]:.2f} m/s, yaw rate {f.command[1]:+.2f}"


def test_robot_is_visible_in_every_frame(replay: dict[str, Any]) -> None:
    """Each GIF frame shows the shaded robot (pixels of the leg and of the arm colour), before and after the episode
    ends; the PNG is the middle frame."""
    assert replay["recorder"].rendered, "the video fell back to the stick figure: no OpenGL (make install)"
    frames = gif_frames(replay["gif"])
    assert len(frames) == len(replay["frames"])
    legs = [shaded_pixels(f, LEG_RGBA) for f in frames]
    arm = [shaded_pixels(f, ARM_RGBA) for f in frames]
    assert min(legs) >= MIN_LEG_PIXELS, legs
    assert min(arm) >= MIN_ARM_PIXELS, arm
    from PIL import Image

    with Image.open(replay["png"]) as im:
        png = np.asarray(im.convert("RGB"))
    assert png.shape == frames[0].shape
    assert shaded_pixels(png, LEG_RGBA) >= MIN_LEG_PIXELS


def test_rendered_pose_is_the_simulated_one(replay: dict[str, Any]) -> None:
    """The MuJoCo model posed from a frame's root pose and joint positions (``mj_forward``) has the simulation's feet
    and EE at that step, within a millimetre."""
    rec = replay["recorder"]
    scene = rendering.RobotScene(rec.env.sim.cfg, rec.env.sim.robot)
    for f, (_, _, feet, ee) in zip(replay["frames"], replay["state"], strict=True):
        scene.set_pose(f.base, f.root_quat, f.joint_pos)
        np.testing.assert_allclose(scene.foot_pos(), feet.numpy(), atol=POSE_TOLERANCE)
        np.testing.assert_allclose(scene.ee_pos(), ee.numpy(), atol=POSE_TOLERANCE)


def test_no_gl_falls_back_to_the_stick_figure(replay: dict[str, Any], tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """When the renderer cannot be made (no OpenGL), one line says so and the frames are the stick figure's."""
    import copy

    def no_gl(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("Failed to create OSMesa GL context.")

    rec = copy.copy(replay["recorder"])
    rec.path, rec.frame_path = tmp_path / "fallback.gif", None
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rendering.mujoco, "Renderer", no_gl)
        assert rec.close() == rec.path
    lines = [line for line in capsys.readouterr().out.splitlines() if line]
    assert len(lines) == 1 and lines[0].startswith("video: no OpenGL") and "stick figure" in lines[0], lines
    assert rec.rendered is False
    counts = [robot_pixels(f) for f in gif_frames(rec.path)]
    assert len(counts) == len(replay["frames"])
    assert min(counts) >= MIN_ROBOT_PIXELS, counts


def test_recording_holds_every_body_primitive(replay: dict[str, Any]) -> None:
    """The recording poses every simulated body at each step and holds its collision primitives below it."""
    from rerun.chunk import RrdReader

    chunks = list(RrdReader(replay["rrd"]).stream())
    static = {c.entity_path for c in chunks if c.is_static}
    timed = {c.entity_path for c in chunks if not c.is_static}
    for body in replay["recorder"].env.sim.body_names:
        path = f"/world/env_0/robot/{body}"
        assert path in timed, path
        kinds = {e.rsplit("/", 1)[1] for e in static if e.startswith(path + "/")}
        assert kinds and kinds <= {"boxes", "cylinders", "spheres", "capsules"}, (body, kinds)
    assert {"/world/env_0/robot/FR_calf/boxes", "/world/env_0/robot/FR_calf/spheres",
            "/world/env_0/robot/FR_hip/cylinders"} <= static
