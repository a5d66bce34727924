"""Offscreen video of a replay: the robot as a stick figure, its EE goal and its velocity command, drawn with
matplotlib (no display, no OpenGL), so it renders on a headless CPU machine and on a GPU server alike.

``.gif`` needs nothing beyond matplotlib (Pillow); ``.mp4`` needs an ffmpeg binary: the ``imageio-ffmpeg`` package
(``pip install legged-manip[video]``, also in ``[dev]``) or ``ffmpeg`` on the PATH.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

VIDEO_SUFFIXES = (".mp4", ".gif")
"""File types :class:`VideoRecorder` writes."""
VIEW_HALF_WIDTH = 0.7
"""Half width of the view around the base [m]."""
ROBOT_COLOR = (0.25, 0.45, 0.85)
"""RGB colour of the stick figure's links."""


def ffmpeg_path() -> str | None:
    """An ffmpeg binary: the one ``imageio-ffmpeg`` ships, else ``ffmpeg`` on the PATH, else None."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def check_video_path(path: str) -> None:
    """Raise ValueError naming ``--video`` when ``path`` cannot be written (suffix, or no ffmpeg for .mp4)."""
    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"--video: {path} must end in one of {list(VIDEO_SUFFIXES)}")
    if suffix == ".mp4" and ffmpeg_path() is None:
        raise ValueError(f"--video: {path} needs ffmpeg (pip install imageio-ffmpeg, or ffmpeg on the PATH); "
                         f"a .gif needs nothing more")


def snapshot(t: torch.Tensor) -> np.ndarray:
    """A numpy copy of ``t`` that later writes to ``t`` leave alone.

    ``t.cpu().numpy()`` is no copy on the CPU: ``cpu()`` returns the tensor itself and ``numpy()`` shares its
    memory, so an array taken from a view of the sim state (``root_pos``) or of an env buffer (``vel_commands``)
    would follow the live state, e.g. jump to the spawn pose when the episode resets.
    """
    return t.detach().to("cpu", copy=True).numpy()


@dataclass
class Frame:
    """What one video frame shows, for one world, in world coordinates [m]."""

    segments: np.ndarray
    """(S, 2, 3) line segments of the stick figure."""
    feet: np.ndarray
    """(4, 3) foot centres."""
    ee: np.ndarray
    """(3,) end effector."""
    goal: np.ndarray
    """(3,) current EE goal."""
    base: np.ndarray
    """(3,) base position."""
    command: np.ndarray
    """(2,) velocity command: v_x [m/s] in the heading frame, yaw rate [rad/s]."""
    heading: float
    """Base yaw [rad]."""
    ground: np.ndarray
    """(G, G) ground heights on the view's grid."""
    time_s: float
    """Episode time [s]."""
    step: int = -1
    """Policy step of the replay the frame was taken at."""


class VideoRecorder:
    """Collects frames of world ``env_id`` during a replay and writes them to a video file at :meth:`close`."""

    def __init__(self, env: Any, path: Path, every: int = 2, env_id: int = 0, grid: int = 17) -> None:
        """Record every ``every``-th policy step of world ``env_id`` of ``env`` (a ``WidowGo1Env``)."""
        check_video_path(str(path))
        if every < 1:
            raise ValueError(f"--video-every: {every} must be >= 1")
        self.env, self.path, self.every, self.env_id, self.grid = env, Path(path), every, env_id, grid
        self.frames: list[Frame] = []
        self._links = skeleton_links(env.sim)
        self._episode_start = 0

    def log_step(self, step: int) -> None:
        """Snapshot the world at policy step ``step`` (kept if ``step`` is a multiple of ``every``)."""
        if step % self.every:
            return
        from legged_manip import math_utils as mu

        env, sim, i = self.env, self.env.sim, self.env_id
        body = snapshot(sim.body_pos[i])
        feet = snapshot(sim.foot_pos()[i])
        ee = snapshot(sim.ee_pos()[i])
        segments = [(body[a], body[b]) for a, b in self._links]
        segments += [(body[c], feet[k]) for k, c in enumerate(sim.body_idx.calves)]
        segments.append((body[sim.body_idx.gripper], ee))
        base = snapshot(sim.root_pos[i])
        _, _, yaw = mu.euler_xyz_from_quat(sim.root_quat[i : i + 1])
        g = torch.linspace(-VIEW_HALF_WIDTH, VIEW_HALF_WIDTH, self.grid)
        gx, gy = torch.meshgrid(g + float(base[0]), g + float(base[1]), indexing="ij")
        ground = snapshot(sim.terrain_height(torch.stack((gx, gy), -1).to(sim.device)))
        self.frames.append(Frame(
            segments=np.asarray(segments), feet=feet, ee=ee, goal=snapshot(env.ee_goal_world()[i]),
            base=base, command=snapshot(env.vel_commands[i]), heading=float(yaw[0]), ground=ground,
            time_s=(step - self._episode_start) * float(env.dt), step=step))

    def episode_end(self, env_id: int, step: int) -> None:
        """Restart the episode clock when the recorded world's episode ends at ``step``.

        The env resets a world within the step that ends its episode, so a frame already taken at ``step`` shows
        the new episode's first state: its clock is set to zero.
        """
        if env_id != self.env_id:
            return
        self._episode_start = step
        for f in reversed(self.frames):
            if f.step != step:
                break
            f.time_s = 0.0

    def close(self) -> Path | None:
        """Render the frames and write the file; returns its path (None when no frame was recorded)."""
        if not self.frames:
            return None
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib import animation

        fps = max(1, round(1.0 / (float(self.env.dt) * self.every)))
        fig = plt.figure(figsize=(6.4, 4.8), dpi=100)
        ax = fig.add_subplot(projection="3d")

        def draw(k: int) -> list:
            draw_frame(ax, self.frames[k])
            return []

        anim = animation.FuncAnimation(fig, draw, frames=len(self.frames), blit=False)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.suffix.lower() == ".mp4":
            matplotlib.rcParams["animation.ffmpeg_path"] = ffmpeg_path()
            writer: Any = animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
        else:
            writer = animation.PillowWriter(fps=fps)
        anim.save(str(self.path), writer=writer)
        plt.close(fig)
        return self.path


def draw_frame(ax: Any, f: Frame) -> None:
    """Draw one frame on a matplotlib 3-D axis: ground patch, robot, EE and goal, command arrow, caption."""
    ax.clear()
    g = np.linspace(-VIEW_HALF_WIDTH, VIEW_HALF_WIDTH, f.ground.shape[0])
    gx, gy = np.meshgrid(g + f.base[0], g + f.base[1], indexing="ij")
    ax.plot_surface(gx, gy, f.ground, color=(0.62, 0.6, 0.55), alpha=0.6, linewidth=0, shade=True)
    for a, b in f.segments:
        ax.plot(*zip(a, b, strict=True), color=ROBOT_COLOR, linewidth=2.5)
    ax.scatter(*f.feet.T, color="0.2", s=18)
    ax.scatter(*f.ee, color=(0.1, 0.4, 1.0), s=30, label="EE")
    ax.scatter(*f.goal, color=(0.95, 0.2, 0.2), s=50, marker="*", label="EE goal")
    ax.plot(*zip(f.ee, f.goal, strict=True), color=(0.95, 0.2, 0.2), linewidth=0.8, linestyle=":")
    # Velocity command: an arrow along the heading, as long as v_x (0.5 s of motion), plus the yaw rate in text
    c, s = np.cos(f.heading), np.sin(f.heading)
    top = f.base + np.array([0.0, 0.0, 0.12])
    ax.quiver(*top, c * 0.5 * f.command[0], s * 0.5 * f.command[0], 0.0, color=(0.1, 0.7, 0.2), linewidth=2,
              arrow_length_ratio=0.25)
    w = VIEW_HALF_WIDTH
    ax.set_xlim(f.base[0] - w, f.base[0] + w)
    ax.set_ylim(f.base[1] - w, f.base[1] + w)
    ax.set_zlim(f.base[2] - 0.4, f.base[2] + 0.5)
    ax.set_box_aspect((2 * w, 2 * w, 0.9), zoom=1.6)
    ax.view_init(elev=22.0, azim=np.degrees(f.heading) - 60.0)  # from the front left, turning with the robot
    ax.set_axis_off()
    ax.set_title(caption(f), fontsize=8)
    ax.legend(loc="upper left", fontsize=7)


def caption(f: Frame) -> str:
    """The caption of frame ``f``: episode time, velocity command and EE error."""
    return (f"t = {f.time_s:5.2f} s   command v_x {f.command[0]:.2f} m/s, yaw rate {f.command[1]:+.2f} rad/s   "
            f"EE error {100 * np.linalg.norm(f.ee - f.goal):.0f} cm")


def skeleton_links(sim: Any) -> list[tuple[int, int]]:
    """Parent-child body pairs of one world (empty when the model does not expose its joints)."""
    nb = len(sim.body_names)
    try:
        parents = sim.model.joint_parent.numpy()
        children = sim.model.joint_child.numpy()
    except AttributeError:
        return []
    return [(int(p), int(c)) for p, c in zip(parents, children, strict=True) if 0 <= p < nb and 0 <= c < nb]
