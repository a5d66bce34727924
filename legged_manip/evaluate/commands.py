"""Command following: does a policy's base move as its velocity commands say?

    python -m legged_manip.evaluate commands <run-dir> [--worlds K] [--seconds S] [--terrain flat|rough|reference]

A batch of worlds is split into groups, one fixed velocity command (v_x, yaw rate) per group, all holding the same
EE goal (``home_sphere``). After ``settle_s`` the base velocity in the base frame is averaged for ``measure_s``:
the table gives, per command, the measured v_x and yaw rate, the tracking error per step
|v_x^cmd - v_x| + |w^cmd - w_z| and, beside it, the error of a robot that stands still (|v_x^cmd| + |w^cmd|):
a policy that walks has the smaller one; the leg-action change, and the share of steps in which a body other
than the feet pressed on the ground (``body_ground_share`` and the bodies in ``commands.json``). Worlds that fall
(roll or pitch beyond ``fall_tilt``, or the height rule) are counted and left out of the means from their fall on.
``--video DIR`` also renders the first world of each command to ``DIR/command_<k>_vx<v_x>_yaw<yaw rate>.mp4``
(``.gif`` without ffmpeg; ``legged_manip.video``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import torch

from confcheck import Check, Choice, Length, Range
from legged_manip.envs.config import EnvCfg
from legged_manip.envs.rewards import GROUND_CONTACT_FORCE
from legged_manip.evaluate.checks import check_config
from legged_manip.evaluate.drive import TERRAINS, CommandDriver, evaluation_env_cfg
from legged_manip.progress import Progress, count
from legged_manip.sim.config import BACKENDS, CONTACT_PIPELINES

COMMANDS_PATH = "commands"
"""Name of a :class:`CommandsEvalCfg` in messages of fields without a flag (``commands.settle_s``)."""
COMMANDS_FLAGS: dict[str, str] = {
    "worlds_per_command": "--worlds", "measure_s": "--seconds", "seed": "--seed", "device": "--device",
    "terrain": "--terrain", "commands": "--command", "backend": "--backend", "home_sphere": "--ee-goal",
    "roughness": "--roughness", "terrain_seed": "--terrain-seed", "contact_pipeline": "--contact-pipeline",
}
"""Field path -> the flag of ``python -m legged_manip.evaluate commands`` that sets it."""

DEFAULT_COMMANDS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.3, 0.0), (0.45, 0.0), (0.6, 0.0), (0.9, 0.0),
                                                    (0.0, 0.8), (0.0, -0.8), (0.45, 0.5), (0.45, -0.5))
"""(v_x [m/s], yaw rate [rad/s]) pairs: standing, four forward speeds of the task's range (the slowest just above
its dead band), turning on the spot both ways, and a forward turn both ways."""


def _terrain(kind: str) -> str | None:
    """Why ``kind`` is not an evaluation ground, or None."""
    return None if kind in TERRAINS else f"{kind!r} is not one of {list(TERRAINS)}"


def _finite_pairs(commands: tuple[tuple[float, float], ...]) -> str | None:
    """Why a tuple of (v_x, yaw rate) pairs (their types checked by the walker) holds a non-finite value, or None."""
    for c in commands:
        if not all(math.isfinite(v) for v in c):
            return f"{tuple(c)!r} is not a finite (v_x, yaw rate) pair"
    return None


@dataclass(kw_only=True, frozen=True)
class CommandsEvalCfg:
    """Settings of a command-following evaluation."""

    commands: Annotated[tuple[tuple[float, float], ...], Length(min=1), Check(_finite_pairs)] = DEFAULT_COMMANDS
    """The (v_x [m/s], yaw rate [rad/s]) commands, one group of worlds each."""
    worlds_per_command: Annotated[int, Range(1, 100000, integer=True)] = 8
    """Worlds holding each command."""
    settle_s: Annotated[float, Range(0.0, 3600.0)] = 2.0
    """Time under the command before measuring [s] (the gait starts up)."""
    measure_s: Annotated[float, Range(0.0, 3600.0, low_open=True)] = 4.0
    """Measured time [s]."""
    seed: Annotated[int, Range(0, 2**63 - 1, integer=True)] = 0
    """``sim.seed`` of the evaluation env."""
    device: str = "cpu"
    """Simulation and policy device."""
    terrain: Annotated[str, Check(_terrain)] = "flat"
    """``flat``, ``rough`` (the task's terrain) or ``reference`` (the authors' released field)."""
    roughness: Annotated[float, Range(0.0, 1.0, low_open=True)] = 1.0
    """With ``terrain`` rough: the share of the task's noise amplitude (1: the task's ground at full roughness,
    where the curriculum's last row is; 0.5: every height halved)."""
    terrain_seed: Annotated[int | None, Range(0, 2**31 - 1, integer=True)] = None
    """With ``terrain`` rough or reference: the seed of the ground's noise; None: the run's (the field it trained
    on), another: a field it has never seen."""
    randomize_dynamics: bool = False
    """Keep the task's randomization of friction, base mass and COM, payload and motor strength."""
    home_sphere: Annotated[tuple[float, float, float], Range(-math.pi, math.pi)] = (0.5, 0.35, 0.0)
    """EE goal held by every world, (l, p, y) [m, rad, rad]: about where the EE is at the default arm pose."""
    fall_tilt: Annotated[float, Range(0.0, math.pi, low_open=True)] = 1.0
    """Roll or pitch [rad] at which a robot counts as fallen."""
    backend: Annotated[str, Choice("", *BACKENDS)] = ""
    """Simulation backend, ``newton`` or ``mujoco`` (MuJoCo C worlds on the CPU); empty: the run's."""
    contact_pipeline: Annotated[str, Choice("", *CONTACT_PIPELINES)] = ""
    """Who finds the Newton backend's contacts, ``mujoco`` (MuJoCo-Warp's detection) or ``newton`` (Newton's
    collision pipeline, closer to MuJoCo C on rough ground); empty: the run's (``sim.contact.pipeline``)."""

    def __post_init__(self) -> None:
        """Check the declared bounds once (names: :data:`COMMANDS_FLAGS`, else ``commands.*``)."""
        check_config(self, COMMANDS_PATH, COMMANDS_FLAGS)


@dataclass(frozen=True)
class CommandResult:
    """What the worlds of one command did."""

    v_x_cmd: float
    """Commanded forward velocity [m/s]."""
    yaw_cmd: float
    """Commanded yaw rate [rad/s]."""
    v_x: float
    """Mean measured forward velocity in the base frame [m/s] (worlds standing, measured window)."""
    v_x_std: float
    """Standard deviation of the per-world means of v_x [m/s]."""
    yaw: float
    """Mean measured yaw rate [rad/s]."""
    error: float
    """Mean tracking error per step |v_x^cmd - v_x| + |w^cmd - w_z|."""
    standing_error: float
    """The error of a robot standing still: |v_x^cmd| + |w^cmd|."""
    fell: int
    """Worlds of this command that fell."""
    worlds: int
    """Worlds of this command."""
    leg_action_change: float = math.nan
    """Mean over the measured steps and the leg joints of |a_t - a_{t-1}| of the policy's actions (smoothness)."""
    body_ground_share: float = math.nan
    """Share of the measured world-steps in which a body other than the feet (a calf's box, a knee, the trunk)
    pressed on the ground (above the ``body_ground_contact`` reward term's
    :data:`~legged_manip.envs.rewards.GROUND_CONTACT_FORCE`)."""
    ground_bodies: dict[str, float] = dataclasses.field(default_factory=dict)
    """Per body that touched: the share of the measured world-steps it did, largest first."""
    leg_action_change_by_kind: dict[str, float] = dataclasses.field(default_factory=dict)
    """Per leg joint kind (hip, thigh, calf): the mean |a_t - a_{t-1}| over that kind's joints of the four legs,
    which joints make :attr:`leg_action_change`; empty when not measured per joint."""


class CommandsInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_commands` after part of the measured window: ``results`` summarize the
    ``measured_s`` seconds measured until then (empty when the worlds were still settling)."""

    def __init__(self, results: list[CommandResult], measured_s: float) -> None:
        super().__init__(f"interrupted after {measured_s:.2f} s of measurement")
        self.results = results
        self.measured_s = measured_s


def summarize(commands: Sequence[tuple[float, float]], v_x: torch.Tensor, yaw: torch.Tensor, valid: torch.Tensor,
              fell: torch.Tensor, action_change: torch.Tensor | None = None, ground: torch.Tensor | None = None,
              body_names: Sequence[str] = (), joint_kinds: Sequence[str] = ()) -> list[CommandResult]:
    """One :class:`CommandResult` per command from per-step measurements.

    Args:
        commands: The commands; world ``i`` holds command ``i // (N / len(commands))``.
        v_x: (T, N) forward velocity in the base frame [m/s] of the measured steps.
        yaw: (T, N) yaw rate [rad/s].
        valid: (T, N) bool, the world had not fallen at that step.
        fell: (N,) bool, the world fell at some time.
        action_change: (T, N) mean over the leg joints of |a_t - a_{t-1}|, or (T, N, J) per leg joint, the joints'
            kinds in ``joint_kinds``; None: not measured (NaN).
        ground: (T, N, B) bool, body ``b`` (``body_names``) other than a foot on the ground; None: not measured.
        body_names: The names of the B bodies.
        joint_kinds: The kind (hip, thigh, calf) of each of the J joints of a per-joint ``action_change``.
    """
    n = v_x.shape[1]
    by_kind: dict[str, torch.Tensor] = {}
    if action_change is not None and action_change.dim() == 3:
        if len(joint_kinds) != action_change.shape[-1]:
            raise ValueError(f"a per-joint action change of {action_change.shape[-1]} joints needs as many joint kinds,"
                             f" got {len(joint_kinds)}")
        by_kind = {kind: action_change[..., [j for j, k in enumerate(joint_kinds) if k == kind]].mean(-1)
                   for kind in dict.fromkeys(joint_kinds)}
        action_change = action_change.mean(-1)
    k = n // len(commands)
    if k * len(commands) != n:
        raise ValueError(f"{n} worlds do not split into {len(commands)} equal groups")
    results = []
    for c, (vc, wc) in enumerate(commands):
        cols = slice(c * k, (c + 1) * k)
        m = valid[:, cols].to(v_x.dtype)
        steps = m.sum().clamp(min=1.0)
        vx, wz = v_x[:, cols], yaw[:, cols]
        per_world = (vx * m).sum(0) / m.sum(0).clamp(min=1.0)
        standing_worlds = m.sum(0) > 0
        err = ((vc - vx).abs() + (wc - wz).abs()) * m
        share, bodies = math.nan, {}
        if ground is not None and bool(m.any()):
            g = ground[:, cols].float() * m[..., None]
            share = float(g.amax(-1).sum() / steps)
            per_body = g.sum((0, 1)) / steps
            bodies = {body_names[b]: round(float(per_body[b]), 4) for b in per_body.argsort(descending=True).tolist()
                      if float(per_body[b]) > 0}
        results.append(CommandResult(
            v_x_cmd=vc, yaw_cmd=wc, v_x=float((vx * m).sum() / steps),
            v_x_std=float(per_world[standing_worlds].std(unbiased=False)) if bool(standing_worlds.any()) else math.nan,
            yaw=float((wz * m).sum() / steps), error=float(err.sum() / steps) if bool(m.any()) else math.nan,
            standing_error=abs(vc) + abs(wc), fell=int(fell[cols].sum()), worlds=k,
            leg_action_change=(float((action_change[:, cols] * m).sum() / steps)
                               if action_change is not None and bool(m.any()) else math.nan),
            body_ground_share=share, ground_bodies=bodies,
            leg_action_change_by_kind={kind: round(float((c[:, cols] * m).sum() / steps), 4)
                                       for kind, c in by_kind.items()} if bool(m.any()) else {}))
    return results


def commands_table(results: Sequence[CommandResult]) -> str:
    """The results as a Markdown table, one row per command."""
    rows = ["| v_x cmd [m/s] | yaw cmd [rad/s] | v_x [m/s] | yaw rate [rad/s] | error per step | standing still's "
            "| leg-action change | body on the ground | fell |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        ground = "n/a" if math.isnan(r.body_ground_share) else f"{100 * r.body_ground_share:.1f} %"
        if r.ground_bodies:
            ground += " (" + ", ".join(f"{name} {100 * v:.1f} %" for name, v in list(r.ground_bodies.items())[:2]) + ")"
        rows.append(f"| {r.v_x_cmd:.2f} | {r.yaw_cmd:+.2f} | {r.v_x:+.3f} ± {r.v_x_std:.3f} | {r.yaw:+.3f} | "
                    f"{r.error:.3f} | {r.standing_error:.3f} | {r.leg_action_change:.3f} | {ground} | "
                    f"{r.fell}/{r.worlds} |")
    return "\n".join(rows)


def clip_path(video_dir: Path, index: int, command: tuple[float, float]) -> Path:
    """The video of command ``index`` (v_x, yaw rate) in ``video_dir``: an ``.mp4`` where ffmpeg is found, else a
    ``.gif``."""
    from legged_manip.video import ffmpeg_path

    suffix = ".mp4" if ffmpeg_path() is not None else ".gif"
    return video_dir / f"command_{index}_vx{command[0]:.2f}_yaw{command[1]:+.2f}{suffix}"


def run_commands(env_cfg: EnvCfg, cfg: CommandsEvalCfg, load_policy: Callable[[Any], Callable[[Any], torch.Tensor]],
                 log: Callable[[str], None] = print, video_dir: Path | None = None) -> list[CommandResult]:
    """Build the evaluation env, hold every group's command and the home EE goal, measure, summarize. Ctrl-C
    raises :class:`CommandsInterrupted` with the summary of the steps measured until then.

    Args:
        env_cfg: The run's env config; :func:`~legged_manip.evaluate.drive.evaluation_env_cfg` adapts it.
        cfg: Evaluation settings.
        load_policy: ``policy = load_policy(env)``, the deployment-mode policy on the env's observations.
        log: Progress lines.
        video_dir: Where to render one clip per command, of its first world (:func:`clip_path`), and its middle
            frame as a ``.png`` beside it; None: no video.
    """
    from legged_manip.tasks.registry import make_env

    n = len(cfg.commands) * cfg.worlds_per_command
    eval_cfg = evaluation_env_cfg(env_cfg, num_envs=n, device=cfg.device, seed=cfg.seed, terrain=cfg.terrain,
                                  randomize_dynamics=cfg.randomize_dynamics,
                                  episode_length_s=cfg.settle_s + cfg.measure_s + 1.0, fall_tilt=cfg.fall_tilt,
                                  backend=cfg.backend, roughness=cfg.roughness,
                                  terrain_seed=cfg.terrain_seed, contact_pipeline=cfg.contact_pipeline)
    started = time.monotonic()
    env = make_env(eval_cfg)
    policy = load_policy(env)
    driver = CommandDriver(env)
    dev = env.device
    command = torch.tensor(cfg.commands, device=dev).repeat_interleave(cfg.worlds_per_command, dim=0)
    home = torch.tensor(cfg.home_sphere, device=dev).expand(n, 3)
    settle = math.ceil(cfg.settle_s / env.dt - 1e-6)
    measure = math.ceil(cfg.measure_s / env.dt - 1e-6)
    fell = torch.zeros(n, dtype=torch.bool, device=dev)
    series: tuple[list[torch.Tensor], ...] = ([], [], [], [], [])  # v_x, yaw, valid, leg-action change, ground
    clips = []
    if video_dir is not None:
        from legged_manip.video import VideoRecorder

        paths = [clip_path(video_dir, c, cmd) for c, cmd in enumerate(cfg.commands)]
        clips = [VideoRecorder(env, path, env_id=c * cfg.worlds_per_command, frame_path=path.with_suffix(".png"))
                 for c, path in enumerate(paths)]
    obs = env.get_observations()
    progress = Progress("commands", settle + measure, "step", out=log)

    def summary(steps: int) -> list[CommandResult]:
        if steps == 0:
            return []
        v_x, yaw, valid, change, ground = (torch.stack(s[:steps]) for s in series)
        kinds = [kind for _ in env.robot.legs for kind in env.robot.leg_joint_kinds]  # leg_joints' order
        return summarize(cfg.commands, v_x, yaw, valid, fell, change, ground, env.sim.body_names, kinds)

    try:
        _drive(env, policy, obs, driver, command, home, settle + measure, settle, fell, clips, progress, series)
    except KeyboardInterrupt:
        for clip in clips:
            log(f"video: {clip.close()}")
        measured = min(len(s) for s in series)  # a Ctrl-C may land between two appends
        raise CommandsInterrupted(summary(measured), measured * env.dt) from None
    log(f"{count(n, 'world')}, {count(settle + measure, 'step')} ({time.monotonic() - started:.0f} s wall)")
    for clip in clips:
        log(f"video: {clip.close()}")
    return summary(measure)


def _drive(env: Any, policy: Callable[[Any], torch.Tensor], obs: Any, driver: CommandDriver, command: torch.Tensor,
           home: torch.Tensor, steps: int, settle: int, fell: torch.Tensor, clips: list[Any], progress: Progress,
           series: tuple[list[torch.Tensor], ...]) -> None:
    """Step ``env`` ``steps`` times under the held commands, appending each measured step (after ``settle``) to the
    lists of ``series`` (v_x, yaw rate, valid, per-leg-joint action change, ground touches) and or-ing falls into
    ``fell``."""
    from legged_manip import math_utils as mu

    v_x, yaw, valid, change, ground = series
    legs = env.robot.leg_slice
    with torch.inference_mode():
        for step in range(steps):
            driver.set_goal_sphere(home)
            driver.set_velocity(command)
            obs, _, dones, _ = env.step(policy(obs))
            fell |= dones
            for clip in clips:  # frames from the first step on, when the command is in place
                clip.log_step(step + 1)
                if bool(dones[clip.env_id]):
                    clip.episode_end(clip.env_id, step + 1)
            if step >= settle:
                v_b = mu.quat_rotate_inverse(env.sim.root_quat, env.sim.root_lin_vel_w)
                w_b = mu.quat_rotate_inverse(env.sim.root_quat, env.sim.root_ang_vel_w)
                v_x.append(v_b[:, 0].clone())
                yaw.append(w_b[:, 2].clone())
                valid.append(~fell)
                change.append((env.last_actions[:, legs] - env.previous_actions[:, legs]).abs())
                ground.append(env.sim.ground_touches(GROUND_CONTACT_FORCE))
            progress.update(step + 1, "settling" if step < settle else "measuring")


def write_results(results: Sequence[CommandResult], out: Path, cfg: CommandsEvalCfg, header: str,
                  measured_s: float | None = None) -> Path:
    """Write ``commands.md`` (header and table) and ``commands.json`` (config, seconds measured, results) into
    ``out``; returns the table's path. ``measured_s``: the seconds measured when a Ctrl-C cut the window short
    (None: all of ``cfg.measure_s``)."""
    out.mkdir(parents=True, exist_ok=True)
    table = out / "commands.md"
    table.write_text(f"{header}\n\n{commands_table(results)}\n")
    (out / "commands.json").write_text(json.dumps(
        {"config": dataclasses.asdict(cfg), "measured_s": cfg.measure_s if measured_s is None else measured_s,
         "results": [dataclasses.asdict(r) for r in results]}, indent=1))
    return table
