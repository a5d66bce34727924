"""The offscreen replay video: each frame shows the state of its own step, across episode ends."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from legged_manip import play, video

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

POLICY = Path(__file__).resolve().parents[1] / "resources" / "policies" / "widow_go1"
"""The shipped policy's run directory."""
ROBOT_TOLERANCE = 25
"""Largest per-channel difference [0-255] from ``video.ROBOT_COLOR`` of a pixel counted as the robot's links."""
MIN_ROBOT_PIXELS = 250
"""Robot pixels a frame needs to show the robot (the stick figure covers ~500-1400 pixels of a 640x480 frame; a
frame without it has at most the ~60 of the blue EE marker in the legend)."""


def robot_pixels(rgb: np.ndarray) -> int:
    """Pixels of an (H, W, 3) uint8 image within :data:`ROBOT_TOLERANCE` of the colour of the robot's links."""
    target = 255.0 * np.asarray(video.ROBOT_COLOR)
    return int((np.abs(rgb.astype(float) - target).max(axis=-1) <= ROBOT_TOLERANCE).sum())


@pytest.fixture(scope="module")
def replay(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Two 0.24-s episodes of one world rendered to a GIF, with the recorded frames and the env's state at each."""
    tmp = tmp_path_factory.mktemp("video")
    seen: dict[str, Any] = {"frames": None, "state": []}
    log_step, close = video.VideoRecorder.log_step, video.VideoRecorder.close

    def spy_log_step(self: video.VideoRecorder, step: int) -> None:
        log_step(self, step)
        if step % self.every == 0:
            i = self.env_id
            seen["state"].append((self.env.sim.root_pos[i].clone(), self.env.vel_commands[i].clone()))

    def spy_close(self: video.VideoRecorder) -> Path | None:
        seen["frames"] = list(self.frames)
        return close(self)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(video.VideoRecorder, "log_step", spy_log_step)
        mp.setattr(video.VideoRecorder, "close", spy_close)
        gif = tmp / "replay.gif"
        result = play.main([str(POLICY), "--num-envs", "1", "--episodes", "2", "--episode-length-s", "0.24",
                            "--out", str(tmp / "replay.rrd"), "--video", str(gif), "--video-every", "2"])
    seen["result"], seen["gif"] = result, gif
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
    for f, (base, command) in zip(frames, state, strict=True):
        np.testing.assert_allclose(f.base, base.numpy(), atol=1e-6)
        np.testing.assert_allclose(f.command, command.numpy(), atol=1e-6)
        assert np.isfinite(f.segments).all()
    assert np.linalg.norm(frames[5].base - frames[6].base) > 0.5  # the reset moved the robot to a new spawn


def test_captions_follow_the_command(replay: dict[str, Any]) -> None:
    """Captions restart the clock at each episode end and show the command of their episode."""
    captions = [video.caption(f) for f in replay["frames"]]
    assert [c.split("s ")[0] for c in (captions[0], captions[6], captions[12])] == ["t =  0.00 "] * 3
    commands = [c.split("command ")[1].split(" rad/s")[0] for c in captions]
    assert len(set(commands)) >= 2, commands  # the time-outs resampled the command
    for f, c in zip(replay["frames"], commands, strict=True):
        assert c == f"v_x {f.command[0]:.2f} m/s, yaw rate {f.command[1]:+.2f}"


def test_robot_is_visible_in_every_frame(replay: dict[str, Any]) -> None:
    """Each GIF frame shows the stick figure (pixels of its link colour), before and after the episode ends."""
    from PIL import Image, ImageSequence

    with Image.open(replay["gif"]) as im:
        counts = [robot_pixels(np.asarray(frame.convert("RGB"))) for frame in ImageSequence.Iterator(im)]
    assert len(counts) == len(replay["frames"])
    assert min(counts) >= MIN_ROBOT_PIXELS, counts
