"""The policy runtime: the exported policy (phi + actor), its observation history and last action, in numpy.

:class:`PolicyRuntime` turns one :class:`RobotObservation` (raw sensor readings and commands) into 18 joint
targets, reproducing the env's observation assembly (``legged_manip.envs.observations``) without importing it:

1. s_t from the readings: joint offsets from the default pose (waist wrapped to [-pi, pi)), scaled velocities,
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

from legged_manip import robot
from legged_manip.deploy.layout import (
    ANG_VEL_SCALE,
    JOINT_VEL_SCALE,
    OBS_CLAMP,
    POLICY_BLOCKS,
    POLICY_LAYOUT,
    ROBOT_OBS_LAYOUT,
    WAIST_INDEX,
)

POLICY_SUFFIXES: dict[str, str] = {".onnx": "onnx", ".pt": "torchscript", ".jit": "torchscript", ".ts": "torchscript"}
"""Exported-policy file suffixes and the backend that loads them."""
TORCHSCRIPT_METADATA_FILE = "metadata.json"
"""The ``_extra_files`` entry of a TorchScript export that holds its metadata (``rsl_rl_ext.export``)."""


@dataclass(kw_only=True, frozen=True)
class DeployCfg:
    """Settings of the runtime that the exported file does not carry."""

    action_clip: float = 100.0
    """Actions are clipped to [-clip, clip] (the env's ``control.action_clip``)."""
    finger_opening: float = robot.FINGER_OPEN
    """Default opening of the left finger [m]; the right one is mirrored (the env's ``sim.pd.finger_opening``)."""
    num_threads: int = 1
    """CPU threads of the inference backend (one core, as on the robot's computer)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        if not (math.isfinite(self.action_clip) and self.action_clip > 0):
            raise ValueError(f"DeployCfg.action_clip: {self.action_clip} must be a positive finite number")
        if not robot.FINGER_CLOSED <= self.finger_opening <= robot.FINGER_OPEN:
            raise ValueError(f"DeployCfg.finger_opening: {self.finger_opening} is outside "
                             f"[{robot.FINGER_CLOSED}, {robot.FINGER_OPEN}] m")
        if not 1 <= self.num_threads <= 64:
            raise ValueError(f"DeployCfg.num_threads: {self.num_threads} is outside [1, 64]")


@dataclass
class RobotObservation:
    """One step's readings from the robot, unscaled, joints in policy order (the OBSERVATION payload)."""

    base_roll_pitch: np.ndarray
    """(2,) roll, pitch [rad]."""
    base_ang_vel: np.ndarray
    """(3,) base angular velocity in the base frame [rad/s]."""
    joint_pos: np.ndarray
    """(20,) absolute joint positions [rad], the two finger slides last [m]."""
    joint_vel: np.ndarray
    """(20,) joint velocities."""
    foot_contacts: np.ndarray
    """(4,) 1.0 in contact, else 0.0, feet FR, FL, RR, RL."""
    vel_commands: np.ndarray
    """(2,) v_x [m/s], yaw rate [rad/s]."""
    ee_goal_sphere: np.ndarray
    """(3,) EE goal (l, p, y) in the goal frame."""

    def __post_init__(self) -> None:
        """Convert every block to float32 and check its width."""
        for name, width in ROBOT_OBS_LAYOUT.blocks:
            value = np.asarray(getattr(self, name), dtype=np.float32).reshape(-1)
            if value.size != width:
                raise ValueError(f"RobotObservation.{name}: {value.size} values, expected {width}")
            setattr(self, name, value)

    def to_array(self) -> np.ndarray:
        """The (54,) float32 payload, blocks in ``ROBOT_OBS_LAYOUT`` order."""
        return np.concatenate([getattr(self, name) for name in ROBOT_OBS_LAYOUT.names]).astype(np.float32)

    @classmethod
    def from_array(cls, values: np.ndarray) -> RobotObservation:
        """Split a (54,) payload into its blocks."""
        values = np.asarray(values, dtype=np.float32).reshape(-1)
        if values.size != ROBOT_OBS_LAYOUT.dim:
            raise ValueError(f"robot observation: {values.size} values, expected {ROBOT_OBS_LAYOUT.dim}")
        return cls(**{name: values[ROBOT_OBS_LAYOUT.slice(name)] for name in ROBOT_OBS_LAYOUT.names})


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
    """What the runtime takes from the export's metadata, checked against the deploy layouts."""

    default_joint_pos: np.ndarray
    """(18,) default joint targets [rad], policy order."""
    action_delta_range: np.ndarray
    """(18,) action scale [rad per unit action]."""
    dt: float
    """Policy period [s]."""
    history_length: int
    """Frames in the adaptation module's history."""
    extra: Mapping[str, Any] = field(default_factory=dict)
    """The rest of the metadata (task, checkpoint, ...)."""

    @classmethod
    def from_metadata(cls, meta: Mapping[str, Any]) -> PolicySpec:
        """Read and check the metadata of an export.

        Raises:
            ValueError: naming the metadata key that is missing or disagrees with the robot or the layout.
        """
        for key in ("joint_names", "default_joint_pos", "action_delta_range", "dt", "observation_layout", "inputs"):
            if key not in meta:
                raise ValueError(f"policy metadata: no {key!r} entry (export with legged_manip.export)")
        if tuple(meta["joint_names"]) != robot.ACTUATED_JOINTS:
            raise ValueError(f"policy metadata 'joint_names': {meta['joint_names']} is not the robot's policy order "
                             f"{list(robot.ACTUATED_JOINTS)}")
        layout = tuple((str(name), int(width)) for name, width in meta["observation_layout"])
        if layout != POLICY_BLOCKS:
            raise ValueError(f"policy metadata 'observation_layout': {layout} differs from the deploy layout "
                             f"{POLICY_BLOCKS}")
        history = list(meta["inputs"].get("history", []))
        if len(history) != 3 or history[2] != POLICY_LAYOUT.dim or history[1] < 1:
            raise ValueError(f"policy metadata 'inputs.history': {history}, expected [-1, T, {POLICY_LAYOUT.dim}]")
        default = np.asarray(meta["default_joint_pos"], dtype=np.float32)
        scale = np.asarray(meta["action_delta_range"], dtype=np.float32)
        for key, value in (("default_joint_pos", default), ("action_delta_range", scale)):
            if value.shape != (robot.NUM_ACTUATED,) or not np.isfinite(value).all():
                raise ValueError(f"policy metadata {key!r}: expected {robot.NUM_ACTUATED} finite values")
        dt = float(meta["dt"])
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"policy metadata 'dt': {dt} must be a positive number of seconds")
        return cls(default_joint_pos=default, action_delta_range=scale, dt=dt, history_length=int(history[1]),
                   extra={k: v for k, v in meta.items() if k not in ("default_joint_pos", "action_delta_range")})


class PolicyRuntime:
    """Exported policy + observation history + last action: robot readings in, joint targets out."""

    def __init__(self, backend: PolicyBackend, spec: PolicySpec, cfg: DeployCfg | None = None) -> None:
        """Wrap ``backend``; the history starts zeroed, as after an env reset."""
        self.backend = backend
        self.spec = spec
        self.cfg = cfg or DeployCfg()
        fingers = np.array([self.cfg.finger_opening, -self.cfg.finger_opening], dtype=np.float32)
        self.default_joint_pos = np.concatenate((spec.default_joint_pos, fingers))
        """(20,) default joint positions: the 18 actuated joints, then the two finger slides."""
        self.history = np.zeros((1, spec.history_length, POLICY_LAYOUT.dim), dtype=np.float32)
        """(1, T, 75) previous policy states, oldest first (never including the current one)."""
        self.last_action = np.zeros(robot.NUM_ACTUATED, dtype=np.float32)
        """(18,) the newest clipped policy output."""
        self.episode_step = 0
        """Observations handled since the last reset (the env's episode length at that observation)."""

    @classmethod
    def from_file(cls, path: str | Path, cfg: DeployCfg | None = None) -> PolicyRuntime:
        """Load an exported ``.onnx`` or TorchScript ``.pt`` file and check its metadata."""
        cfg = cfg or DeployCfg()
        backend = load_backend(path, cfg.num_threads)
        return cls(backend, PolicySpec.from_metadata(backend.metadata), cfg)

    def reset(self) -> None:
        """Start a new episode: zero history and last action."""
        self.history[:] = 0.0
        self.last_action[:] = 0.0
        self.episode_step = 0

    def policy_state(self, obs: RobotObservation) -> np.ndarray:
        """s_t (75,) of ``obs`` with the runtime's last action, as the env assembles it."""
        offsets = obs.joint_pos - self.default_joint_pos
        waist = offsets[WAIST_INDEX]
        offsets[WAIST_INDEX] = np.remainder(waist + np.float32(math.pi), np.float32(2.0 * math.pi)) - np.float32(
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
            "ee_goal_orn_delta": np.zeros(POLICY_LAYOUT.width("ee_goal_orn_delta"), dtype=np.float32),
        }
        state = np.concatenate([parts[name] for name in POLICY_LAYOUT.names]).astype(np.float32)
        return np.clip(np.nan_to_num(state, nan=0.0, posinf=0.0, neginf=0.0), -OBS_CLAMP, OBS_CLAMP)

    def step(self, obs: RobotObservation, episode_start: bool = False, held_default: bool = False) -> np.ndarray:
        """Joint targets (18,) [rad] for one observation.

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
        if action.size != robot.NUM_ACTUATED:
            raise ValueError(f"policy output: {action.size} actions, expected {robot.NUM_ACTUATED}")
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


def default_pose_targets() -> np.ndarray:
    """The safe-stop joint targets (18,) [rad]: the robot's default pose, policy order."""
    return np.asarray(robot.DEFAULT_ACTUATED_POS, dtype=np.float32)
