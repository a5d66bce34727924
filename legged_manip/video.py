"""Offscreen video of a replay: world 0 rendered by MuJoCo (``legged_manip.rendering``), or, where no OpenGL can be
had, drawn as a stick figure with matplotlib.

Each frame is the simulated state of its policy step (root pose, joint positions, base velocity, EE and its goal,
the velocity command), set into a MuJoCo model of the robot and its terrain: the shaded robot (legs and arm in two
colours) with its shadow, the EE goal, the commanded (green) and measured (magenta) base velocity as arrows and
their yaw rates as arcs, a camera following the base's position (not its heading: a turn shows as the robot
turning), and a caption of time, command and EE error (:func:`caption`). The GL context is headless
(``MUJOCO_GL``: ``egl`` with a GPU, ``osmesa`` without; see :func:`legged_manip.rendering.gl_backend`); when none
works a line says so and the frames are drawn as today's stick figure (matplotlib, no OpenGL).

``.gif`` needs nothing beyond Pillow; ``.mp4`` needs an ffmpeg binary: the ``imageio-ffmpeg`` package
(``pip install legged-manip[video]``, also in ``[dev]``) or ``ffmpeg`` on the PATH. ``frame_path`` (``play
--frame FILE.png``) also writes the middle frame as a PNG.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

if TYPE_CHECKING:
    from legged_manip.rendering import RenderCfg

VIDEO_SUFFIXES = (".mp4", ".gif")
"""File types :class:`VideoRecorder` writes."""
FRAME_SUFFIX = ".png"
"""File type of the single frame (``frame_path``)."""
VIEW_HALF_WIDTH = 0.7
"""Half width of the view around the base [m]."""
ROBOT_COLOR = (0.25, 0.45, 0.85)
"""RGB colour of the stick figure's links."""
LEGEND = (("commanded velocity", "COMMAND_RGBA"), ("measured velocity", "MEASURED_RGBA"), ("EE goal", "GOAL_RGBA"))
"""The rendered frame's legend: label and the ``legged_manip.rendering`` colour it names."""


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


def check_frame_path(path: str) -> None:
    """Raise ValueError naming ``--frame`` when ``path`` is not a ``.png`` file name."""
    if Path(path).suffix.lower() != FRAME_SUFFIX:
        raise ValueError(f"--frame: {path} must end in {FRAME_SUFFIX}")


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
    root_quat: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    """(4,) base orientation, quaternion xyzw."""
    joint_pos: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """(J,) joint positions, policy order [rad, m]."""
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """(3,) measured velocity of the base origin [m/s], world frame."""
    yaw_rate: float = 0.0
    """Measured yaw rate of the base [rad/s] (the world z angular velocity)."""


class VideoRecorder:
    """Collects frames of world ``env_id`` during a replay and writes them to a video file at :meth:`close`."""

    def __init__(self, env: Any, path: Path, every: int = 2, env_id: int = 0, grid: int = 17,
                 frame_path: Path | None = None, render: RenderCfg | None = None) -> None:
        """Record every ``every``-th policy step of world ``env_id`` of ``env`` (a ``WidowGo1Env``); also write the
        middle frame to ``frame_path`` (a ``.png``) when given. ``render``: image size and camera (None: the
        defaults of ``legged_manip.rendering.RenderCfg``)."""
        check_video_path(str(path))
        if frame_path is not None:
            check_frame_path(str(frame_path))
        if every < 1:
            raise ValueError(f"--video-every: {every} must be >= 1")
        self.env, self.path, self.every, self.env_id, self.grid = env, Path(path), every, env_id, grid
        self.frame_path = None if frame_path is None else Path(frame_path)
        self.render_cfg = render
        self.frames: list[Frame] = []
        self.rendered: bool | None = None
        """Whether :meth:`close` rendered with MuJoCo (False: the stick figure; None: not closed yet)."""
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
            time_s=(step - self._episode_start) * float(env.dt), step=step, root_quat=snapshot(sim.root_quat[i]),
            joint_pos=snapshot(sim.joint_pos[i]), velocity=snapshot(sim.root_lin_vel_w[i]),
            yaw_rate=float(sim.root_ang_vel_w[i, 2])))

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

    @property
    def fps(self) -> int:
        """Frames per second of simulated time."""
        return max(1, round(1.0 / (float(self.env.dt) * self.every)))

    def close(self) -> Path | None:
        """Render the frames and write the file (and ``frame_path``); returns the video's path (None when no frame
        was recorded)."""
        if not self.frames:
            return None
        images = self._rendered_images()
        self.rendered = images is not None
        if images is None:
            images = self._stick_figure_images()
        middle = len(self.frames) // 2
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with VideoWriter(self.path, self.fps) as writer:
            for k, image in enumerate(images):
                writer.add(image)
                if k == middle and self.frame_path is not None:
                    from PIL import Image

                    self.frame_path.parent.mkdir(parents=True, exist_ok=True)
                    Image.fromarray(image).save(self.frame_path)
        return self.path

    def _rendered_images(self) -> Iterator[np.ndarray] | None:
        """The frames rendered by MuJoCo with their caption and legend, one at a time; None (after one line saying
        why) when no OpenGL context can be made."""
        from legged_manip import rendering

        cfg = self.render_cfg or rendering.RenderCfg()
        sim = self.env.sim
        scene = rendering.RobotScene(sim.cfg, sim.robot, cfg, path_xy=np.stack([f.base[:2] for f in self.frames]))
        try:
            scene.open()
        except rendering.NoGLError as err:
            print(f"video: no OpenGL for MuJoCo's renderer ({err}); drawing the stick figure instead", flush=True)
            return None
        headings, restarts = [f.heading for f in self.frames], [f.time_s == 0.0 for f in self.frames]
        if cfg.follow_heading:
            frame_dt = float(self.env.dt) * self.every
            alpha = 1.0 if cfg.heading_tau_s == 0 else 1.0 - math.exp(-frame_dt / cfg.heading_tau_s)
            yaws = rendering.follow_yaw(headings, restarts, alpha)
        else:  # the position only: a turn shows as the robot turning
            yaws = rendering.episode_yaw(headings, restarts)
        legend = [(label, getattr(rendering, name)) for label, name in LEGEND]

        def images() -> Iterator[np.ndarray]:
            try:
                for f, yaw in zip(self.frames, yaws, strict=True):
                    scene.set_pose(f.base, f.root_quat, f.joint_pos)
                    command = f.command[0] * np.array([math.cos(f.heading), math.sin(f.heading), 0.0])
                    image = scene.render(goal=f.goal, ee=f.ee, command_velocity=command, measured_velocity=f.velocity,
                                         camera_yaw=yaw, heading=f.heading, command_yaw_rate=float(f.command[1]),
                                         measured_yaw_rate=f.yaw_rate)
                    yield draw_text(image, caption(f), legend)
            finally:
                scene.close()

        return images()

    def _stick_figure_images(self) -> Iterator[np.ndarray]:
        """The frames drawn as the matplotlib stick figure (no OpenGL), one at a time."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(6.4, 4.8), dpi=100)
        ax = fig.add_subplot(projection="3d")
        try:
            for f in self.frames:
                draw_frame(ax, f)
                fig.canvas.draw()
                yield np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        finally:
            plt.close(fig)


class VideoWriter:
    """Writes RGB frames to a ``.gif`` (Pillow) or an ``.mp4`` (H.264 through an ffmpeg process), one at a time."""

    def __init__(self, path: Path, fps: int) -> None:
        """Open ``path`` for frames shown at ``fps`` frames per second."""
        self.path, self.fps = Path(path), fps
        self._gif: list[Any] = []
        self._ffmpeg: subprocess.Popen | None = None

    def __enter__(self) -> VideoWriter:
        """The writer itself."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Finish the file (:meth:`close`)."""
        self.close()

    def add(self, image: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 frame (every frame of a video has the same size)."""
        if self.path.suffix.lower() == ".gif":
            from PIL import Image

            self._gif.append(Image.fromarray(image).quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                                             dither=Image.Dither.NONE))
            return
        if self._ffmpeg is None:
            h, w = image.shape[:2]
            self._ffmpeg = subprocess.Popen(
                [str(ffmpeg_path()), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                 "-s", f"{w}x{h}", "-r", str(self.fps), "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                 "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(self.path)], stdin=subprocess.PIPE)
        assert self._ffmpeg.stdin is not None
        self._ffmpeg.stdin.write(np.ascontiguousarray(image, dtype=np.uint8).tobytes())

    def close(self) -> None:
        """Write the GIF, or wait for ffmpeg to finish the MP4 (RuntimeError when it fails)."""
        if self._gif:
            first, *rest = self._gif
            first.save(self.path, save_all=True, append_images=rest, duration=round(1000 / self.fps), loop=0)
            self._gif = []
        if self._ffmpeg is not None:
            assert self._ffmpeg.stdin is not None
            self._ffmpeg.stdin.close()
            code = self._ffmpeg.wait()
            self._ffmpeg = None
            if code != 0:
                raise RuntimeError(f"ffmpeg failed (exit status {code}) writing {self.path}")


def draw_text(image: np.ndarray, text: str, legend: list[tuple[str, tuple[float, ...]]]) -> np.ndarray:
    """``image`` (H, W, 3) uint8 with ``text`` on a dark band at the top and ``legend`` (label, RGBA colour) at the
    bottom."""
    from PIL import Image, ImageDraw, ImageFont

    im = Image.fromarray(image)
    draw = ImageDraw.Draw(im, "RGBA")
    w, h = im.size
    font = ImageFont.load_default(size=max(10, h // 34))
    small = ImageFont.load_default(size=max(9, h // 40))
    band = int(1.6 * font.size)
    draw.rectangle((0, 0, w, band), fill=(0, 0, 0, 140))
    draw.text((8, band // 2), text, fill=(255, 255, 255), font=font, anchor="lm")
    x, y = 8, h - int(1.2 * small.size)
    draw.rectangle((0, y - int(0.4 * small.size), w, h), fill=(0, 0, 0, 110))
    for label, rgba in legend:
        color = tuple(round(255 * c) for c in rgba[:3])
        draw.rectangle((x, y - small.size // 3, x + small.size, y + small.size // 3), fill=color)
        x += int(1.4 * small.size)
        draw.text((x, y), label, fill=(255, 255, 255), font=small, anchor="lm")
        x += int(draw.textlength(label, font=small)) + 2 * small.size
    return np.asarray(im)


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
    """Parent-child body pairs of one world: the backend's ``link_pairs`` (the MuJoCo C backend), else the Newton
    model's joints; empty when the simulator exposes neither."""
    nb = len(sim.body_names)
    pairs = getattr(sim, "link_pairs", None)
    if pairs is None:
        try:
            pairs = zip(sim.model.joint_parent.numpy(), sim.model.joint_child.numpy(), strict=True)
        except AttributeError:
            return []
    return [(int(p), int(c)) for p, c in pairs if 0 <= p < nb and 0 <= c < nb]
