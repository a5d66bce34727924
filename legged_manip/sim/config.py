"""Configuration of the batched Newton simulation: worlds, device, timing, PD control, terrain, contacts."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from legged_manip import robot
from legged_manip.validation import ConfigError, check_choice, check_field_types, check_number


@dataclass(kw_only=True, frozen=True)
class TerrainCfg:
    """Ground of every world: a flat plane or the paper's fractal-noise rough ground (a heightfield mesh)."""

    kind: str = "rough"
    """``"flat"`` (a plane) or ``"rough"`` (fractal noise; supplementary section 3)."""
    size: tuple[float, float] = (40.0, 40.0)
    """Extent of the rough patch [m] in x and y, centred on the world origin (20 s at 0.9 m/s is 18 m)."""
    horizontal_scale: float = 0.05
    """Grid spacing of the heightfield [m] (reference code: 0.025). It must resolve the finest octave: Perlin noise is
    0 on its lattice points, so a grid as coarse as the finest noise cell samples only zeros of that octave (the
    check below refuses it). ``octaves 2`` needs 0.025 m (0.05 m cells at frequency 20)."""
    octaves: int = 1
    """Fractal-noise octaves. Paper (supplementary section 3): 2, i.e. a second layer of 0.0375 m amplitude and
    0.05 m cells. Ours: 1 by default, because that layer needs the 0.025 m grid, with which two paper-preset runs
    sharing an H200 ran at 56 k samples/s each and MuJoCo-Warp reported heightfield overflows, against 180 k samples/s
    for one run on the 0.05 m grid (2026-12-16). ``--env.sim.terrain.octaves 2
    --env.sim.terrain.horizontal-scale 0.025`` gives the paper's terrain."""
    lacunarity: float = 2.0
    """Frequency multiplier per octave (supplementary section 3: 2.0)."""
    gain: float = 0.25
    """Amplitude multiplier per octave (supplementary section 3: 0.25)."""
    frequency: float = 10.0
    """Noise cells per metre of the first octave (supplementary section 3: 10)."""
    amplitude: float = 0.15
    """Height amplitude of the first octave [m] (supplementary section 3: 0.15)."""
    seed: int = 0
    """Seed of the terrain noise (the same ground for every world)."""
    friction: float = 1.0
    """Ground friction coefficient (reference code: 1.0)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "terrain.")
        check_choice("terrain.kind", self.kind, ("flat", "rough"))
        for i, s in enumerate(self.size):
            check_number(f"terrain.size[{i}]", s, low=0.5, high=1000.0)
        check_number("terrain.horizontal_scale", self.horizontal_scale, low=0.005, high=1.0)
        finest_cell = 1.0 / (self.frequency * self.lacunarity ** (self.octaves - 1))
        if self.horizontal_scale > 0.5 * finest_cell + 1e-9:
            raise ConfigError(f"terrain.horizontal_scale: {self.horizontal_scale!r} must be <= "
                              f"{0.5 * finest_cell:g} m, half the {finest_cell:g} m noise cell of octave "
                              f"{self.octaves} (a coarser grid lands on the lattice points, where Perlin noise is 0, "
                              f"and drops that octave)")
        check_number("terrain.octaves", self.octaves, low=1, high=8, integer=True)
        check_number("terrain.lacunarity", self.lacunarity, low=1.0, high=8.0)
        check_number("terrain.gain", self.gain, low=0.0, high=1.0)
        check_number("terrain.frequency", self.frequency, low=0.0, low_inclusive=False, high=100.0)
        check_number("terrain.amplitude", self.amplitude, low=0.0, high=1.0)
        check_number("terrain.friction", self.friction, low=0.0, high=10.0)


@dataclass(kw_only=True, frozen=True)
class PDCfg:
    """Explicit joint PD: tau = Kp (q_target - q) - Kd qd, per physics substep, clipped to URDF effort limits."""

    leg_kp: float = robot.LEG_KP
    """Leg stiffness [N·m/rad] (supplementary section 3: 50)."""
    leg_kd: float = robot.LEG_KD
    """Leg damping [N·m·s/rad] (supplementary section 3: 1)."""
    arm_kp: float = robot.ARM_KP
    """Arm stiffness [N·m/rad] (supplementary section 3: 5)."""
    arm_kd: float = robot.ARM_KD
    """Arm damping [N·m·s/rad] (supplementary section 3: 0.5)."""
    finger_kp: float = robot.FINGER_KP
    """Finger stiffness [N/m]: a stiff hold at the commanded opening (ours; the fingers are not in the policy)."""
    finger_kd: float = robot.FINGER_KD
    """Finger damping [N·s/m]."""
    finger_opening: float = robot.FINGER_OPEN
    """Default commanded finger slide [m] (left finger; right mirrored): fully open (URDF range 0.015-0.037)."""

    armature_leg: float = 0.01
    """Reflected rotor inertia of each leg joint [kg·m²] (MuJoCo Menagerie's Go1 uses 0.01)."""
    armature_arm: float = 0.01
    """Reflected rotor inertia of each arm joint [kg·m²]. Keeps the explicit 200 Hz PD stable on the light wrist
    (explicit damping needs Kd·dt/I < 2); the reference asset got the same effect from 1e-3 kg·m² dummy links."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "pd.")
        for name in ("leg_kp", "leg_kd", "arm_kp", "arm_kd", "finger_kp", "finger_kd", "armature_leg", "armature_arm"):
            check_number(f"pd.{name}", getattr(self, name), low=0.0, high=1e4)
        check_number("pd.finger_opening", self.finger_opening, low=robot.FINGER_CLOSED, high=robot.FINGER_OPEN)


@dataclass(kw_only=True, frozen=True)
class ContactCfg:
    """Contact generation and buffer sizes of the MuJoCo-Warp solver."""

    gap: float = 0.005
    """Contact detection distance [m]: shape pairs closer than this produce contact candidates (Newton's default
    of 0.1 m fills the buffers with far-apart pairs of this compact robot)."""
    nconmax_per_world: int = 48
    """Contact slots per world (MuJoCo-Warp ``nconmax``); see docs/performance.md for the measured use."""
    njmax_per_world: int = 256
    """Constraint rows per world (contacts x cone edges + joint limits)."""
    foot_contact_threshold: float = 1.5
    """A foot is in contact when the norm of its contact force exceeds this [N] (reference code: 1.5)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "contact.")
        check_number("contact.gap", self.gap, low=0.0, high=0.2)
        check_number("contact.nconmax_per_world", self.nconmax_per_world, low=1, high=4096, integer=True)
        check_number("contact.njmax_per_world", self.njmax_per_world, low=1, high=65536, integer=True)
        check_number("contact.foot_contact_threshold", self.foot_contact_threshold, low=0.0, high=1e4)


@dataclass(kw_only=True, frozen=True)
class SimCfg:
    """The batched simulation: N identical worlds of the robot on one Warp device."""

    num_envs: int = 8
    """Number of worlds (environments)."""
    device: str = "cpu"
    """Warp/torch device: ``"cpu"`` or ``"cuda"``/``"cuda:<k>"``."""
    urdf_path: str = str(robot.URDF_PATH)
    """Robot description (URDF)."""
    physics_dt: float = 0.005
    """Physics step [s]: 200 Hz (supplementary section 3)."""
    substeps: int = 4
    """Physics steps per policy step: 4 gives the paper's 50 Hz policy."""
    env_spacing: float = 0.0
    """Distance between world origins on a grid [m]. Worlds never collide with each other, so 0 is fine."""
    use_cuda_graph: bool = True
    """Capture the physics substeps in a CUDA graph (CUDA devices only; ignored on CPU)."""
    seed: int = 0
    """Seed of everything random inside the simulation core (reset noise is sampled by the task)."""
    terrain: TerrainCfg = field(default_factory=TerrainCfg)
    """The ground."""
    pd: PDCfg = field(default_factory=PDCfg)
    """Joint PD control."""
    contact: ContactCfg = field(default_factory=ContactCfg)
    """Contact generation."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "sim.")
        check_number("sim.num_envs", self.num_envs, low=1, high=1 << 20, integer=True)
        if not (self.device == "cpu" or self.device == "cuda" or self.device.startswith("cuda:")):
            raise ConfigError(f"sim.device: {self.device!r} is not a Warp device; use 'cpu', 'cuda' or 'cuda:<k>'")
        if self.device.startswith("cuda:") and not self.device[5:].isdigit():
            raise ConfigError(f"sim.device: {self.device!r} is not a Warp device; use 'cpu', 'cuda' or 'cuda:<k>'")
        check_number("sim.physics_dt", self.physics_dt, low=0.0, low_inclusive=False, high=0.05)
        check_number("sim.substeps", self.substeps, low=1, high=100, integer=True)
        check_number("sim.env_spacing", self.env_spacing, low=0.0, high=1000.0)
        if not Path(self.urdf_path).is_file():
            raise ConfigError(f"sim.urdf_path: no file at {self.urdf_path!r}")

    @property
    def policy_dt(self) -> float:
        """Policy step [s] = physics_dt x substeps."""
        return self.physics_dt * self.substeps

    def replace(self, **changes: object) -> SimCfg:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)
