"""Sim-to-sim in plain MuJoCo: the exported policy through the deploy runtime on the fixed velocity commands.

    python -m legged_manip.sim2sim <run-dir> --sim mujoco [--policy FILE | --zero] [--seconds 4]
        [--command VX YAW ...] [--out DIR]

The robot is the run's, built by :mod:`legged_manip.sim2sim.mujoco_robot` from its URDF in MuJoCo (the C library, CPU)
with the run's PD, timing and action delay, on flat ground, without randomization. The policy runs in this process
(:class:`~legged_manip.deploy.runtime.PolicyRuntime`: the same s_t, history and targets as the policy process of
the Newton sim2sim, without the UDP bridge). The commands, the EE goal and the measurement are those of
``python -m legged_manip.evaluate commands`` (:mod:`legged_manip.evaluate.commands`): each command is held for
``settle_s``, then the base velocity in the base frame is averaged for ``measure_s``, with the EE goal held at
``home_sphere``. One world per command, started at the default pose, level, at rest, ``reset.base_height`` above
the ground: a deterministic run.

The table gives per command the measured v_x and yaw rate, the tracking error per step |v_x^cmd - v_x| +
|w^cmd - w_z|, that of a robot standing still, the leg-action change per step (mean over the measured steps of
the mean over the leg joints of |a_t - a_{t-1}|, actions as the policy outputs them: ``leg_action_change``), the
EE error to the goal [cm], and whether the robot fell (the height rule, or roll or pitch beyond ``fall_tilt``
away from the goal as in the task's tilt rule); a fallen robot's command ends there and its means cover the
measured steps before the fall.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from legged_manip.deploy.runtime import RobotObservation

Controller = Callable[[RobotObservation, bool], np.ndarray]
"""``controller(observation, episode_start) -> joint targets (num_actuated,)`` [rad], policy order."""


@dataclass(frozen=True)
class MujocoCommandResult:
    """What the robot did under one command in MuJoCo."""

    v_x_cmd: float
    """Commanded forward velocity [m/s]."""
    yaw_cmd: float
    """Commanded yaw rate [rad/s]."""
    v_x: float
    """Mean measured forward velocity in the base frame [m/s] (measured steps before a fall)."""
    yaw: float
    """Mean measured yaw rate [rad/s]."""
    error: float
    """Mean tracking error per step |v_x^cmd - v_x| + |w^cmd - w_z|."""
    standing_error: float
    """The error of a robot standing still: |v_x^cmd| + |w^cmd|."""
    leg_action_change: float
    """Mean over the measured steps of the mean over the leg joints of |a_t - a_{t-1}| (unscaled actions)."""
    ee_error_cm: float
    """Mean distance of the EE from the goal [cm]."""
    fell: int
    """1 when the robot fell during the command (settling or measuring), else 0."""
    fell_at_s: float | None
    """Time of the fall under this command [s], ``None`` when it stayed up."""
    measured_steps: int
    """Measured steps before the fall (all of them when it stayed up)."""


def summarize_command(v_x_cmd: float, yaw_cmd: float, v_x: Sequence[float], yaw: Sequence[float],
                      leg_action_change: Sequence[float], ee_error: Sequence[float], fell_at_s: float | None = None,
                      ) -> MujocoCommandResult:
    """One command's result from its measured steps (those before a fall).

    Args:
        v_x_cmd: Commanded v_x [m/s].
        yaw_cmd: Commanded yaw rate [rad/s].
        v_x: (T,) measured forward velocity in the base frame [m/s].
        yaw: (T,) measured yaw rate [rad/s].
        leg_action_change: (T,) mean over the leg joints of |a_t - a_{t-1}| per step.
        ee_error: (T,) EE distance from the goal [m].
        fell_at_s: When the robot fell [s], ``None`` if it did not.

    Returns:
        The means (NaN when no step was measured).
    """
    vx, wz = np.asarray(v_x, dtype=np.float64), np.asarray(yaw, dtype=np.float64)
    change, ee = np.asarray(leg_action_change, dtype=np.float64), np.asarray(ee_error, dtype=np.float64)
    if not vx.shape == wz.shape == change.shape == ee.shape or vx.ndim != 1:
        raise ValueError(f"measured steps: v_x {vx.shape}, yaw {wz.shape}, leg_action_change {change.shape}, "
                         f"ee_error {ee.shape}; expected four (T,) arrays")
    mean = (lambda a: float(a.mean())) if vx.size else (lambda a: math.nan)
    return MujocoCommandResult(
        v_x_cmd=float(v_x_cmd), yaw_cmd=float(yaw_cmd), v_x=mean(vx), yaw=mean(wz),
        error=mean(np.abs(v_x_cmd - vx) + np.abs(yaw_cmd - wz)), standing_error=abs(v_x_cmd) + abs(yaw_cmd),
        leg_action_change=mean(change), ee_error_cm=100.0 * mean(ee), fell=int(fell_at_s is not None),
        fell_at_s=fell_at_s, measured_steps=int(vx.size))


def commands_table(results: Sequence[MujocoCommandResult]) -> str:
    """The results as a Markdown table, one row per command (the columns of ``evaluate commands``, plus the
    leg-action change and the EE error)."""
    rows = ["| v_x cmd [m/s] | yaw cmd [rad/s] | v_x [m/s] | yaw rate [rad/s] | error per step | standing still's "
            "| leg-action change | EE error [cm] | fell |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        fell = f"1/1 (at {r.fell_at_s:.2f} s)" if r.fell else "0/1"
        rows.append(f"| {r.v_x_cmd:.2f} | {r.yaw_cmd:+.2f} | {r.v_x:+.3f} | {r.yaw:+.3f} | {r.error:.3f} | "
                    f"{r.standing_error:.3f} | {r.leg_action_change:.2e} | {r.ee_error_cm:.1f} | {fell} |")
    return "\n".join(rows)


def run_command(sim: Any, controller: Controller, command: tuple[float, float], *, settle_steps: int,
                measure_steps: int, home_sphere: Sequence[float], frame_height: float, termination: Any,
                ) -> MujocoCommandResult:
    """Hold one velocity command on a freshly reset robot and measure.

    Args:
        sim: A :class:`~legged_manip.sim2sim.mujoco_robot.MujocoRobot` (reset here).
        controller: The policy (``controller(obs, episode_start) -> targets``).
        command: (v_x [m/s], yaw rate [rad/s]).
        settle_steps: Policy steps before measuring.
        measure_steps: Measured policy steps.
        home_sphere: The EE goal (l, p, y) in the goal frame, held throughout.
        frame_height: World height of the goal frame's origin [m].
        termination: The fall rules (``TerminationCfg``: ``base_height``, ``roll_limit``, ``pitch_limit``).
    """
    import torch

    from legged_manip.envs import terminations as term

    sim.reset()
    robot = sim.robot
    vel = np.asarray(command, dtype=np.float32)
    goal = np.asarray(home_sphere, dtype=np.float32)
    goal_t = torch.as_tensor(goal, dtype=torch.float64).unsqueeze(0)
    default_q, scale = sim.default_q, sim.action_scale
    legs = robot.leg_slice
    previous = np.zeros(robot.num_actuated)  # the env's last action at an episode's start
    v_x, yaw, change, ee = [], [], [], []
    fell_at: float | None = None
    for step in range(settle_steps + measure_steps):
        targets = np.asarray(controller(sim.read_robot(vel, goal), step == 0), dtype=np.float64)
        action = (targets - default_q) / scale
        sim.step(action)
        roll, pitch, _ = sim.roll_pitch_yaw()
        height = torch.tensor([sim.base_pos[2]])  # flat ground at z = 0
        roll_bad, pitch_bad = term.tilt_components(torch.tensor([roll]), torch.tensor([pitch]), goal_t, termination)
        if bool(term.height_terminated(height, termination)[0] | roll_bad[0] | pitch_bad[0]):
            fell_at = (step + 1) * sim.dt
            break
        if step >= settle_steps:
            lin, ang = sim.base_lin_vel_b, sim.base_ang_vel_b
            v_x.append(lin[0])
            yaw.append(ang[2])
            change.append(float(np.abs(action[legs] - previous[legs]).mean()))
            ee.append(sim.ee_goal_error(goal, frame_height))
        previous = action
    return summarize_command(command[0], command[1], v_x, yaw, change, ee, fell_at)


def load_controller(policy: Path | None, robot: Any, action_clip: float, finger_opening: float) -> tuple[Controller,
                                                                                                         str]:
    """The in-process controller: the exported ``policy`` through :class:`PolicyRuntime`, or the zero-action
    standing controller when ``None``; returns it and a description."""
    from legged_manip.deploy.policy_node import zero_controller
    from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime

    if policy is None:
        zero = zero_controller(robot)
        return (lambda obs, start: zero(obs, start, False)), "zero-action standing controller"
    runtime = PolicyRuntime.from_file(policy, DeployCfg(action_clip=action_clip, finger_opening=finger_opening),
                                      robot)
    return (lambda obs, start: runtime.step(obs, episode_start=start)), f"{policy} ({runtime.backend.kind}, in-process)"


def run_mujoco_commands(run_dir: str | Path, policy: Path | None, cfg: Any,
                        log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run every command of ``cfg`` on the run's robot in MuJoCo with ``policy`` (``None``: the zero controller).

    Args:
        run_dir: The run directory (its env config: robot, PD, timing, action delay, EE goal frame, fall height).
        policy: Exported policy file, or ``None`` for the zero-action standing controller.
        cfg: A :class:`~legged_manip.evaluate.commands.CommandsEvalCfg` (``commands``, ``settle_s``, ``measure_s``,
            ``home_sphere``, ``fall_tilt``; the world count, device, terrain and randomization fields do not apply:
            one world per command, CPU, flat, no randomization).
        log: Progress lines.

    Returns:
        ``results`` (:class:`MujocoCommandResult` per command), ``table``, ``header``, ``wall_s``, ``model``
        (``total_mass``, ``dt``), ``policy`` (its description).
    """
    import mujoco

    from legged_manip.runs import load_run_args
    from legged_manip.sim2sim.mujoco_robot import MujocoRobot, MujocoSimCfg

    started = time.monotonic()
    env_cfg = load_run_args(Path(run_dir)).env
    robot = env_cfg.sim.description
    sim = MujocoRobot(robot, MujocoSimCfg.from_env_cfg(env_cfg))
    controller, described = load_controller(policy, robot, env_cfg.control.action_clip,
                                            env_cfg.sim.resolved_pd.finger_opening)
    termination = dataclasses.replace(env_cfg.termination, roll_limit=cfg.fall_tilt, pitch_limit=cfg.fall_tilt)
    settle = math.ceil(cfg.settle_s / sim.dt - 1e-6)
    measure = math.ceil(cfg.measure_s / sim.dt - 1e-6)
    log(f"mujoco {mujoco.__version__}: robot {robot.name!r}, {sim.total_mass:.3f} kg, "
        f"{1000 * sim.cfg.physics_dt:g} ms x {sim.cfg.substeps} substeps, action delay {sim.cfg.action_delay}; "
        f"policy {described}; {len(cfg.commands)} commands x {settle + measure} steps")
    results = []
    for command in cfg.commands:
        start = time.monotonic()
        result = run_command(sim, controller, tuple(command), settle_steps=settle, measure_steps=measure,
                             home_sphere=cfg.home_sphere, frame_height=env_cfg.commands.ee.frame_height,
                             termination=termination)
        results.append(result)
        log(f"command ({command[0]:.2f} m/s, {command[1]:+.2f} rad/s): v_x {result.v_x:+.3f}, yaw rate "
            f"{result.yaw:+.3f}, {'fell' if result.fell else 'stayed up'} ({time.monotonic() - start:.1f} s wall)")
    wall = time.monotonic() - started
    header = (f"Command following (MuJoCo {mujoco.__version__} C, sim-to-sim): {run_dir}; 1 world per "
              f"command, {cfg.settle_s} s settling, {cfg.measure_s} s measured, flat ground, randomization off, "
              f"EE goal {tuple(cfg.home_sphere)}; policy: {described}")
    return {"results": results, "table": commands_table(results), "header": header, "wall_s": wall,
            "model": {"total_mass": sim.total_mass, "dt": sim.dt}, "policy": described}


def write_results(result: dict[str, Any], out: Path, cfg: Any) -> Path:
    """Write ``commands.md`` (header and table) and ``commands.json`` (config, model, results with
    ``leg_action_change``) into ``out``; returns the table's path."""
    out.mkdir(parents=True, exist_ok=True)
    table = out / "commands.md"
    table.write_text(f"{result['header']}\n\n{result['table']}\n")
    (out / "commands.json").write_text(json.dumps(
        {"sim": "mujoco", "config": dataclasses.asdict(cfg), "model": result["model"], "policy": result["policy"],
         "wall_s": result["wall_s"], "results": [dataclasses.asdict(r) for r in result["results"]]}, indent=1))
    return table
