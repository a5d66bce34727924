"""The pick-up evaluation of the supplementary's Table 3, in simulation, for the policy and the legs + IK baseline.

Every trial of a system runs at once as one world of a batched env (points x trials worlds). A trial:

1. the env resets the world (the task's randomized start state: joint angles x U[0.8, 1.2], small base velocity,
   and, unless switched off, the task's dynamics randomization); the robot stands for ``settle_s`` with the EE goal
   at ``home_sphere`` and a zero velocity command;
2. the trial begins: the goal point (l, p, y) is turned into a fixed world point with the base pose of that moment
   (the object lies on the ground and does not follow the robot); the command moves from home to it over
   ``ramp_s`` (linear in (l, p, y), as the task's goal paths) and then stays on it, re-expressed every step in the
   goal frame of the current base pose;
3. the scripted gripper of :mod:`legged_manip.evaluate.trials` closes the fingers after the EE has stayed within
   ``gripper.tolerance`` of the point for ``gripper.dwell_s``; the trial succeeds when they are closed there, fails
   at ``gripper.time_limit_s`` or when the robot falls; TTC counts from the beginning of the trial.

Self-collisions come from the simulator's contacts (:meth:`WidowGo1Sim.bodies_touching`): any arm link with a
contact force against the trunk or a leg. Body names, joint slices and finger positions come from the env's robot
description (``env.robot``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import torch

from confcheck import ConfigError, Range, join
from legged_manip.envs.config import EnvCfg
from legged_manip.evaluate.baseline import IKBaseline, IKBaselineCfg
from legged_manip.evaluate.checks import check_config
from legged_manip.evaluate.drive import CommandDriver, evaluation_env_cfg
from legged_manip.evaluate.points import TABLE3_POINTS, GoalPoint
from legged_manip.evaluate.report import pickup_table, strength_table
from legged_manip.evaluate.trials import END_SUCCESS, GripperCfg, TrialTracker, check_gripper_for_robot
from legged_manip.progress import Progress, count
from legged_manip.robot import RobotDescription, arm_and_body_indices, get_robot

MEASURED_FINGER = 0
"""Column of the finger the gripper rule reads in the finger block of the joint vector: the first of
``robot.finger_joints``, whose slide ``finger_open`` and ``finger_closed`` give (the second one is mirrored)."""
SYSTEMS = ("policy", "ik")
"""The systems of the table: the unified policy and the legs + IK baseline."""


PICKUP_PATH = "pickup"
"""Name of a :class:`PickupCfg` in messages of fields without a flag (``pickup.gripper.closed_margin``)."""
PICKUP_FLAGS: dict[str, str] = {
    "trials": "--trials", "seed": "--seed", "device": "--device", "terrain": "--terrain",
    "gripper.time_limit_s": "--time-limit", "gripper.tolerance": "--tolerance", "gripper.dwell_s": "--dwell",
    "baseline.ik.tolerance": "--ik-tolerance",
}
"""Field path -> the flag of ``python -m legged_manip.evaluate pickup`` that sets it (messages name the flag)."""


@dataclass(kw_only=True, frozen=True)
class PickupCfg:
    """Settings of a pick-up evaluation."""

    trials: Annotated[int, Range(1, 100000, integer=True)] = 10
    """Trials per goal point (the supplementary: 10)."""
    seed: Annotated[int, Range(0, 2**63 - 1, integer=True)] = 0
    """``sim.seed`` of the evaluation env: the reset states and the dynamics randomization of every trial."""
    device: str = "cpu"
    """Simulation and policy device."""
    terrain: str = "flat"
    """``flat`` (a floor, as the paper's tests), ``rough`` (the task's training terrain) or ``reference`` (the
    authors' released field)."""
    randomize_dynamics: bool = True
    """Keep the task's randomization of friction, base mass and COM, payload and motor strength."""
    nominal: tuple[str, ...] = ()
    """Factors of ``DYNAMICS_FACTORS`` (``friction``, ``added_mass``, ``com_offset``, ``payload``,
    ``motor_strength``) held at their nominal value while the others stay randomized."""
    settle_s: Annotated[float, Range(0.0, 3600.0)] = 1.0
    """Standing time before a trial begins [s]."""
    ramp_s: Annotated[float, Range(0.0, 3600.0)] = 2.0
    """Time the command takes from ``home_sphere`` to the goal point [s] (the task's goal paths take 1-3 s)."""
    home_sphere: Annotated[tuple[float, float, float], Range(-math.pi, math.pi)] = (0.5, 0.35, 0.0)
    """EE goal while settling, (l, p, y) [m, rad, rad]: about where the EE is at the default arm pose."""
    fall_tilt: Annotated[float, Range(0.0, math.pi, low_open=True)] = 1.0
    """Roll or pitch [rad] at which the robot counts as fallen (ends the trial)."""
    gripper: GripperCfg = field(default_factory=GripperCfg)
    """The scripted gripper and the success rule."""
    baseline: IKBaselineCfg = field(default_factory=IKBaselineCfg)
    """The legs + IK baseline."""

    def __post_init__(self) -> None:
        """Check the declared bounds of the whole tree once (names: :data:`PICKUP_FLAGS`, else ``pickup.*``)."""
        check_config(self, PICKUP_PATH, PICKUP_FLAGS)


def check_pickup_for_robot(cfg: PickupCfg, robot: RobotDescription) -> None:
    """Check the fields of ``cfg`` whose range depends on the robot (``pickup.gripper.closed_margin``).

    Raises:
        ConfigError: naming the field, its allowed range and the robot.
    """
    check_gripper_for_robot(cfg.gripper, robot, join(PICKUP_PATH, "gripper"))


def trial_layout(points: Sequence[GoalPoint], trials: int) -> list[tuple[int, int]]:
    """(point index, trial index) of every world, point-major: world ``i * trials + k`` is trial k of point i."""
    return [(i, k) for i in range(len(points)) for k in range(trials)]


def ramp_fraction(step: int, ramp_steps: int) -> float:
    """How far along the home-to-goal ramp the command is after ``step`` control steps of the trial (0 to 1)."""
    return 1.0 if ramp_steps <= 0 else min(step / ramp_steps, 1.0)


def run_trials(env: Any, controller: Callable[[Any, torch.Tensor], torch.Tensor], points: Sequence[GoalPoint],
               cfg: PickupCfg, on_step: Callable[[bool, torch.Tensor], None] | None = None,
               log: Callable[[str], None] = print) -> tuple[TrialTracker, torch.Tensor]:
    """Run one system's trials in ``env`` (one world per trial, :func:`trial_layout`).

    Args:
        env: A ``WidowGo1Env`` built from :func:`evaluation_env_cfg` with ``len(points) * cfg.trials`` worlds (its
            robot description ``env.robot`` names the bodies and joints).
        controller: ``actions = controller(obs, goal_world)``, goal_world (N, 3) the commanded EE goal [m].
        points: The goal points.
        cfg: Evaluation settings.
        on_step: Called after every step of the trials with whether the command has reached the goal point and
            which trials (N,) bool were running during the step.
        log: Progress lines.

    Returns:
        ``(tracker, targets_world)``: the trials' outcomes and their world targets (N, 3).

    Raises:
        ConfigError: when a field of ``cfg`` is outside the robot's range (:func:`check_pickup_for_robot`).
    """
    n, dev, dt = env.num_envs, env.device, float(env.dt)
    layout = trial_layout(points, cfg.trials)
    if n != len(layout):
        raise ValueError(f"the env has {n} worlds, the trials need {len(layout)}")
    sim, robot = env.sim, env.robot
    check_pickup_for_robot(cfg, robot)
    driver = CommandDriver(env)
    arm_bodies, robot_bodies = arm_and_body_indices(sim.body_names, robot)
    home = torch.tensor(cfg.home_sphere, device=dev).expand(n, 3)
    target_sphere = torch.tensor([points[i].sphere for i, _ in layout], device=dev)  # (N, 3) in the goal frame
    zero_velocity = torch.zeros(2, device=dev)
    opening = torch.full((n,), robot.finger_open, device=dev)
    sim.set_finger_opening(opening)

    # Settle: stand with the home goal.
    obs = env.get_observations()
    fell_settling = torch.zeros(n, dtype=torch.bool, device=dev)
    settle_steps = math.ceil(cfg.settle_s / dt - 1e-6)
    with torch.inference_mode():
        for _ in range(settle_steps):
            driver.set_goal_sphere(home)
            driver.set_velocity(zero_velocity)
            obs, _, dones, _ = env.step(controller(obs, driver.sphere_to_world(home)))
            fell_settling |= dones
    if bool(fell_settling.any()):
        log(f"{int(fell_settling.sum())} world(s) fell while settling: their trials count as failed (fell)")

    # The trials: a fixed world target per world, the command ramped from home to it.
    from legged_manip import math_utils as mu

    targets_world = mu.goal_frame_to_world(mu.sphere_to_cart(target_sphere), sim.root_pos, driver.base_yaw(),
                                           driver.frame_height).clone()
    pair_names = [f"{sim.body_names[a]}-{sim.body_names[b]}" for a in arm_bodies for b in robot_bodies]
    tracker = TrialTracker(cfg.gripper, robot, n, dt, device=dev, contact_pair_names=pair_names)
    tracker.update_base(sim.root_pos[:, :2], driver.base_yaw(), tracker.running)
    ramp_steps = math.ceil(cfg.ramp_s / dt - 1e-6)
    progress = Progress("  trials", math.ceil(cfg.gripper.time_limit_s / dt - 1e-6) + 1, "step", at_most=True,
                        out=log)
    step = 0
    with torch.inference_mode():
        while not tracker.done:
            frac = ramp_fraction(step, ramp_steps)
            command = torch.lerp(home, driver.world_to_sphere(targets_world), frac)
            driver.set_goal_sphere(command)
            driver.set_velocity(zero_velocity)
            actions = controller(obs, driver.sphere_to_world(command))
            obs, _, dones, _ = env.step(actions)
            step += 1
            error = (sim.ee_pos() - targets_world).norm(dim=-1)
            finger = sim.joint_pos[:, robot.finger_slice][:, MEASURED_FINGER]
            pairs = sim.contact_pairs(arm_bodies, robot_bodies).flatten(1)
            collided = pairs.any(dim=-1)
            fell = dones | (fell_settling if step == 1 else torch.zeros_like(dones))
            running = tracker.running
            tracker.update_base(sim.root_pos[:, :2], driver.base_yaw(), running & ~fell)
            tracker.update_contact_pairs(pairs, running & ~fell)
            tracker.update_closest(error, actions[:, robot.arm_slice], mu.euler_xyz_from_quat(sim.root_quat)[1],
                                   running & ~fell)
            close = tracker.update(error, finger, collided, fell)
            if on_step is not None:
                on_step(frac >= 1.0, running & ~fell)
            sim.set_finger_opening(torch.where(close, torch.full_like(opening, robot.finger_closed), opening))
            if tracker.done:
                progress.total = step  # the last trial ended: the work is done
            progress.update(step, lambda step=step: (f"t = {step * dt:.1f} s: {int((~tracker.running).sum())} of "
                                           f"{count(n, 'trial')} ended, {int((tracker.end == END_SUCCESS).sum())} "
                                           "succeeded"))
    return tracker, targets_world


def trial_motor_strengths(motor_strength: torch.Tensor, robot: RobotDescription) -> list[dict[str, float]]:
    """Each world's motor-strength draw (N, actuated) as ``{joint name: factor}`` (3 decimals), for the trial records:
    which joints were weak in the trials that failed."""
    names = robot.actuated_joints
    return [{name: round(float(v), 3) for name, v in zip(names, row, strict=True)} for row in motor_strength.cpu()]


def policy_controller(policy: Callable[[Any], torch.Tensor]) -> Callable[[Any, torch.Tensor], torch.Tensor]:
    """A controller of :func:`run_trials` from a deployment-mode policy (the goal reaches it through obs)."""
    return lambda obs, goal_world: policy(obs)


def evaluate_system(system: str, env_cfg: EnvCfg, points: Sequence[GoalPoint], cfg: PickupCfg,
                    load_policy: Callable[[Any], Callable[[Any], torch.Tensor]] | None = None,
                    log: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Build the evaluation env, run every trial of ``system`` (``policy`` or ``ik``), return one record each.

    Args:
        system: ``policy`` (needs ``load_policy``) or ``ik``.
        env_cfg: The task's (or the run's) env config; :func:`evaluation_env_cfg` adapts it.
        points: The goal points.
        cfg: Evaluation settings.
        load_policy: ``policy = load_policy(env)`` for the ``policy`` system.
        log: Progress lines.

    Raises:
        ConfigError: for an unknown system or a field of ``cfg`` outside the range of the robot ``env_cfg.sim.robot``
            names (checked before the env is built).
    """
    from legged_manip.tasks.registry import make_env

    if system not in SYSTEMS:
        raise ConfigError(f"system {system!r} must be one of {list(SYSTEMS)}")
    layout = trial_layout(points, cfg.trials)
    eval_cfg = evaluation_env_cfg(
        env_cfg, num_envs=len(layout), device=cfg.device, seed=cfg.seed, terrain=cfg.terrain,
        randomize_dynamics=cfg.randomize_dynamics, nominal=cfg.nominal,
        episode_length_s=cfg.settle_s + cfg.gripper.time_limit_s + 1.0, fall_tilt=cfg.fall_tilt)
    check_pickup_for_robot(cfg, get_robot(eval_cfg.sim.robot))  # before anything is built
    started = time.monotonic()
    env = make_env(eval_cfg)
    ik_residual: torch.Tensor | None = None
    on_step = None
    if system == "policy":
        if load_policy is None:
            raise ValueError("the policy system needs load_policy")
        controller = policy_controller(load_policy(env))
    else:
        baseline = IKBaseline(env, cfg.baseline)
        controller = lambda obs, goal_world: baseline.act(goal_world)  # noqa: E731
        ik_residual = torch.full((env.num_envs,), math.inf, device=env.device)

        def on_step(on_point: bool, running: torch.Tensor) -> None:
            # The IK verdict: the smallest residual of the warm-started solver once its goal is the point itself
            if on_point:
                ik_residual.copy_(torch.where(running, torch.minimum(ik_residual, baseline.residual), ik_residual))

    log(f"{system}: {len(layout)} trials ({len(points)} points x {cfg.trials}) as {env.num_envs} worlds on "
        f"{env.device} (built in {time.monotonic() - started:.0f} s)")
    tracker, targets = run_trials(env, controller, points, cfg, on_step=on_step, log=log)
    ik_failed = None if ik_residual is None else ik_residual > cfg.baseline.ik.tolerance  # inf: no verdict
    strengths = trial_motor_strengths(env.randomization.motor_strength, env.robot)
    records = []
    for w, (outcome, (i, k)) in enumerate(zip(tracker.records(), layout, strict=True)):
        point = points[i]
        records.append({
            "system": system, "point_name": point.name, "difficulty": point.difficulty, "point": list(point.sphere),
            "trial": k, "world": w, "seed": cfg.seed,
            **outcome,
            "ik_failure": None if ik_failed is None or not math.isfinite(float(ik_residual[w]))
            else bool(ik_failed[w]),
            "ik_residual_m": None if ik_residual is None or not math.isfinite(float(ik_residual[w]))
            else round(float(ik_residual[w]), 5),
            "target_world": [round(float(v), 4) for v in targets[w]],
            "motor_strength": strengths[w],
        })
    struck = Counter(pair for r in records for pair in (r["collision_pairs"] or ()))
    if struck:
        log(f"{system}: self-collisions, trials per pair (arm link-body): "
            + ", ".join(f"{pair} {k}" for pair, k in struck.most_common(6)))
    log(f"{system}: done in {time.monotonic() - started:.0f} s")
    return records


def write_results(records: Sequence[dict[str, Any]], out_dir: Path, cfg: PickupCfg, header: str) -> tuple[Path, Path]:
    """Write ``trials.jsonl`` (one JSON line per trial), ``table.md``, ``config.json`` and, where the policy's trials
    carry their motor-strength draws, ``strengths.md`` (:func:`strength_table`) into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    trials_path = out_dir / "trials.jsonl"
    with open(trials_path, "w") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    table_path = out_dir / "table.md"
    table_path.write_text(f"{header}\n\n{pickup_table(records)}\n")
    (out_dir / "config.json").write_text(json.dumps(dataclasses.asdict(cfg), indent=2) + "\n")
    strengths = strength_table(records)
    if strengths:
        (out_dir / "strengths.md").write_text(
            f"{header}\n\nSuccesses of the policy's trials by each joint's motor-strength draw (the factor on its "
            f"action offset), in three equal slices of the drawn range:\n\n{strengths}\n")
    return trials_path, table_path


DEFAULT_POINTS = TABLE3_POINTS
"""The points evaluated without ``--points``."""
