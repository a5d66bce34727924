"""The whole-body task of the paper on the Newton simulation core, as an rsl-rl ``VecEnv``.

One policy step, in the order of the authors' code (reference_impl section 10):

1. delay the policy's actions (2 steps), turn them into joint targets, run 4 physics substeps of PD;
2. read the state, advance the EE goal, resample due velocity commands, push the robots when due;
3. check terminations (height, counter-productive tilt, time-out, non-finite state);
4. compute the two reward streams (manip, loco) and accumulate the episode metrics;
5. reset the finished envs; assemble the observations (policy, privileged, history, critic).

Every step returns fresh observation tensors (rsl-rl keeps a reference across ``step``).
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict

from confcheck import ConfigError
from legged_manip import math_utils as mu
from legged_manip.envs import commands as cmd
from legged_manip.envs import terminations as term
from legged_manip.envs.config import FIELD_EDGE_MARGIN, EnvCfg
from legged_manip.envs.curriculum import initial_levels, update_levels
from legged_manip.envs.observations import (
    EE_ERROR_GROUP,
    HEIGHT_SCAN_DIM,
    HEIGHT_SCAN_GROUP,
    OBS_CLAMP,
    HistoryBuffer,
    actor_extra_blocks,
    compute_policy_obs,
    height_scan,
    height_scan_points,
    obs_layouts,
)
from legged_manip.envs.randomization import privileged_obs, push_velocities, sample_randomization
from legged_manip.envs.rewards import (
    GROUND_CONTACT_FORCE,
    RewardLogger,
    RewardState,
    arm_self_contact,
    body_ground_contact,
    build_reward_terms,
    compute_rewards,
    joint_slices,
    penalty_scale,
    standing_travel,
)
from legged_manip.envs.symmetry import TaskMirror
from legged_manip.robot import RobotDescription, arm_and_body_indices
from legged_manip.sim.backends import build_sim
from legged_manip.sim.terrain import level_centre_y

try:  # rsl-rl's abstract interface; the env works without it (e.g. for scripted evaluation)
    from rsl_rl.env import VecEnv
except ImportError:  # pragma: no cover
    VecEnv = object  # type: ignore[assignment,misc]

SPAWN_MARGIN = 6.0
"""Robots spawn at least this far [m] from the terrain edge."""
CRITIC_VELOCITY_DIM = 3
"""Width of the base velocity the critic's input ends with under ``EnvCfg.critic_base_velocity`` (v_x, v_y, v_z in
the base frame)."""


class WidowGo1Env(VecEnv):
    """Batched whole-body task of a legged manipulator (by default the Go1 + WidowX 250s): velocity commands for the
    legs, EE goals for the arm."""

    def __init__(self, cfg: EnvCfg, robot: RobotDescription | None = None) -> None:
        """Build the simulation of ``robot`` (default: the one ``cfg.sim.robot`` names), sample the per-env
        randomization, and reset every env. Raises ConfigError when the task left the action scales unset, or when a
        term reads the travel from goals held in the world and no goal is held there (``standing_travel`` with
        ``commands.ee.world_fixed_share`` 0), before the simulation starts."""
        for name in ("leg_delta_range", "arm_delta_range"):
            if not getattr(cfg.control, name):
                raise ConfigError(f"--env.control.{name.replace('_', '-')}: not set; a task factory sets one action "
                                  f"scale per joint of its robot (legged_manip.tasks.widow_go1)")
        reward_terms = build_reward_terms(cfg.rewards)
        travel_terms = [t.name for t in reward_terms if t.func is standing_travel]
        if travel_terms and cfg.commands.ee.world_fixed_share == 0.0:
            raise ConfigError(f"--env.commands.ee.world-fixed-share: 0 (no EE goal held in the world), but the reward "
                              f"term(s) {travel_terms} charge the travel from where such a goal was set; set the "
                              f"share in (0, 1] or the term's weight to 0")
        self.cfg = cfg
        self.sim = build_sim(cfg.sim, robot)
        self.robot = self.sim.robot
        """The robot description (the simulator's)."""
        self.obs_layouts = obs_layouts(self.robot)
        """The layouts of s_t and e_t of this robot."""
        self._joint_slices = joint_slices(self.robot)
        self.device = self.sim.device
        self.num_envs = cfg.sim.num_envs
        self.num_actions = self.robot.num_actuated
        self.max_episode_length = cfg.max_episode_length
        self.dt = cfg.policy_dt
        n, dev = self.num_envs, self.device
        self.generator = torch.Generator(device=dev).manual_seed(cfg.sim.seed)
        self._episode_length = torch.zeros(n, dtype=torch.long, device=dev)
        self.common_step_counter = 0
        """Policy steps since construction (drives the periodic pushes, as in the reference, and the penalty ramp)."""
        self.penalty_factor = penalty_scale(0, cfg.rewards.penalty_ramp_steps)
        """Factor on the negative-weight reward terms at the last step (``rewards.penalty_ramp_steps``)."""

        # Randomization: sampled once per env, fixed for the run (reference code; motor strength optionally anew at
        # every reset, ``randomization.motor_strength_per_reset``); e_t reports it.
        self.randomization = sample_randomization(cfg.randomization, n, self.num_actions, self.generator, dev,
                                                  nominal_friction=cfg.sim.terrain.friction)
        self.sim.set_friction(self.randomization.friction)
        self.sim.set_body_randomization(self.randomization.added_mass, self.randomization.com_offset,
                                        self.randomization.payload)
        self.privileged = privileged_obs(self.randomization, self.obs_layouts.privileged)

        # Actions: scale, delay line (index 0 is the newest), last undelayed action.
        self.action_scale = torch.tensor(cfg.control.action_scale, device=dev)
        self.default_q = self.sim.default_q
        fingers = self.sim.pd.finger_opening
        self.default_joint_pos = torch.cat(
            (self.default_q, torch.tensor([fingers, -fingers], device=dev)))
        self._delay = cfg.control.action_delay
        self.action_buffer = torch.zeros(self._delay + 1, n, self.num_actions, device=dev)
        self.last_actions = torch.zeros(n, self.num_actions, device=dev)
        self.previous_actions = torch.zeros(n, self.num_actions, device=dev)
        """The policy's actions of the step before the last (zero after a reset)."""
        self.applied_actions = torch.zeros(n, self.num_actions, device=dev)
        legs = self.sim.robot.num_legs
        self._air_time = torch.zeros(n, legs, device=dev)
        """(N, 4) time since each foot last had support contact [s] (0 while in contact)."""
        self._air_time_landed = torch.zeros(n, legs, device=dev)
        """(N, 4) flight time of the feet that touched down at the last step [s], else 0 (the ``feet_air_time``
        reward term's input)."""
        self._foot_contact_before = torch.ones(n, legs, dtype=torch.bool, device=dev)
        """(N, 4) support contact of each foot after the step before."""

        # Commands.
        self.vel_commands = torch.zeros(n, cmd.VEL_CMD_DIM, device=dev)
        self._vel_resample_steps = cfg.seconds_to_steps(cfg.commands.velocity.resampling_time)
        self.ee_goal = cmd.EEGoalCommand(cfg.commands.ee, n, self.dt, self.generator, dev)
        self._goal_anchor_pos = torch.zeros(n, 3, device=dev)
        """(N, 3) base position of each env's frozen goal frame (``commands.ee.world_fixed_share``)."""
        self._goal_anchor_yaw = torch.zeros(n, device=dev)
        """(N,) base yaw of each env's frozen goal frame [rad]."""
        self.goal_world_fixed = torch.zeros(n, dtype=torch.bool, device=dev)
        """(N,) envs whose goal stays fixed in the world while their velocity command is zero (drawn at reset)."""
        self._push_steps = cfg.seconds_to_steps(cfg.randomization.push_interval_s)

        # Observations, rewards, bookkeeping.
        policy_dim, privileged_dim = self.obs_layouts.policy.dim, self.obs_layouts.privileged.dim
        self.history = HistoryBuffer(n, cfg.history_length, policy_dim, dev)
        self.reward_terms = reward_terms
        self.reward_logger = RewardLogger(self.reward_terms, n, dev)
        self._self_contact_bodies = (arm_and_body_indices(self.sim.body_names, self.robot)
                                     if any(t.func is arm_self_contact for t in self.reward_terms) else None)
        """Per-world (arm link, trunk and leg) body indices when a reward term reads self-contacts, else None (the
        contact query costs a pass over each world's contacts a step)."""
        self._ground_contact_bodies = (arm_and_body_indices(self.sim.body_names, self.robot)[1]
                                       if any(t.func is body_ground_contact for t in self.reward_terms) else None)
        """Per-world trunk and leg body indices when a reward term reads their ground contacts, else None."""
        self.nonfinite_resets = torch.zeros((), dtype=torch.long, device=dev)
        """Envs reset because their state turned non-finite, since construction."""
        self._scan_points = height_scan_points().to(dev)
        """(P, 2) height-scan offsets in the base's yaw frame (``critic_height_scan``)."""
        # Spaces (gymnasium), from the named layouts.
        box = lambda *shape: gym.spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)  # noqa: E731
        spaces = {
            "policy": box(policy_dim), "privileged": box(privileged_dim),
            "history": box(cfg.history_length, policy_dim),
            "critic": box(sum(width for _, width in self.critic_blocks)),
        }
        for name, width in self.actor_extra_blocks:
            spaces[name] = box(width)
        self.observation_space = gym.spaces.Dict(spaces)
        """Per-env observation space of each group (the batch dimension is not included)."""
        clip = cfg.control.action_clip
        self.action_space = gym.spaces.Box(-clip, clip, shape=(self.num_actions,), dtype=np.float32)
        """Per-env action space: 18 values in policy order (legs FR, FL, RR, RL, then the arm)."""
        self.episode_log_interval = 40
        """Policy steps between episode-statistics entries in ``extras["log"]`` (train sets the rollout length)."""
        self.step_info: dict = {}
        """This step's per-env details (for diagnostics): ``contributions`` (term -> (N,) share of its stream),
        ``streams`` (N, 2), ``causes`` (cause -> (N,) bool, one cause per finished env: nonfinite, height, tilt,
        time_out), ``roll_tilt`` / ``pitch_tilt`` (N,) bool and ``base_height`` (N,) [m]."""
        self.reset_counts = {"height": torch.zeros((), dtype=torch.long, device=dev),
                             "tilt": torch.zeros((), dtype=torch.long, device=dev),
                             "time_out": torch.zeros((), dtype=torch.long, device=dev)}

        feet = torch.tensor(self.robot.nominal_feet_xy, device=dev)
        self._nominal_feet_xy = torch.cat((torch.zeros(1, 2, device=dev), feet), dim=0)  # (5, 2)
        # Robots spawn anywhere on a heightfield at least SPAWN_MARGIN from its edge (flat ground: at the origin); on
        # the reference field, x in the band reset.ledge_distance_range before its ledge (the authors' env origins)
        terrain = cfg.sim.terrain
        self._on_heightfield = terrain.kind != "flat"
        hx, hy = self.sim.terrain.half_extent if self._on_heightfield else (0.0, 0.0)
        sx = max(hx - SPAWN_MARGIN, 0.0)
        near, far = cfg.reset.ledge_distance_range
        self._spawn_x_range = ((terrain.ledge_x() - far, terrain.ledge_x() - near) if terrain.kind == "reference"
                               else (-sx, sx))
        """(min, max) world x [m] of the env origins (the reset's xy perturbation comes on top)."""
        self._spawn_y_half_span = max(hy - SPAWN_MARGIN, 0.0)
        """Env origins lie in [-this, this] along world y [m] (unless the curriculum picks the row)."""

        # Terrain curriculum: the row (level) of each env, and this episode's walked and commanded forward distance.
        self.num_levels = terrain.levels
        self.terrain_levels = (initial_levels(n, cfg.curriculum, self.generator, dev) if cfg.curriculum.enabled
                               else torch.zeros(n, dtype=torch.long, device=dev))
        """(N,) long, each env's curriculum row (0: the flattest); all 0 without a curriculum."""
        self._walked = torch.zeros(n, device=dev)
        self._commanded = torch.zeros(n, device=dev)
        self._level_centre_y = torch.tensor([level_centre_y(terrain, k) for k in range(terrain.levels)], device=dev)
        # Spawn on a row's plateau, at least SPAWN_MARGIN / 4 from the field's y edges
        self._level_half_span = 0.5 * max(terrain.band_width() - terrain.level_blend, 0.0)
        self._spawn_y_limit = max(hy - 0.25 * SPAWN_MARGIN, 0.0)
        self.reset()

    # ------------------------------------------------------------------------------------------------------------
    # rsl-rl VecEnv interface
    # ------------------------------------------------------------------------------------------------------------
    @property
    def episode_length_buf(self) -> torch.Tensor:
        """(N,) policy steps since each env's last reset (rsl-rl may overwrite it for random start lengths)."""
        return self._episode_length

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        self._episode_length.copy_(value.to(self._episode_length))

    @functools.cached_property
    def mirror(self) -> TaskMirror:
        """The left-right mirror of this env's observation groups and actions (the learner's mirror loss).

        Raises:
            ValueError: the robot declares no mirror.
        """
        return TaskMirror(self.robot, self.obs_layouts.policy, self.obs_layouts.privileged, self.critic_blocks,
                          self.default_joint_pos, self.device)

    @property
    def actor_extra_blocks(self) -> tuple[tuple[str, int], ...]:
        """The groups the actor reads after s_t, ``(name, width)`` in its order: ``ee_error``
        (``policy_ee_error``), then ``height_scan`` (``policy_height_scan``), each when on."""
        return actor_extra_blocks(self.cfg)

    @property
    def critic_blocks(self) -> tuple[tuple[str, int], ...]:
        """The critic input's blocks ``(name, width)`` in order: s_t's, e_t's, then the base velocity
        (``critic_base_velocity``) and the height scan (``critic_height_scan``) when on."""
        blocks = self.obs_layouts.policy.blocks + self.obs_layouts.privileged.blocks
        if self.cfg.critic_base_velocity:
            blocks += (("base_lin_vel", CRITIC_VELOCITY_DIM),)
        if self.cfg.critic_height_scan:
            blocks += (("height_scan", HEIGHT_SCAN_DIM),)
        return blocks

    def get_observations(self) -> TensorDict:
        """The observations of the current step (no reset, no stepping)."""
        return self._obs

    def reset(self) -> tuple[TensorDict, dict]:
        """Reset every env and return the observations (rsl-rl does not call this; the constructor does)."""
        all_envs = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        self._reset(all_envs, resample_commands=all_envs)
        self._obs = self._observations()
        return self._obs, {}

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        """Apply ``actions`` (N, 18) for one policy step; returns (obs, reward (N,), dones (N,), extras)."""
        cfg = self.cfg
        actions = actions.to(self.device).clamp(-cfg.control.action_clip, cfg.control.action_clip)
        # Replace non-finite actions by zero so one bad env cannot poison the simulation of the others.
        actions = torch.nan_to_num(actions, nan=0.0, posinf=0.0, neginf=0.0)

        # Delay the actions and turn them into joint targets.
        self.action_buffer = torch.roll(self.action_buffer, 1, dims=0)
        self.action_buffer[0] = actions
        self.applied_actions = self.action_buffer[self._delay].clone()
        self.previous_actions = self.last_actions
        self.last_actions = actions.clone()
        self.sim.q_target.copy_(self.default_q + self.action_scale * self.applied_actions
                                * self.randomization.motor_strength)
        self.sim.step()
        self._episode_length += 1
        self.common_step_counter += 1
        self._update_air_time()

        # Commands: EE goal, due velocity resampling, periodic pushes.
        self.ee_goal.step()
        due = cmd.velocity_resample_due(self._episode_length, self._vel_resample_steps)
        self.vel_commands.copy_(cmd.resample_velocity_commands(self.vel_commands, due, cfg.commands.velocity,
                                                               self.generator))
        if cfg.randomization.push_robots and self.common_step_counter % self._push_steps == 0:
            self._push()

        # Terminations.
        state = self._state()
        if cfg.commands.ee.world_fixed_share > 0.0:
            self._hold_goals_in_world(state["yaw"])
        nonfinite = term.nonfinite_mask(self.sim.root_pos, self.sim.root_quat, self.sim.joint_pos,
                                        self.sim.joint_vel, self.sim.root_lin_vel_w)
        height = term.height_terminated(state["base_height"], cfg.termination)
        roll_bad, pitch_bad = term.tilt_components(state["tilt_roll"], state["tilt_pitch"],
                                                   self.ee_goal.current_sphere, cfg.termination)
        tilt = roll_bad | pitch_bad
        out_of_bounds = ~self.sim.terrain.in_bounds(self.sim.root_pos[:, :2], margin=FIELD_EDGE_MARGIN) \
            if self._on_heightfield else torch.zeros_like(height)
        time_outs = term.time_out(self._episode_length, self.max_episode_length) | out_of_bounds
        terminated = (height | tilt) & ~nonfinite
        dones = terminated | time_outs | nonfinite
        self._walked += state["lin_vel_b"][:, 0] * self.dt
        self._commanded += self.vel_commands[:, cmd.VEL_CMD_LIN_X].abs() * self.dt

        # Rewards (zero for non-finite envs, which are reset without a learning signal from garbage).
        reward_state = self._reward_state(state)
        self.penalty_factor = penalty_scale(self.common_step_counter, cfg.rewards.penalty_ramp_steps)
        streams, contributions = compute_rewards(reward_state, self.reward_terms, cfg.rewards.divisor,
                                                 cfg.rewards.positive_streams,
                                                 penalty_factor=self.penalty_factor)
        streams = torch.where(nonfinite.unsqueeze(-1), torch.zeros_like(streams), torch.nan_to_num(streams))
        self.reward_logger.add(reward_state, streams, contributions)

        # Episode statistics of the finished envs, then reset them.
        extras: dict = {"time_outs": time_outs & ~nonfinite, "reward_streams": streams, "log": {}}
        self.reset_counts["height"] += height.sum()
        self.reset_counts["tilt"] += tilt.sum()
        self.reset_counts["time_out"] += time_outs.sum()
        self.nonfinite_resets += nonfinite.sum()
        # Why each finished episode ended, one cause per episode (precedence: non-finite, height, tilt, time-out)
        causes = {"nonfinite": nonfinite, "height": height & ~nonfinite, "tilt": tilt & ~height & ~nonfinite}
        causes["time_out"] = dones & ~(causes["nonfinite"] | causes["height"] | causes["tilt"])
        self.step_info = {"contributions": contributions, "streams": streams, "causes": causes,
                          "roll_tilt": roll_bad & ~nonfinite, "pitch_tilt": pitch_bad & ~nonfinite,
                          "base_height": state["base_height"]}
        if cfg.curriculum.enabled:
            self.terrain_levels = update_levels(self.terrain_levels, dones & ~nonfinite, terminated, self._walked,
                                                self._commanded, cfg.curriculum, self.num_levels)
        extras["log"] = self._episode_log(dones)
        self._reset(dones, resample_commands=cmd.reset_resample_mask(dones, time_outs | nonfinite))
        self._obs = self._observations()
        return self._obs, streams.sum(-1), dones, extras

    # ------------------------------------------------------------------------------------------------------------
    # Internals
    # ------------------------------------------------------------------------------------------------------------
    def _state(self) -> dict[str, torch.Tensor]:
        """Derived base quantities of the current sim state."""
        sim = self.sim
        quat = sim.root_quat
        roll, pitch, yaw = mu.euler_xyz_from_quat(quat)
        feet = sim.foot_pos()
        feet_xy = feet[..., :2]
        foot_ground = sim.terrain_height(feet_xy)
        out = {
            "quat": quat, "roll": roll, "pitch": pitch, "yaw": yaw,
            "lin_vel_b": mu.quat_rotate_inverse(quat, sim.root_lin_vel_w),
            "ang_vel_b": mu.quat_rotate_inverse(quat, sim.root_ang_vel_w),
            "base_height": sim.root_pos[:, 2] - foot_ground.mean(-1),
            "tilt_roll": roll, "tilt_pitch": pitch,
            "foot_clearance": feet[..., 2] - foot_ground - self.robot.foot_radius,
        }
        if self.cfg.termination.tilt_reference == "ground" and self._on_heightfield:
            rel = feet_xy - sim.root_pos[:, None, :2]
            c, s = torch.cos(yaw).unsqueeze(-1), torch.sin(yaw).unsqueeze(-1)
            ground_roll, ground_pitch = term.ground_slope(foot_ground, c * rel[..., 0] + s * rel[..., 1],
                                                          c * rel[..., 1] - s * rel[..., 0])
            out["tilt_roll"], out["tilt_pitch"] = roll - ground_roll, pitch - ground_pitch
        return out

    def _hold_goals_in_world(self, yaw: torch.Tensor) -> None:
        """Re-express the goals of the world-fixed envs standing still in their current goal frame.

        An env's goal frame freezes (its anchor stops following the base) while the env is world-fixed and its
        velocity command is zero; the goal path, drawn in the goal frame as usual, then lives in the frozen frame,
        and the goal the policy sees is that world point in the base's current frame. The other envs' anchors
        follow their base, so a frame freezes where the zero command finds the robot. ``yaw``: the base yaw (N,)."""
        held = self.goal_world_fixed & cmd.is_zero_command(self.vel_commands)
        self._goal_anchor_pos.copy_(torch.where(held.unsqueeze(-1), self._goal_anchor_pos, self.sim.root_pos))
        self._goal_anchor_yaw.copy_(torch.where(held, self._goal_anchor_yaw, yaw))
        moved = cmd.hold_goal_in_world(self.ee_goal.current_sphere, self._goal_anchor_pos, self._goal_anchor_yaw,
                                       self.sim.root_pos, yaw, self.cfg.commands.ee.frame_height)
        self.ee_goal.current_sphere.copy_(torch.where(held.unsqueeze(-1), moved, self.ee_goal.current_sphere))

    def ee_sphere(self, yaw: torch.Tensor) -> torch.Tensor:
        """EE position in the goal frame (base xy, fixed world height, base yaw only), spherical (N, 3)."""
        local = mu.world_to_goal_frame(self.sim.ee_pos(), self.sim.root_pos, yaw, self.cfg.commands.ee.frame_height)
        return mu.cart_to_sphere(local)

    def ee_goal_world(self) -> torch.Tensor:
        """Current EE goal in the world frame (N, 3) [m]."""
        _, _, yaw = mu.euler_xyz_from_quat(self.sim.root_quat)
        return mu.goal_frame_to_world(self.ee_goal.current_cart(), self.sim.root_pos, yaw,
                                      self.cfg.commands.ee.frame_height)

    def _update_air_time(self) -> None:
        """Advance every foot's time in the air by one policy step; a foot in support contact
        (``sim.foot_contact()``) ends its flight: its flight time goes to ``_air_time_landed`` (0 for the others) and
        its clock restarts."""
        contact = self.sim.foot_contact()
        self._air_time += self.dt
        landed = contact & ~self._foot_contact_before
        self._air_time_landed = torch.where(landed, self._air_time, torch.zeros_like(self._air_time))
        self._air_time.masked_fill_(contact, 0.0)
        self._foot_contact_before = contact

    def _reward_state(self, state: dict[str, torch.Tensor]) -> RewardState:
        sim = self.sim
        forces_local = mu.quat_rotate_inverse(sim.foot_quat(), sim.foot_forces)
        return RewardState(
            base_lin_vel_b=state["lin_vel_b"], base_ang_vel_b=state["ang_vel_b"], vel_commands=self.vel_commands,
            torques=sim.torques, joint_vel=sim.joint_vel[:, : self.num_actions], actions=self.applied_actions,
            policy_actions=self.last_actions, previous_policy_actions=self.previous_actions,
            foot_force_z=forces_local[..., 2], foot_sensor_z=sim.foot_sensor_forces[..., 2],
            foot_air_time_landed=self._air_time_landed, foot_contact=self._foot_contact_before,
            ee_sphere=self.ee_sphere(state["yaw"]),
            ee_goal_sphere=self.ee_goal.current_sphere, joints=self._joint_slices,
            arm_self_contact=(None if self._self_contact_bodies is None
                              else sim.bodies_touching(*self._self_contact_bodies)),
            foot_clearance=state["foot_clearance"],
            body_ground_contact=(None if self._ground_contact_bodies is None
                                 else sim.ground_touches(GROUND_CONTACT_FORCE)[:, self._ground_contact_bodies]
                                 .sum(dim=-1).float()),
            goal_anchor_travel=(None if self.cfg.commands.ee.world_fixed_share == 0.0 else
                                torch.linalg.vector_norm(sim.root_pos[:, :2] - self._goal_anchor_pos[:, :2], dim=-1)),
        )

    @property
    def episode_sums(self) -> dict[str, torch.Tensor]:
        """(N,) sums over each env's episode up to this step, taken before finished envs are zeroed: the velocity
        error, the Cartesian EE error [m] and the step count (for scripted evaluation, e.g. ``play``)."""
        return self.reward_logger.episode_sums

    def _episode_log(self, dones: torch.Tensor) -> dict[str, torch.Tensor]:
        """Add the episodes that finished this step to the reward logger; every ``episode_log_interval`` steps,
        its means over them.

        No host sync: the sums stay on the device, and the emission step is decided by a Python counter. With the
        interval equal to the rollout length, each training iteration logs the exact mean over the episodes that
        finished in it (``Metrics/num_episodes`` says how many; the means read 0 when none did).
        """
        causes = {f"Termination/{cause}": mask for cause, mask in self.step_info.get("causes", {}).items()}
        self.reward_logger.end_episodes(dones, causes)
        if self.common_step_counter % self.episode_log_interval != 0:
            return {}
        log = self.reward_logger.summary()
        log["Metrics/nonfinite_resets"] = self.nonfinite_resets.float()
        if self.cfg.curriculum.enabled:
            log["Curriculum/mean_level"] = self.terrain_levels.float().mean()
            log["Curriculum/top_level_share"] = (self.terrain_levels == self.num_levels - 1).float().mean()
        return log

    def _push(self) -> None:
        """Set the base's horizontal velocity of every env to a random value (stronger for standing commands)."""
        zero = cmd.is_zero_command(self.vel_commands)
        vxy = push_velocities(self.cfg.randomization, self.num_envs, zero, self.generator)
        self.sim.set_root_velocity_xy(vxy)

    def _reset(self, mask: torch.Tensor, resample_commands: torch.Tensor) -> None:
        """Reset the envs in ``mask``: pose, joints, buffers, goals; new velocity commands where asked."""
        cfg, n, dev, g = self.cfg, self.num_envs, self.device, self.generator
        rc = cfg.reset
        # Root: a random spot on the terrain, ``reset.base_height`` above the ground there, identity orientation
        # (reference: yaw 0), small velocity.
        # All spawn_tries candidate spots of every env are drawn at once (no host sync, one pass of kernels); each
        # env takes its first spot whose ground under the base and the four feet spans at most
        # max_footprint_spread, else its last.
        (x0, x1), sy = self._spawn_x_range, self._spawn_y_half_span
        tries = rc.spawn_tries if x1 > x0 else 1
        cand = mu.sample_uniform((x0, -sy), (x1, sy), (tries, n, 2), g, dev)
        if cfg.curriculum.enabled:  # y on the plateau of the env's row
            row_y = self._level_centre_y[self.terrain_levels]
            offset = mu.sample_uniform(-self._level_half_span, self._level_half_span, (tries, n), g, dev)
            cand[..., 1] = (row_y + offset).clamp(-self._spawn_y_limit, self._spawn_y_limit)
        cand = cand + mu.sample_uniform(*rc.xy_perturb_range, (tries, n, 2), g, dev)
        cand_ground = self.sim.terrain_height(cand.unsqueeze(2) + self._nominal_feet_xy)  # (tries, n, 5), yaw 0
        level = cand_ground.amax(-1) - cand_ground.amin(-1) <= rc.max_footprint_spread  # (tries, n)
        level[-1] = True  # the last draw is kept when none is level
        pick = level.to(torch.uint8).argmax(0)  # first level draw of each env
        xy = cand.gather(0, pick.view(1, n, 1).expand(1, n, 2)).squeeze(0)
        ground = cand_ground.gather(0, pick.view(1, n, 1).expand(1, n, cand_ground.shape[-1])).squeeze(0)
        pose = torch.zeros(n, 7, device=dev)
        pose[:, :2] = xy
        pose[:, 2] = ground.amax(-1) + rc.base_height
        pose[:, 6] = 1.0
        root_vel = mu.sample_uniform(*rc.root_vel_range, (n, 6), g, dev)
        q = self.default_joint_pos.repeat(n, 1)
        na = self.num_actions
        q[:, :na] *= mu.sample_uniform(*rc.joint_pos_scale_range, (n, na), g, dev)
        qd = torch.zeros(n, self.robot.num_joints, device=dev)
        self.sim.reset_worlds(mask, pose, root_vel, q, qd)
        self.sim.q_target.copy_(torch.where(mask.unsqueeze(-1), self.default_q, self.sim.q_target))

        # Buffers.
        self._episode_length.masked_fill_(mask, 0)
        self._air_time.masked_fill_(mask.unsqueeze(-1), 0.0)
        self._air_time_landed.masked_fill_(mask.unsqueeze(-1), 0.0)
        self._foot_contact_before.masked_fill_(mask.unsqueeze(-1), True)  # a reset robot stands on its feet
        self._walked.masked_fill_(mask, 0.0)
        self._commanded.masked_fill_(mask, 0.0)
        self.action_buffer.masked_fill_(mask.view(1, -1, 1), 0.0)
        self.last_actions.masked_fill_(mask.unsqueeze(-1), 0.0)
        self.previous_actions.masked_fill_(mask.unsqueeze(-1), 0.0)
        self.applied_actions.masked_fill_(mask.unsqueeze(-1), 0.0)
        self.history.reset(mask)
        self.ee_goal.reset(mask)
        self.vel_commands.copy_(cmd.resample_velocity_commands(self.vel_commands, mask & resample_commands,
                                                               cfg.commands.velocity, g))
        share = cfg.commands.ee.world_fixed_share
        if share > 0.0:  # drawn only then: the default's random stream is unchanged
            fixed = torch.rand(n, generator=g, device=dev) < share
            self.goal_world_fixed.copy_(torch.where(mask, fixed, self.goal_world_fixed))
            # The frame of a reset env is its spawn pose (yaw 0), where its fresh goal path starts.
            self._goal_anchor_pos.copy_(torch.where(mask.unsqueeze(-1), pose[:, :3], self._goal_anchor_pos))
            self._goal_anchor_yaw.masked_fill_(mask, 0.0)
        rz = cfg.randomization
        if rz.randomize_motor_strength and rz.motor_strength_per_reset:  # drawn only then, as above
            strength = self.randomization.motor_strength
            fresh = mu.sample_uniform(*rz.motor_strength_range, tuple(strength.shape), g, dev)
            strength.copy_(torch.where(mask.unsqueeze(-1), fresh, strength))
            self.privileged = privileged_obs(self.randomization, self.obs_layouts.privileged)

    def _observations(self) -> TensorDict:
        """Assemble fresh observation tensors of every group."""
        state = self._state()
        policy = compute_policy_obs(
            self.obs_layouts,
            roll=state["roll"], pitch=state["pitch"], base_ang_vel_b=state["ang_vel_b"],
            joint_pos=self.sim.joint_pos, default_joint_pos=self.default_joint_pos, joint_vel=self.sim.joint_vel,
            last_actions=self.last_actions, foot_contacts=self.sim.foot_contact(), vel_commands=self.vel_commands,
            ee_goal_sphere=self.ee_goal.current_sphere,
        )
        policy = torch.nan_to_num(policy, nan=0.0, posinf=0.0, neginf=0.0).clamp(-OBS_CLAMP, OBS_CLAMP)
        history = self.history.get()
        self.history.push(policy, self._episode_length)
        privileged = self.privileged.clone()
        critic = (policy, privileged)
        if self.cfg.critic_base_velocity:
            critic += (torch.nan_to_num(state["lin_vel_b"]).clamp(-OBS_CLAMP, OBS_CLAMP),)
        scan = None
        if self.cfg.critic_height_scan or self.cfg.policy_height_scan:
            scan = torch.nan_to_num(height_scan(self.sim.root_pos, state["yaw"], self.sim.terrain_height,
                                                self._scan_points, offset=self.cfg.reset.base_height))
        if self.cfg.critic_height_scan:
            critic += (scan,)
        groups = {"policy": policy, "privileged": privileged, "history": history, "critic": torch.cat(critic, dim=-1)}
        if self.cfg.policy_ee_error:
            local = mu.world_to_goal_frame(self.sim.ee_pos(), self.sim.root_pos, state["yaw"],
                                           self.cfg.commands.ee.frame_height)
            error = (self.ee_goal.current_cart() - local) * self.cfg.policy_ee_error_scale  # goal less the EE
            groups[EE_ERROR_GROUP] = torch.nan_to_num(error, nan=0.0, posinf=0.0, neginf=0.0).clamp(-OBS_CLAMP,
                                                                                                      OBS_CLAMP)
        if self.cfg.policy_height_scan:
            groups[HEIGHT_SCAN_GROUP] = scan * self.cfg.policy_height_scan_scale
        return TensorDict(groups, batch_size=[self.num_envs], device=self.device)

    def state_dict(self) -> dict[str, torch.Tensor]:
        """What a checkpoint keeps of the env beyond the policy: the curriculum levels and whether a curriculum moved
        them (host tensors)."""
        return {"terrain_levels": self.terrain_levels.detach().cpu(),
                "curriculum": torch.tensor(self.cfg.curriculum.enabled)}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> bool:
        """Restore :meth:`state_dict`'s levels when they fit this env (a curriculum here, the same number of envs,
        levels in range) and came from a curriculum; True when they were taken. The levels of a run without a
        curriculum (all row 0) are not taken, so a curriculum run started from its checkpoint keeps its initial
        levels; a checkpoint older than the ``curriculum`` flag counts as without one when all its levels are 0."""
        levels = state.get("terrain_levels")
        if (not self.cfg.curriculum.enabled or levels is None or levels.shape != self.terrain_levels.shape
                or int(levels.max()) >= self.num_levels):
            return False
        flag = state.get("curriculum")
        from_curriculum = bool(flag) if flag is not None else bool(levels.any())
        if not from_curriculum:
            return False
        self.terrain_levels.copy_(levels.to(self.device))
        return True

    def close(self) -> None:
        """Release the simulation: the MuJoCo C backend's worker processes (Warp frees its arrays with the model)."""
        close = getattr(self.sim, "close", None)
        if close is not None:
            close()
