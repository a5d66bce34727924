"""The policy runtime: the exported policy (phi + actor), its observation history and last action, in numpy.

:class:`PolicyRuntime` turns one :class:`RobotObservation` (raw sensor readings and commands) into one joint target
per actuated joint (18 for the Go1 + WidowX), reproducing the env's observation assembly
(``legged_manip.envs.observations``) without importing it. Every size comes from the robot the export names
(metadata key ``"robot"``, a :class:`~legged_manip.robot.RobotDescription` resolved with ``get_robot``):

1. s_t from the readings: joint offsets from the default pose (the robot's ``wrapped_joint`` wrapped to [-pi, pi)),
   scaled velocities,
   the runtime's own last action, zeroed non-finite values, clamped to +-100;
2. the policy is called on s_t and the history of the previous ``T`` frames (oldest first);
3. s_t is pushed into the history: on the first two steps of an episode it fills every slot (as the env does);
4. action -> clipped, kept as the last action; joint targets = default pose + action x delta range.

Loading needs numpy and onnxruntime (ONNX) or torch (TorchScript); nothing from the simulator or the training code.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from legged_manip.deploy.layout import (
    ACTOR_EXTRA_GROUPS,
    ACTOR_GROUP_FLAGS,
    ANG_VEL_SCALE,
    JOINT_VEL_SCALE,
    OBS_CLAMP,
    DeployLayouts,
    deploy_layouts,
)
from legged_manip.robot import DEFAULT_ROBOT, RobotDescription, get_robot

POLICY_SUFFIXES: dict[str, str] = {".onnx": "onnx", ".pt": "torchscript", ".jit": "torchscript", ".ts": "torchscript"}
"""Exported-policy file suffixes and the backend that loads them."""
TORCHSCRIPT_METADATA_FILE = "metadata.json"
"""The ``_extra_files`` entry of a TorchScript export that holds its metadata (``rsl_rl_ext.export``)."""
ROBOT_METADATA_KEY = "robot"
"""Metadata key naming the exported policy's robot (``legged_manip.robot.ROBOTS``); exports without it are of
``DEFAULT_ROBOT``."""


@dataclass(kw_only=True, frozen=True)
class DeployCfg:
    """Settings of the runtime that the exported file does not carry."""

    action_clip: float = 100.0
    """Actions are clipped to [-clip, clip] (the env's ``control.action_clip``)."""
    finger_opening: float | None = None
    """Default opening of the left finger [m]; the right one is mirrored (the env's ``sim.pd.finger_opening``).
    ``None``: the robot's ``finger_open``. It must lie in the robot's [``finger_closed``, ``finger_open``], checked
    where the robot is known (:meth:`finger_opening_for`, called by :class:`PolicyRuntime`)."""
    num_threads: int = 1
    """CPU threads of the inference backend (one core, as on the robot's computer)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        if not (math.isfinite(self.action_clip) and self.action_clip > 0):
            raise ValueError(f"DeployCfg.action_clip: {self.action_clip} must be a positive finite number")
        if self.finger_opening is not None and not math.isfinite(self.finger_opening):
            raise ValueError(f"DeployCfg.finger_opening: {self.finger_opening} must be a finite number of metres")
        if not 1 <= self.num_threads <= 64:
            raise ValueError(f"DeployCfg.num_threads: {self.num_threads} is outside [1, 64]")

    def finger_opening_for(self, robot: RobotDescription) -> float:
        """The finger opening [m] for ``robot``: :attr:`finger_opening`, or the robot's ``finger_open`` when unset.

        Raises:
            ValueError: naming ``DeployCfg.finger_opening``, the robot and its allowed range, when it lies outside
                [``robot.finger_closed``, ``robot.finger_open``].
        """
        opening = robot.finger_open if self.finger_opening is None else float(self.finger_opening)
        if not robot.finger_closed <= opening <= robot.finger_open:
            raise ValueError(f"DeployCfg.finger_opening: {opening} is outside [{robot.finger_closed}, "
                             f"{robot.finger_open}] m (the finger range of robot {robot.name!r})")
        return opening


@dataclass
class RobotObservation:
    """One step's readings from the robot, unscaled, joints in policy order (the OBSERVATION payload).

    Widths are those of ``robot`` (:func:`~legged_manip.deploy.layout.robot_obs_blocks`); the figures below are
    the Go1 + WidowX's.
    """

    base_roll_pitch: np.ndarray
    """(2,) roll, pitch [rad]."""
    base_ang_vel: np.ndarray
    """(3,) base angular velocity in the base frame [rad/s]."""
    joint_pos: np.ndarray
    """(num_joints,) = (20,) absolute joint positions [rad], the two finger slides last [m]."""
    joint_vel: np.ndarray
    """(num_joints,) = (20,) joint velocities."""
    foot_contacts: np.ndarray
    """(num_legs,) = (4,) 1.0 in contact, else 0.0, feet in leg order (FR, FL, RR, RL)."""
    vel_commands: np.ndarray
    """(2,) v_x [m/s], yaw rate [rad/s]."""
    ee_goal_sphere: np.ndarray
    """(3,) EE goal (l, p, y) in the goal frame."""
    robot: RobotDescription = field(kw_only=True, repr=False, compare=False)
    """The robot whose readings these are (its layout gives the block widths)."""

    def __post_init__(self) -> None:
        """Convert every block to float32 and check its width against the robot's layout."""
        for name, width in deploy_layouts(self.robot).robot_obs.blocks:
            value = np.asarray(getattr(self, name), dtype=np.float32).reshape(-1)
            if value.size != width:
                raise ValueError(f"RobotObservation.{name}: {value.size} values, expected {width}")
            setattr(self, name, value)

    @property
    def layouts(self) -> DeployLayouts:
        """The deploy layouts of :attr:`robot`."""
        return deploy_layouts(self.robot)

    def to_array(self) -> np.ndarray:
        """The float32 payload ((54,) for the Go1 + WidowX), blocks in ``DeployLayouts.robot_obs`` order."""
        return np.concatenate([getattr(self, name) for name in self.layouts.robot_obs.names]).astype(np.float32)

    @classmethod
    def from_array(cls, values: np.ndarray, robot: RobotDescription) -> RobotObservation:
        """Split a payload of ``robot``'s layout ((54,) for the Go1 + WidowX) into its blocks."""
        layout = deploy_layouts(robot).robot_obs
        values = np.asarray(values, dtype=np.float32).reshape(-1)
        if values.size != layout.dim:
            raise ValueError(f"robot observation: {values.size} values, expected {layout.dim} "
                             f"(robot {robot.name!r})")
        return cls(**{name: values[layout.slice(name)] for name in layout.names}, robot=robot)


class PolicyBackend(Protocol):
    """An exported policy: ``(obs (1, d), history (1, T, d)) -> actions (1, A)``, float32."""

    kind: str

    def __call__(self, obs: np.ndarray, history: np.ndarray) -> np.ndarray:
        """Actions for one batch."""
        ...


class OnnxBackend:
    """The ONNX export run by onnxruntime on the CPU."""

    kind = "onnx"

    def __init__(self, path: Path, num_threads: int = 1) -> None:
        """Open an inference session with ``num_threads`` intra-op and one inter-op thread."""
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = num_threads
        options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        self._session = ort.InferenceSession(str(path), sess_options=options, providers=["CPUExecutionProvider"])
        raw = self._session.get_modelmeta().custom_metadata_map
        self.metadata: dict[str, Any] = {key: json.loads(value) for key, value in raw.items()}
        """The export's metadata (``rsl_rl_ext.export``), JSON-decoded."""

    def __call__(self, obs: np.ndarray, history: np.ndarray) -> np.ndarray:
        """Actions (1, A) of ``obs`` (1, d) and ``history`` (1, T, d)."""
        (actions,) = self._session.run(["actions"], {"obs": obs, "history": history})
        return actions


class TorchScriptBackend:
    """The TorchScript export run by torch on the CPU (torch is imported here only)."""

    kind = "torchscript"

    def __init__(self, path: Path, num_threads: int = 1) -> None:
        """Load the scripted module and its metadata; sets torch's intra-op threads to ``num_threads``."""
        import warnings

        import torch

        torch.set_num_threads(num_threads)
        extra = {TORCHSCRIPT_METADATA_FILE: ""}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            self._module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
        self._module.eval()
        self._torch = torch
        text = extra[TORCHSCRIPT_METADATA_FILE]
        self.metadata: dict[str, Any] = json.loads(text) if text else {}
        """The export's metadata (empty when the file has none)."""

    def __call__(self, obs: np.ndarray, history: np.ndarray) -> np.ndarray:
        """Actions (1, A) of ``obs`` (1, d) and ``history`` (1, T, d)."""
        torch = self._torch
        with torch.inference_mode():
            return self._module(torch.from_numpy(obs), torch.from_numpy(history)).numpy()


def load_backend(path: str | Path, num_threads: int = 1) -> OnnxBackend | TorchScriptBackend:
    """The backend of an exported policy file, chosen by its suffix.

    Raises:
        ValueError: on an unknown suffix; FileNotFoundError: on a missing file.
    """
    path = Path(path)
    kind = POLICY_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise ValueError(f"policy: {path} must end in one of {sorted(POLICY_SUFFIXES)}")
    if not path.is_file():
        raise FileNotFoundError(f"policy: {path} does not exist")
    return OnnxBackend(path, num_threads) if kind == "onnx" else TorchScriptBackend(path, num_threads)


@dataclass(frozen=True)
class PolicySpec:
    """What the runtime takes from the export's metadata, checked against the robot's deploy layouts."""

    robot: RobotDescription
    """The robot the policy was exported for (metadata key ``"robot"``; ``DEFAULT_ROBOT`` when absent)."""
    default_joint_pos: np.ndarray
    """(num_actuated,) = (18,) default joint targets [rad], policy order."""
    action_delta_range: np.ndarray
    """(num_actuated,) = (18,) action scale [rad per unit action]."""
    dt: float
    """Policy period [s]."""
    history_length: int
    """Frames in the adaptation module's history."""
    extra: Mapping[str, Any] = field(default_factory=dict)
    """The rest of the metadata (task, checkpoint, ...)."""

    @classmethod
    def from_metadata(cls, meta: Mapping[str, Any], robot: RobotDescription | None = None) -> PolicySpec:
        """Read and check the metadata of an export.

        Args:
            meta: The export's metadata (JSON-decoded).
            robot: The description to check against; by default the registered robot that the metadata's
                ``"robot"`` entry names (``get_robot``), ``DEFAULT_ROBOT`` for older exports without that entry.
                When given, the metadata must not name another robot.

        Raises:
            ValueError: naming the metadata key that is missing or disagrees with the robot or the layout (an
                unknown robot name included).
        """
        for key in ("joint_names", "default_joint_pos", "action_delta_range", "dt", "observation_layout", "inputs"):
            if key not in meta:
                raise ValueError(f"policy metadata: no {key!r} entry (export with legged_manip.export)")
        name = str(meta.get(ROBOT_METADATA_KEY, DEFAULT_ROBOT if robot is None else robot.name))
        if robot is None:
            try:
                robot = get_robot(name)
            except KeyError as err:
                raise ValueError(f"policy metadata {ROBOT_METADATA_KEY!r}: {err.args[0]}") from None
        elif name != robot.name:
            raise ValueError(f"policy metadata {ROBOT_METADATA_KEY!r}: the policy is for robot {name!r}, "
                             f"not {robot.name!r}")
        layouts = deploy_layouts(robot)
        if tuple(meta["joint_names"]) != robot.actuated_joints:
            raise ValueError(f"policy metadata 'joint_names': {meta['joint_names']} is not the policy order of robot "
                             f"{robot.name!r} {list(robot.actuated_joints)}")
        layout = tuple((str(name), int(width)) for name, width in meta["observation_layout"])
        extra = [name for name in ACTOR_EXTRA_GROUPS if name in dict(layout)]
        if layout[: len(layouts.policy.blocks)] == layouts.policy.blocks and extra:
            flags = " and ".join(f"--env.{ACTOR_GROUP_FLAGS[name].replace('_', '-')}" for name in extra)
            raise ValueError(f"policy metadata 'observation_layout': the policy also reads "
                             f"{', '.join(repr(name) for name in extra)} (trained with {flags}), which this runtime "
                             f"does not compute; it runs policies that read s_t alone")
        if layout != layouts.policy.blocks:
            raise ValueError(f"policy metadata 'observation_layout': {layout} differs from the deploy layout "
                             f"{layouts.policy.blocks} of robot {robot.name!r}")
        history = list(meta["inputs"].get("history", []))
        dim = layouts.policy.dim
        if len(history) != 3 or history[2] != dim or history[1] < 1:
            raise ValueError(f"policy metadata 'inputs.history': {history}, expected [-1, T, {dim}]")
        default = np.asarray(meta["default_joint_pos"], dtype=np.float32)
        scale = np.asarray(meta["action_delta_range"], dtype=np.float32)
        for key, value in (("default_joint_pos", default), ("action_delta_range", scale)):
            if value.shape != (robot.num_actuated,) or not np.isfinite(value).all():
                raise ValueError(f"policy metadata {key!r}: expected {robot.num_actuated} finite values")
        dt = float(meta["dt"])
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"policy metadata 'dt': {dt} must be a positive number of seconds")
        return cls(robot=robot, default_joint_pos=default, action_delta_range=scale, dt=dt,
                   history_length=int(history[1]),
                   extra={k: v for k, v in meta.items() if k not in ("default_joint_pos", "action_delta_range")})


class PolicyRuntime:
    """Exported policy + observation history + last action: robot readings in, joint targets out."""

    def __init__(self, backend: PolicyBackend, spec: PolicySpec, cfg: DeployCfg | None = None) -> None:
        """Wrap ``backend`` for the robot of ``spec``; the history starts zeroed, as after an env reset.

        Raises:
            ValueError: when ``cfg.finger_opening`` lies outside the robot's finger range
                (:meth:`DeployCfg.finger_opening_for`).
        """
        self.backend = backend
        self.spec = spec
        self.cfg = cfg or DeployCfg()
        self.robot: RobotDescription = spec.robot
        """The robot the policy drives (``spec.robot``)."""
        self.layouts: DeployLayouts = deploy_layouts(self.robot)
        """Its policy-state, observation and action layouts."""
        self.finger_opening: float = self.cfg.finger_opening_for(self.robot)
        """Default opening of the left finger [m] (the right one is mirrored)."""
        fingers = np.array([self.finger_opening, -self.finger_opening], dtype=np.float32)
        self.default_joint_pos = np.concatenate((spec.default_joint_pos, fingers))
        """(num_joints,) = (20,) default joint positions: the actuated joints, then the two finger slides."""
        self.history = np.zeros((1, spec.history_length, self.layouts.policy.dim), dtype=np.float32)
        """(1, T, 75) previous policy states, oldest first (never including the current one)."""
        self.last_action = np.zeros(self.robot.num_actuated, dtype=np.float32)
        """(num_actuated,) = (18,) the newest clipped policy output."""
        self.episode_step = 0
        """Observations handled since the last reset (the env's episode length at that observation)."""

    @classmethod
    def from_file(cls, path: str | Path, cfg: DeployCfg | None = None,
                  robot: RobotDescription | None = None) -> PolicyRuntime:
        """Load an exported ``.onnx`` or TorchScript ``.pt`` file and check its metadata.

        ``robot`` as in :meth:`PolicySpec.from_metadata` (default: the robot the metadata names).
        """
        cfg = cfg or DeployCfg()
        backend = load_backend(path, cfg.num_threads)
        return cls(backend, PolicySpec.from_metadata(backend.metadata, robot), cfg)

    def reset(self) -> None:
        """Start a new episode: zero history and last action."""
        self.history[:] = 0.0
        self.last_action[:] = 0.0
        self.episode_step = 0

    def policy_state(self, obs: RobotObservation) -> np.ndarray:
        """s_t ((75,) for the Go1 + WidowX) of ``obs`` with the runtime's last action, as the env assembles it.

        Raises:
            ValueError: when ``obs`` is of a robot with another observation layout.
        """
        if obs.robot is not self.robot and obs.layouts.robot_obs.blocks != self.layouts.robot_obs.blocks:
            raise ValueError(f"robot observation of robot {obs.robot.name!r} {obs.layouts.robot_obs.blocks}, the "
                             f"policy is for robot {self.robot.name!r} {self.layouts.robot_obs.blocks}")
        offsets = obs.joint_pos - self.default_joint_pos
        wrapped = self.robot.wrapped_index
        offsets[wrapped] = np.remainder(offsets[wrapped] + np.float32(math.pi), np.float32(2.0 * math.pi)) - np.float32(
            math.pi)
        parts = {
            "base_roll_pitch": obs.base_roll_pitch,
            "base_ang_vel": obs.base_ang_vel * np.float32(ANG_VEL_SCALE),
            "joint_pos": offsets,
            "joint_vel": obs.joint_vel * np.float32(JOINT_VEL_SCALE),
            "last_actions": self.last_action,
            "foot_contacts": obs.foot_contacts,
            "vel_commands": obs.vel_commands,
            "ee_goal_sphere": obs.ee_goal_sphere,
            "ee_goal_orn_delta": np.zeros(self.layouts.policy.width("ee_goal_orn_delta"), dtype=np.float32),
        }
        state = np.concatenate([parts[name] for name in self.layouts.policy.names]).astype(np.float32)
        return np.clip(np.nan_to_num(state, nan=0.0, posinf=0.0, neginf=0.0), -OBS_CLAMP, OBS_CLAMP)

    def step(self, obs: RobotObservation, episode_start: bool = False, held_default: bool = False) -> np.ndarray:
        """Joint targets (num_actuated,) = (18,) [rad] for one observation.

        Args:
            obs: This step's readings.
            episode_start: The robot was (re)set before this observation: history and last action are cleared.
            held_default: The robot held the default pose last step instead of the last action (safe stop): the
                last action becomes zero, the action of the default pose.
        """
        if episode_start:
            self.reset()
        elif held_default:
            self.last_action[:] = 0.0
        state = self.policy_state(obs)
        actions = self.backend(state[None, :], self.history.copy())
        self._push(state)
        action = np.nan_to_num(np.asarray(actions, dtype=np.float32).reshape(-1), nan=0.0, posinf=0.0, neginf=0.0)
        if action.size != self.robot.num_actuated:
            raise ValueError(f"policy output: {action.size} actions, expected {self.robot.num_actuated}")
        self.last_action = np.clip(action, -self.cfg.action_clip, self.cfg.action_clip)
        return self.spec.default_joint_pos + self.last_action * self.spec.action_delta_range

    def _push(self, state: np.ndarray) -> None:
        """Append ``state`` to the history; on an episode's first two observations it fills every slot."""
        if self.episode_step <= 1:
            self.history[0, :] = state
        else:
            self.history[0, :-1] = self.history[0, 1:]
            self.history[0, -1] = state
        self.episode_step += 1


def default_pose_targets(robot: RobotDescription) -> np.ndarray:
    """The safe-stop joint targets (num_actuated,) = (18,) [rad] of ``robot``: its default pose, policy order."""
    return np.asarray(robot.default_actuated_pos, dtype=np.float32)
