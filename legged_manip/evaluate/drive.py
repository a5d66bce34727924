"""Drive a task env from outside: pinned EE goals and velocity commands, and the env config of an evaluation.

The task's own command generators are left in place but neutralised: velocity commands are never resampled
(their ranges are zero and their period longer than any episode) and EE goal paths are held forever, so the values
written here before each step are the ones the env uses in that step and shows in its observations.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import torch

from confcheck import ConfigError
from legged_manip import math_utils as mu
from legged_manip.envs.config import CurriculumCfg, EnvCfg, RandomizationCfg
from legged_manip.envs.rewards import standing_travel
from legged_manip.funcref import resolve_func
from legged_manip.sim.config import BACKENDS, CONTACT_PIPELINES, TERRAIN_KINDS

NEVER_S = 1.0e6
"""A resampling period longer than any episode [s]."""
HOLD_FOREVER_STEPS = 1.0e9
"""Hold time of a pinned EE goal path [policy steps]."""
TERRAINS = TERRAIN_KINDS
"""Ground of an evaluation: flat (a lab floor), the task's fractal terrain (rough) or the authors' released field
(reference: robots start on a rough strip just before a ledge down to flat ground)."""


DYNAMICS_FACTORS: tuple[str, ...] = tuple(
    f.name.removeprefix("randomize_") for f in dataclasses.fields(RandomizationCfg) if f.name.startswith("randomize_"))
"""The task's randomized dynamics factors, one per ``RandomizationCfg.randomize_<factor>`` switch (friction,
added_mass, com_offset, payload, motor_strength), each of which an evaluation can hold at its nominal value
(``nominal``)."""


def evaluation_env_cfg(env_cfg: EnvCfg, *, num_envs: int, device: str, seed: int, terrain: str = "flat",
                       randomize_dynamics: bool = True, nominal: Sequence[str] = (), episode_length_s: float = 30.0,
                       fall_tilt: float = 1.0, backend: str = "", roughness: float = 1.0,
                       terrain_seed: int | None = None, contact_pipeline: str = "") -> EnvCfg:
    """The task's env config turned into an evaluation's: ``num_envs`` worlds, no pushes, commands from outside
    (the EE goal's ``world_fixed_share`` off: the driver writes the goal in the current goal frame).

    Args:
        env_cfg: The task's (or the run's) env config.
        num_envs: Worlds.
        device: ``cpu`` or a CUDA device.
        seed: ``sim.seed`` (reset states and randomization).
        terrain: ``flat``, ``rough`` (the task's terrain settings at full roughness everywhere: a curriculum's
            rows and the curriculum itself are switched off) or ``reference`` (the authors' field with the task's
            noise settings).
        randomize_dynamics: Keep the task's friction, mass, payload and motor-strength randomization.
        nominal: Factors of :data:`DYNAMICS_FACTORS` held at their nominal value while the others stay randomized
            (e.g. ``("motor_strength",)``: every joint at full strength), to find which draw a policy fails on.
        episode_length_s: Episode limit [s]; longer than a trial, so time-outs never cut one short.
        fall_tilt: Roll or pitch [rad] at which the robot counts as fallen (the task's tilt rule, which ends
            training episodes at 0.2 rad on the side away from the goal, is relaxed to this).
        backend: Simulation backend, ``newton`` or ``mujoco`` (``--env.sim.backend``); empty: the run's.
        roughness: ``rough`` only: the share of the task's noise amplitude the ground has (1: the task's ground,
            0.5: every height halved), to see how rough a ground a policy still walks on.
        terrain_seed: ``rough`` or ``reference``: the seed of the ground's noise; None: the run's own
            (``sim.terrain.seed``, the field it trained on). Another seed is a ground the policy has never seen.
        contact_pipeline: Who finds the Newton backend's contacts, ``mujoco`` or ``newton``
            (``--env.sim.contact.pipeline``); empty: the run's.
    """
    if terrain not in TERRAINS:
        raise ConfigError(f"--terrain: {terrain!r} must be one of {list(TERRAINS)}")
    unknown = [f for f in nominal if f not in DYNAMICS_FACTORS]
    if unknown:
        raise ConfigError(f"--nominal: {unknown[0]!r} must be one of {list(DYNAMICS_FACTORS)}")
    if backend not in ("", *BACKENDS):
        raise ConfigError(f"--backend: {backend!r} must be one of {list(BACKENDS)}")
    if contact_pipeline not in ("", *CONTACT_PIPELINES):
        raise ConfigError(f"--contact-pipeline: {contact_pipeline!r} must be one of {list(CONTACT_PIPELINES)}")
    if not 0.0 < roughness <= 1.0:
        raise ConfigError(f"--roughness: {roughness!r} must be in (0, 1]")
    if roughness != 1.0 and terrain != "rough":
        raise ConfigError(f"--roughness: {roughness!r} applies to --terrain rough only (got {terrain!r})")
    if terrain_seed is not None and terrain == "flat":
        raise ConfigError(f"--terrain-seed: {terrain_seed!r} applies to --terrain rough or reference only (got "
                          f"{terrain!r})")
    ground = dataclasses.replace(env_cfg.sim.terrain, kind=terrain, levels=1,
                                 amplitude=env_cfg.sim.terrain.amplitude * roughness,
                                 seed=env_cfg.sim.terrain.seed if terrain_seed is None else terrain_seed)
    if contact_pipeline and (backend or env_cfg.sim.backend) != "newton":
        raise ConfigError(f"--contact-pipeline: {contact_pipeline!r} applies to the newton backend only (the MuJoCo C "
                          f"worlds always use MuJoCo's own detection); add --backend newton")
    contact = dataclasses.replace(env_cfg.sim.contact, pipeline=contact_pipeline or env_cfg.sim.contact.pipeline)
    sim = dataclasses.replace(env_cfg.sim, num_envs=num_envs, device=device, seed=seed, terrain=ground,
                              backend=backend or env_cfg.sim.backend, contact=contact)
    velocity = dataclasses.replace(env_cfg.commands.velocity, lin_vel_x_range=(0.0, 0.0),
                                   ang_vel_yaw_range=(0.0, 0.0), resampling_time=NEVER_S)
    # The driver writes the goal in the current goal frame every step (a world-fixed one re-expressed there).
    ee = dataclasses.replace(env_cfg.commands.ee, world_fixed_share=0.0)
    commands = dataclasses.replace(env_cfg.commands, velocity=velocity, ee=ee)
    # Each world keeps its draw for the evaluation (a trial's recorded strengths are the ones it ran with).
    randomization = dataclasses.replace(env_cfg.randomization, push_robots=False, motor_strength_per_reset=False)
    held = DYNAMICS_FACTORS if not randomize_dynamics else tuple(nominal)
    randomization = dataclasses.replace(randomization, **{f"randomize_{f}": False for f in held})
    termination = dataclasses.replace(env_cfg.termination, episode_length_s=episode_length_s,
                                      roll_limit=fall_tilt, pitch_limit=fall_tilt)
    # Without goals held in the world the travel term has no anchor (the env refuses it); the trials read no reward.
    rewards = env_cfg.rewards
    for name, term in env_cfg.rewards.terms.items():
        if resolve_func(term.func) is standing_travel and term.weight != 0.0:
            rewards = rewards.replace_term(name, weight=0.0)
    return dataclasses.replace(env_cfg, sim=sim, commands=commands, randomization=randomization,
                               termination=termination, curriculum=CurriculumCfg(), rewards=rewards)


class CommandDriver:
    """Writes the EE goal and the velocity command of every world of a ``WidowGo1Env`` before its next step."""

    def __init__(self, env: Any) -> None:
        """Bind to ``env``; its goal frame height comes from its config."""
        self.env = env
        self.frame_height = env.cfg.commands.ee.frame_height

    def base_yaw(self) -> torch.Tensor:
        """(N,) measured base yaw [rad]."""
        return mu.euler_xyz_from_quat(self.env.sim.root_quat)[2]

    def world_to_sphere(self, p_world: torch.Tensor) -> torch.Tensor:
        """World points (N, 3) [m] as (l, p, y) in the goal frame of the current base pose (N, 3)."""
        sim = self.env.sim
        return mu.cart_to_sphere(mu.world_to_goal_frame(p_world, sim.root_pos, self.base_yaw(), self.frame_height))

    def sphere_to_world(self, sphere: torch.Tensor) -> torch.Tensor:
        """Goal-frame (l, p, y) (N, 3) of the current base pose as world points (N, 3) [m]."""
        sim = self.env.sim
        return mu.goal_frame_to_world(mu.sphere_to_cart(sphere), sim.root_pos, self.base_yaw(), self.frame_height)

    def set_goal_sphere(self, sphere: torch.Tensor) -> None:
        """Pin the EE goal of every world to ``sphere`` (N, 3) as (l, p, y) for the next step."""
        goal = self.env.ee_goal
        sphere = sphere.to(goal.current_sphere)
        for state in (goal.start_sphere, goal.end_sphere, goal.current_sphere):
            state.copy_(sphere)
        goal.timer.zero_()
        goal.hold_steps.fill_(HOLD_FOREVER_STEPS)

    def set_goal_world(self, p_world: torch.Tensor) -> torch.Tensor:
        """Pin the EE goal to world points ``p_world`` (N, 3) [m]; returns the goal as (l, p, y) (N, 3)."""
        sphere = self.world_to_sphere(p_world)
        self.set_goal_sphere(sphere)
        return sphere

    def set_velocity(self, command: torch.Tensor) -> None:
        """Set the velocity command (N, 2) or (2,) as (v_x [m/s], yaw rate [rad/s]) of every world."""
        self.env.vel_commands.copy_(command.to(self.env.vel_commands).expand_as(self.env.vel_commands))
