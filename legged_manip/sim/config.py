"""Configuration of the batched Newton simulation: worlds, device, timing, PD control, terrain, contacts."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

from confcheck import Check, Choice, ConfigError, Range, flag, join, validate
from legged_manip.robot import DEFAULT_ROBOT, ROBOTS, RobotDescription, get_robot

SIM_PATH = "env.sim"
"""Flag prefix of :class:`SimCfg` on the training command line (``--env.sim.*``); a SimCfg validates itself at
construction (the simulation core takes it alone), and again inside its :class:`~legged_manip.envs.config.EnvCfg`."""

_GAIN = Range(0.0, 1e4)
"""Bounds of a PD gain or an armature."""


def warp_device_error(device: str) -> str | None:
    """Why ``device`` is not a Warp device name (``cpu``, ``cuda``, ``cuda:<k>``), or None."""
    if device in ("cpu", "cuda") or (device.startswith("cuda:") and device[5:].isdigit()):
        return None
    return f"{device!r} is not a Warp device; use 'cpu', 'cuda' or 'cuda:<k>'"


def _existing_file(path: str) -> str | None:
    """Why ``path`` is neither empty (the robot description's own file) nor a file, or None."""
    return None if not path or Path(path).is_file() else f"no file at {path!r}"


def _registered_robot(name: str) -> str | None:
    """Why ``name`` is not a registered robot description, or None."""
    return None if name in ROBOTS else f"{name!r} is not a registered robot; registered: {sorted(ROBOTS)}"


TERRAIN_KINDS: tuple[str, ...] = ("flat", "rough", "reference")
"""The grounds :attr:`TerrainCfg.kind` names (also the ``--terrain`` choices of the evaluation tools)."""
BACKENDS: tuple[str, ...] = ("newton", "mujoco")
"""The simulation backends :attr:`SimCfg.backend` names (also the ``--backend`` choices of the evaluation tools)."""
CONTACT_PIPELINES: tuple[str, ...] = ("mujoco", "newton")
"""The contact finders :attr:`ContactCfg.pipeline` names for the Newton backend (also the ``--contact-pipeline``
choices of the evaluation tools)."""


@dataclass(kw_only=True, frozen=True)
class TerrainCfg:
    """Ground of every world: a flat plane, the paper's fractal-noise rough ground, or the authors' released field
    (a rough strip behind a ledge, flat ahead; both heightfield meshes)."""

    kind: Annotated[str, Choice(*TERRAIN_KINDS)] = "rough"
    """``"flat"`` (a plane), ``"rough"`` (zero-mean fractal noise over the whole field; supplementary section 3) or
    ``"reference"`` (the field of the authors' released code, reference_impl section 6.1: the raw, non-negative
    noise on a strip of ``strip_length`` along x at the field's back edge, exactly 0 ahead of it, so a ledge down
    of up to the noise's height stands at :meth:`ledge_x`; robots start on the strip just before the ledge and
    forward commands walk them onto the flat ground)."""
    size: Annotated[tuple[float, float], Range(0.5, 1000.0)] = (40.0, 40.0)
    """Extent of the heightfield [m] in x and y, centred on the world origin (20 s at 0.9 m/s is 18 m). The authors'
    field is (15, 250) (``kind reference`` with this size and ``strip_length 5`` is their layout exactly)."""
    horizontal_scale: Annotated[float, Range(0.005, 1.0)] = 0.05
    """Grid spacing of the heightfield [m] (reference code: 0.025). It must resolve the finest octave: Perlin noise is
    0 on its lattice points, so a grid as coarse as the finest noise cell samples only zeros of that octave (the
    check below refuses it). ``octaves 2`` needs 0.025 m (0.05 m cells at frequency 20)."""
    octaves: Annotated[int, Range(1, 8, integer=True)] = 1
    """Fractal-noise octaves. Paper (supplementary section 3): 2, i.e. a second layer of 0.0375 m amplitude and
    0.05 m cells. Ours: 1 by default, because that layer needs the 0.025 m grid, with which two paper-preset runs
    sharing an H200 ran at 56 k samples/s each and MuJoCo-Warp reported heightfield overflows, against 180 k samples/s
    for one run on the 0.05 m grid (2026-12-16). ``--env.sim.terrain.octaves 2
    --env.sim.terrain.horizontal-scale 0.025`` gives the paper's terrain."""
    lacunarity: Annotated[float, Range(1.0, 8.0)] = 2.0
    """Frequency multiplier per octave (supplementary section 3: 2.0)."""
    gain: Annotated[float, Range(0.0, 1.0)] = 0.25
    """Amplitude multiplier per octave (supplementary section 3: 0.25)."""
    frequency: Annotated[float, Range(0.0, 100.0, low_open=True)] = 10.0
    """Noise cells per metre of the first octave (supplementary section 3: 10)."""
    amplitude: Annotated[float, Range(0.0, 1.0)] = 0.15
    """Height amplitude of the first octave [m] (supplementary section 3: 0.15)."""
    seed: int = 0
    """Seed of the terrain noise (the same ground for every world)."""
    friction: Annotated[float, Range(0.0, 10.0)] = 1.0
    """Ground friction coefficient (reference code: 1.0)."""
    levels: Annotated[int, Range(1, 100, integer=True)] = 1
    """Rows of rising roughness for a terrain curriculum (ours; legged_gym's idea): the field is cut along y into
    this many equal bands, band k's noise scaled by k / (levels - 1), from flat (k = 0) to the full ``amplitude``
    (the last); the scale is blended linearly over ``level_blend`` between bands, so no step forms. 1: the full
    amplitude everywhere (the paper's ground)."""
    level_blend: Annotated[float, Range(0.0, 100.0)] = 0.5
    """Width [m] over which the roughness scale changes from one band to the next."""
    strip_length: Annotated[float, Range(0.0, 1000.0, low_open=True)] = 5.0
    """``kind reference``: length [m] along x of the rough strip, from the field's back edge ``-size[0] / 2`` to the
    ledge; the rest of the field, ahead of the ledge, is flat at z = 0. The authors' field is 15 m long with its
    strip over its first 5 m (x in [-7.5, -2.5]; the rest is flat through an int16 overflow, whose effect this
    reproduces), so 5 m keeps their strip and the room behind their robots (an env that comes within 1 m of the
    back edge ends its episode; their field ended there). On the default 40 m field the strip is x in [-20, -15]
    and the flat ground runs 35 m ahead of the ledge at x = -15."""

    def band_width(self) -> float:
        """Width [m] of one row of the curriculum along y (the whole field for one level)."""
        return self.size[1] / self.levels

    def ledge_x(self) -> float:
        """World x [m] of the ledge of ``kind reference``: the flat ground starts here (``-size[0] / 2 +
        strip_length``; the authors' -2.5)."""
        return -0.5 * self.size[0] + self.strip_length

    def cross_checks(self, path: str) -> None:
        """The grid resolves the finest octave: at most half its noise cell; a blend fits inside a band; the
        reference field has one roughness and flat ground ahead of its strip."""
        if self.kind == "reference" and self.levels != 1:
            raise ConfigError(f"{flag(join(path, 'levels'))}: {self.levels!r}; kind 'reference' is the authors' "
                              f"field, one rough strip without curriculum rows (use levels 1, or kind rough)")
        if self.kind == "reference" and self.strip_length >= self.size[0]:
            raise ConfigError(f"{flag(join(path, 'strip_length'))}: {self.strip_length!r} must be < the field's "
                              f"{self.size[0]:g} m along x (size[0]), so that flat ground lies ahead of the ledge")
        if self.levels > 1 and self.level_blend > self.band_width():
            raise ConfigError(f"{flag(join(path, 'level_blend'))}: {self.level_blend!r} must be <= the "
                              f"{self.band_width():g} m width of one of the {self.levels} bands (size[1] / levels)")
        finest_cell = 1.0 / (self.frequency * self.lacunarity ** (self.octaves - 1))
        if self.horizontal_scale > 0.5 * finest_cell + 1e-9:
            raise ConfigError(f"{flag(join(path, 'horizontal_scale'))}: {self.horizontal_scale!r} must be <= "
                              f"{0.5 * finest_cell:g} m, half the {finest_cell:g} m noise cell of octave "
                              f"{self.octaves} (a coarser grid lands on the lattice points, where Perlin noise is 0, "
                              f"and drops that octave)")


_PD_FROM_ROBOT: dict[str, str] = {
    "leg_kp": "leg_kp", "leg_kd": "leg_kd", "arm_kp": "arm_kp", "arm_kd": "arm_kd", "finger_kp": "finger_kp",
    "finger_kd": "finger_kd", "finger_opening": "finger_open", "armature_leg": "armature_leg",
    "armature_arm": "armature_arm",
}
"""Each PD field -> the :class:`~legged_manip.robot.RobotDescription` field it defaults to."""


@dataclass(kw_only=True, frozen=True)
class PDCfg:
    """Explicit joint PD: tau = Kp (q_target - q) - Kd qd, per physics substep, clipped to URDF effort limits.

    Every field defaults to ``None``: the value of the robot the simulation is built from (its
    :class:`~legged_manip.robot.RobotDescription`; :attr:`SimCfg.resolved_pd` fills them in), so a task of another
    robot gets that robot's gains. A number overrides it (``--env.sim.pd.leg-kp 40``)."""

    leg_kp: Annotated[float | None, _GAIN] = None
    """Leg stiffness [N·m/rad]; None: the robot's (widow_go1: 50, supplementary section 3)."""
    leg_kd: Annotated[float | None, _GAIN] = None
    """Leg damping [N·m·s/rad]; None: the robot's (widow_go1: 1, supplementary section 3)."""
    arm_kp: Annotated[float | None, _GAIN] = None
    """Arm stiffness [N·m/rad]; None: the robot's (widow_go1: 5, supplementary section 3)."""
    arm_kd: Annotated[float | None, _GAIN] = None
    """Arm damping [N·m·s/rad]; None: the robot's (widow_go1: 0.5, supplementary section 3)."""
    finger_kp: Annotated[float | None, _GAIN] = None
    """Finger stiffness [N/m]; None: the robot's (widow_go1: 200, ours: a stiff hold at the commanded opening)."""
    finger_kd: Annotated[float | None, _GAIN] = None
    """Finger damping [N·s/m]; None: the robot's (widow_go1: 5)."""
    finger_opening: Annotated[float | None, Range(0.0, 1.0)] = None
    """Default commanded finger slide [m] (left finger; right mirrored); None: the robot's fully open position
    (widow_go1: 0.037). It must lie in the robot's finger range (widow_go1: 0.015-0.037, the URDF's), checked by
    :class:`SimCfg`."""
    armature_leg: Annotated[float | None, _GAIN] = None
    """Reflected rotor inertia of each leg joint [kg·m²]; None: the robot's (widow_go1: 0.01, MuJoCo Menagerie's
    Go1)."""
    armature_arm: Annotated[float | None, _GAIN] = None
    """Reflected rotor inertia of each arm joint [kg·m²]; None: the robot's (widow_go1: 0.01, which keeps the explicit
    200 Hz PD stable on the light wrist: explicit damping needs Kd·dt/I < 2)."""

    def resolved(self, robot: RobotDescription) -> PDCfg:
        """A copy with every ``None`` replaced by ``robot``'s value."""
        values = {name: getattr(robot, source) if getattr(self, name) is None else getattr(self, name)
                  for name, source in _PD_FROM_ROBOT.items()}
        return dataclasses.replace(self, **{k: float(v) for k, v in values.items()})

    @classmethod
    def for_robot(cls, robot: RobotDescription, **changes: float) -> PDCfg:
        """The PD of ``robot`` with every value filled in; ``changes`` override fields."""
        return cls(**changes).resolved(robot)


@dataclass(kw_only=True, frozen=True)
class ContactCfg:
    """Contact generation and buffer sizes of the Newton backend (MuJoCo-Warp solver)."""

    gap: Annotated[float, Range(0.0, 0.2)] = 0.005
    """Contact detection distance [m]: shape pairs closer than this produce contact candidates (Newton's default
    of 0.1 m fills the buffers with far-apart pairs of this compact robot)."""
    nconmax_per_world: Annotated[int, Range(1, 4096, integer=True)] = 48
    """Contact slots per world (MuJoCo-Warp ``nconmax``); see docs/performance.md for the measured use."""
    njmax_per_world: Annotated[int, Range(1, 65536, integer=True)] = 256
    """Constraint rows per world (contacts x cone edges + joint limits)."""
    foot_contact_threshold: Annotated[float, Range(0.0, 1e4)] = 1.5
    """A foot is in contact when the norm of its contact force exceeds this [N] (reference code: 1.5)."""
    pipeline: Annotated[str, Choice(*CONTACT_PIPELINES)] = "newton"
    """Who finds the contacts of the Newton backend: ``"newton"`` (Newton's collision pipeline before every physics
    substep, its contacts handed to the solver, which gives them MuJoCo's contact parameters) or ``"mujoco"``
    (MuJoCo-Warp's own detection inside the solver step, this project's path before 2026-12-25). The two agree on
    flat ground; on the rough heightfield MuJoCo-Warp keeps at most 4 contacts per heightfield-geom pair where MuJoCo
    C keeps up to 50, its stand chatters, and a walking policy falls far more often than in MuJoCo C, while Newton's
    pipeline stands and walks as MuJoCo C does (docs/fidelity.md). The MuJoCo C backend always uses MuJoCo's own
    detection and ignores this field."""


@dataclass(kw_only=True, frozen=True)
class SimCfg:
    """The batched simulation: N identical worlds of the robot on one Warp device."""

    num_envs: Annotated[int, Range(1, 1 << 20, integer=True)] = 8
    """Number of worlds (environments)."""
    backend: Annotated[str, Choice(*BACKENDS)] = "newton"
    """Physics backend: ``"newton"`` (Newton's MuJoCo-Warp solver on a Warp device, CPU or GPU) or ``"mujoco"``
    (MuJoCo C worlds stepped on the CPU's cores, :mod:`legged_manip.sim.mujoco_backend`: the same robot, PD, sensors and
    ground, 7-11x Warp's CPU device on two cores (docs/performance.md); for learning without a GPU). ``device`` must
    be ``cpu`` for ``"mujoco"``."""
    num_workers: Annotated[int, Range(0, 1024, integer=True)] = 0
    """Processes stepping the MuJoCo C worlds (``backend mujoco``), each a contiguous share of them; 0: one per
    available core; 1: the worlds step in the training process itself. On the 2-vCPU development machine, 64 envs
    on flat ground: 5,160 env-steps/s with 2 worker processes, 3,850 in-process (docs/performance.md)."""
    worker_timeout_s: Annotated[float, Range(1.0, 3600.0)] = 30.0
    """Seconds a MuJoCo C worker process may take to answer one call (a policy step of its worlds takes
    milliseconds); one that dies, raises or does not answer in time ends the run with an error naming it, after a
    checkpoint of the last finished iteration."""
    device: Annotated[str, Check(warp_device_error)] = "cpu"
    """Warp/torch device: ``"cpu"`` or ``"cuda"``/``"cuda:<k>"``."""
    robot: Annotated[str, Check(_registered_robot)] = DEFAULT_ROBOT
    """The registered robot description (:mod:`legged_manip.robot`) every world is built from."""
    urdf_path: Annotated[str, Check(_existing_file)] = ""
    """Robot file (URDF); empty: the robot description's own file."""
    physics_dt: Annotated[float, Range(0.0, 0.05, low_open=True)] = 0.005
    """Physics step [s]: 200 Hz (supplementary section 3)."""
    substeps: Annotated[int, Range(1, 100, integer=True)] = 4
    """Physics steps per policy step: 4 gives the paper's 50 Hz policy."""
    env_spacing: Annotated[float, Range(0.0, 1000.0)] = 0.0
    """Distance between world origins on a grid [m]. Worlds never collide with each other, so 0 is fine."""
    use_cuda_graph: bool = True
    """Capture the physics substeps in a CUDA graph (CUDA devices only; ignored on CPU)."""
    seed: int = 0
    """Seed of everything random inside the simulation core (reset noise is sampled by the task)."""
    terrain: TerrainCfg = field(default_factory=TerrainCfg)
    """The ground."""
    pd: PDCfg = field(default_factory=PDCfg)
    """Joint PD control (the robot's gains unless set; read :attr:`resolved_pd`)."""
    contact: ContactCfg = field(default_factory=ContactCfg)
    """Contact generation."""

    def __post_init__(self) -> None:
        """Validate the whole tree (flags ``--env.sim.*``)."""
        validate(self, SIM_PATH)

    def cross_checks(self, path: str) -> None:
        """The finger opening lies in the robot's finger range; the ``mujoco`` backend runs on the CPU."""
        if self.backend == "mujoco" and self.device != "cpu":
            raise ConfigError(f"{flag(join(path, 'device'))}: {self.device!r}; the 'mujoco' backend steps MuJoCo C "
                              f"worlds on CPU threads and needs device 'cpu' (or use --env.sim.backend newton)")
        r = self.description
        opening = self.resolved_pd.finger_opening
        if not r.finger_closed <= opening <= r.finger_open:
            name = flag(join(join(path, "pd"), "finger_opening"))
            raise ConfigError(f"{name}: {opening} is outside [{r.finger_closed}, {r.finger_open}] m, "
                              f"the finger range of robot {r.name!r}")

    @property
    def description(self) -> RobotDescription:
        """The robot description ``robot`` names."""
        return get_robot(self.robot)

    @property
    def resolved_pd(self) -> PDCfg:
        """The joint PD with the robot's values where ``pd`` leaves them ``None``."""
        return self.pd.resolved(self.description)

    @property
    def resolved_urdf_path(self) -> str:
        """The robot file the worlds are built from: ``urdf_path``, or the description's own."""
        return self.urdf_path or str(self.description.urdf_path)

    @property
    def policy_dt(self) -> float:
        """Policy step [s] = physics_dt x substeps."""
        return self.physics_dt * self.substeps

    def replace(self, **changes: object) -> SimCfg:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)
