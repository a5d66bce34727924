"""Shaded frames of one world from MuJoCo's offscreen renderer (``mujoco.Renderer``), for the replay videos.

:class:`RobotScene` holds a MuJoCo model of one world, never stepped: the robot's collision primitives
(``legged_manip.geometry``: trunk and legs in one colour, the arm in another) on the ground of the task's
terrain, checkered: a plane, or patches of the heightfield of :func:`~legged_manip.sim.terrain.fractal_heights`
along the robot's path (laid out as the ``mujoco`` backend's ground; a patch of a few metres renders in a fraction
of the time of the whole field, and haze hides its edge), under a sky and a light that follows the robot and casts
its shadows. Each frame sets a simulated pose (root pose and joint positions, policy order) into it, runs
``mj_forward`` and draws, besides the model, the EE goal (a red sphere, a line to it from the EE), two arrows
above the base, the commanded velocity (green) and the measured one (magenta), each from a ball of its colour, and
around each arrow's start an arc of its colour for the yaw rate (:func:`yaw_arc`: counter-clockwise seen from above
for a left turn, as long as the turn of ``RenderCfg.arc_s`` seconds). The camera follows the base's position at the
heading its episode started with (:func:`episode_yaw`), so a turn shows as the robot turning in the picture;
``RenderCfg.follow_heading`` turns it with the robot's smoothed heading instead (:func:`follow_yaw`).

The GL context is headless: ``MUJOCO_GL`` when set (``egl`` or ``osmesa``), else EGL on a machine with an NVIDIA
device and OSMesa (software GL, ``libosmesa6``: ``make install`` installs it) on one without, EGL where OSMesa is
missing. When none can be had, :func:`open_renderer` raises :class:`NoGLError` (the video falls back to its stick
figure).
"""

from __future__ import annotations

import ctypes.util
import itertools
import math
import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from legged_manip.geometry import colored_spec
from legged_manip.robot import RobotDescription
from legged_manip.sim.mjcf import EE_SITE, GROUND, ROOT_JOINT, MujocoSimCfg
from legged_manip.sim.terrain import fractal_heights

GL_BACKENDS = ("egl", "osmesa")
"""Headless values of ``MUJOCO_GL`` the renderer can use."""
GOAL_RGBA = (0.92, 0.1, 0.1, 1.0)
"""Colour of the EE goal marker and of the line from the EE to it."""
GOAL_RADIUS = 0.05
"""Radius [m] of the EE goal marker (a little wider than the gripper, so that it shows around it)."""
GOAL_ALPHA = 0.7
"""Opacity of the EE goal marker (the gripper stays visible inside it)."""
COMMAND_RGBA = (0.1, 0.78, 0.2, 1.0)
"""Colour of the commanded-velocity arrow."""
MEASURED_RGBA = (0.85, 0.2, 0.75, 1.0)
"""Colour of the measured-velocity arrow."""
SKY_RGB = ((0.86, 0.88, 0.9), (0.55, 0.58, 0.62))
"""Sky gradient, top and horizon."""
GROUND_RGB = ((0.58, 0.57, 0.54), (0.47, 0.46, 0.43))
"""The two squares of the checkered ground."""
ARROW_GAP = 0.07
"""Height [m] of the commanded-velocity arrow above the measured one (both start above the base)."""
ARROW_WIDTH = 0.018
"""Shaft radius [m] of the velocity arrows, and radius of the ball at their start (a zero velocity shows as the
ball alone)."""
ARC_RADIUS = 0.3
"""Radius [m] of the commanded yaw-rate arc around the velocity arrows' start (the measured one: 0.8 of it)."""
ARC_SEGMENTS = 16
"""Straight pieces of a yaw-rate arc of half a turn (fewer for a shorter arc)."""
SHADOW_HALF_WIDTH = 5.0
"""Half width [m] of the square around the light's axis (through the robot) in which shadows are drawn."""
HFIELD_BASE = 0.2
"""Thickness [m] of a ground patch's base below the terrain's lowest point."""


class NoGLError(RuntimeError):
    """No headless OpenGL context could be made for MuJoCo's renderer."""


def _check(name: str, value: float, low: float, high: float) -> None:
    """Raise ValueError naming ``RenderCfg.<name>`` when ``value`` is not a finite number in [low, high]."""
    if not (math.isfinite(value) and low <= value <= high):
        raise ValueError(f"RenderCfg.{name}: {value!r} is outside [{low}, {high}]")


@dataclass(kw_only=True, frozen=True)
class RenderCfg:
    """Image size, camera and overlays of a rendered video."""

    width: int = 640
    """Image width [pixels] (even, for the MP4 encoder)."""
    height: int = 480
    """Image height [pixels] (even)."""
    distance: float = 1.9
    """Camera distance from the base [m]."""
    elevation: float = -32.0
    """Camera elevation [deg] (negative: from above; steep enough that the yaw-rate arcs read as arcs)."""
    azimuth: float = -105.0
    """Camera azimuth relative to the robot's heading [deg]: -105 looks at the robot's left side, a little from the
    front (0: from behind, looking along the heading; 180: from the front). The camera sits at the heading + 180 +
    azimuth, seen from the base."""
    follow_heading: bool = False
    """Turn the camera with the robot's smoothed heading (a turn then hardly shows); False: the camera follows the
    base's position only, at the heading each episode started with."""
    heading_tau_s: float = 1.0
    """With ``follow_heading``: time constant [s] of the camera's following of the heading (0: at once)."""
    arc_s: float = 3.0
    """Yaw-rate arc length per yaw rate [rad per rad/s]: the turn made in this many seconds (capped at 1.9 pi)."""
    arrow_s: float = 0.6
    """Arrow length per velocity [m per m/s]: the distance covered in this many seconds."""
    arrow_height: float = 0.5
    """Height of the measured-velocity arrow's start above the base origin [m] (the commanded one starts
    ``ARROW_GAP`` higher)."""
    shadows: bool = True
    """Draw shadows."""
    ground_half_width: float = 5.0
    """Half width [m] of the patch of rough ground drawn around the robot (beyond it, haze)."""
    ground_recentre: float = 1.5
    """Distance [m] along x or y from the patch centre at which the base gets a new patch."""
    haze: tuple[float, float] = (3.0, 5.5)
    """Distances [m] from the camera at which the haze starts and where it hides everything."""

    def __post_init__(self) -> None:
        """Validate every field (ValueError naming ``RenderCfg.<field>`` and its range)."""
        for name in ("width", "height"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 16 <= value <= 4096 and value % 2 == 0):
                raise ValueError(f"RenderCfg.{name}: {value!r} is not an even number of pixels in [16, 4096]")
        _check("distance", self.distance, 0.1, 100.0)
        _check("elevation", self.elevation, -90.0, 90.0)
        _check("azimuth", self.azimuth, -360.0, 360.0)
        _check("heading_tau_s", self.heading_tau_s, 0.0, 100.0)
        _check("arrow_s", self.arrow_s, 0.0, 10.0)
        _check("arc_s", self.arc_s, 0.0, 10.0)
        _check("arrow_height", self.arrow_height, -2.0, 2.0)
        _check("ground_half_width", self.ground_half_width, 0.5, 100.0)
        _check("ground_recentre", self.ground_recentre, 0.0, self.ground_half_width)
        if not (len(self.haze) == 2 and 0.0 <= self.haze[0] < self.haze[1] <= 1000.0):
            raise ValueError(f"RenderCfg.haze: {self.haze!r} is not a (start, end) pair with 0 <= start < end <= 1000")


def gl_backend() -> str:
    """The ``MUJOCO_GL`` backend to render with: the environment's, else ``egl`` with an NVIDIA device, else
    ``osmesa`` where its library is installed, else ``egl`` (Mesa's, which may render in software)."""
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        return chosen
    if Path("/dev/nvidiactl").exists():
        return "egl"
    return "osmesa" if ctypes.util.find_library("OSMesa") else "egl"


def _context_class(backend: str) -> type:
    """MuJoCo's GL context class of ``backend`` (imports its OpenGL platform)."""
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    elif backend == "glfw":
        from mujoco.glfw import GLContext
    else:
        raise NoGLError(f"MUJOCO_GL={backend!r} is not one of {[*GL_BACKENDS, 'glfw']}")
    return GLContext


@contextmanager
def _gl_context_class(cls: type) -> Iterator[None]:
    """Let ``mujoco.Renderer`` make a context of ``cls``: mujoco picks its context class once, from ``MUJOCO_GL``
    when it is first imported, which here happens (for the simulation) before any video is asked for."""
    from mujoco.rendering.classic import gl_context

    saved = getattr(gl_context, "GLContext", None)
    gl_context.GLContext = cls
    try:
        yield
    finally:
        gl_context.GLContext = saved


def open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of ``model`` on a headless context of :func:`gl_backend`.

    Raises:
        NoGLError: naming the backend and why, when the context or the renderer cannot be made.
    """
    backend = gl_backend()
    try:
        cls = _context_class(backend)
        with _gl_context_class(cls):
            return mujoco.Renderer(model, height=height, width=width)
    except NoGLError:
        raise
    except Exception as err:  # a missing library or display fails in ctypes, PyOpenGL or MuJoCo, each its own way
        raise NoGLError(f"MUJOCO_GL={backend}: {type(err).__name__}: {err}".strip()) from err


def ground_windows(path_xy: np.ndarray, recentre: float, spacing: float) -> list[tuple[float, float]]:
    """Centres of the ground patches for a base moving along ``path_xy`` (F, 2) [m]: a patch is centred on the grid
    of ``spacing`` [m] at the first frame, and a new one wherever the base gets more than ``recentre`` [m] (along x
    or y) from the centre of the last one."""
    centres: list[tuple[float, float]] = []
    for x, y in np.asarray(path_xy, dtype=np.float64).reshape(-1, 2):
        if not (math.isfinite(x) and math.isfinite(y)):
            continue  # a world the simulator found unstable reads NaN for a step
        if not centres or max(abs(x - centres[-1][0]), abs(y - centres[-1][1])) > recentre:
            centres.append((spacing * round(x / spacing), spacing * round(y / spacing)))
    return centres


def _add_ground_patch(spec: mujoco.MjSpec, heights: np.ndarray, field_half: tuple[float, float],
                      centre: tuple[float, float], half_width: float, k: int) -> None:
    """Add patch ``k``: the heightfield of ``heights`` (rows along y, columns along x, the field centred on the
    origin with half extents ``field_half`` [m]) within ``half_width`` [m] of ``centre`` (clipped to the field), in
    the ``mujoco`` backend's layout (:func:`~legged_manip.sim.mujoco_backend.build_world_spec`)."""
    nrow, ncol = heights.shape
    dx, dy = 2.0 * field_half[0] / (ncol - 1), 2.0 * field_half[1] / (nrow - 1)

    def cells(c: float, half: float, d: float, n: int) -> tuple[int, int]:
        lo = int(np.clip(math.floor((c - half_width + half) / d), 0, n - 2))
        hi = int(np.clip(math.ceil((c + half_width + half) / d), lo + 1, n - 1))
        return lo, hi

    j0, j1 = cells(centre[0], field_half[0], dx, ncol)
    i0, i1 = cells(centre[1], field_half[1], dy, nrow)
    patch = heights[i0:i1 + 1, j0:j1 + 1].astype(np.float64)
    low, span = float(patch.min()), max(float(patch.max() - patch.min()), 1e-6)  # MuJoCo rescales to [0, 1]
    name = f"ground_{k}"
    spec.add_hfield(name=name, size=[0.5 * dx * (j1 - j0), 0.5 * dy * (i1 - i0), span, HFIELD_BASE],
                    nrow=i1 - i0 + 1, ncol=j1 - j0 + 1, userdata=((patch - low) / span).reshape(-1).tolist())
    spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=name, material="ground",
                            pos=[-field_half[0] + 0.5 * dx * (j0 + j1), -field_half[1] + 0.5 * dy * (i0 + i1), low],
                            contype=0, conaffinity=0)


def render_spec(sim_cfg: Any, robot: RobotDescription, cfg: RenderCfg,
                centres: Sequence[tuple[float, float]] = ((0.0, 0.0),)) -> mujoco.MjSpec:
    """The MuJoCo model of one world of ``sim_cfg`` (a ``SimCfg``) dressed for rendering: the coloured robot
    (:func:`~legged_manip.geometry.colored_spec`), a checkered ground (flat: the plane; else one heightfield patch of
    the terrain's heights per centre of ``centres``, see :func:`ground_windows`), sky, a shadow-casting light
    following the robot, ``cfg``'s image size."""
    spec = colored_spec(robot, MujocoSimCfg(base_height=robot.init_base_height))
    spec.compiler.discardvisual = False  # it would drop the materials and textures below (the URDF's visual geoms
    # are gone from the spec already: MuJoCo's URDF reader leaves them out under this flag)
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=SKY_RGB[0], rgb2=SKY_RGB[1], width=256, height=256)
    spec.add_texture(name="checker", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=GROUND_RGB[0], rgb2=GROUND_RGB[1], width=64, height=64)
    material = spec.add_material(name="ground", texrepeat=[2.0, 2.0], texuniform=True, reflectance=0.0)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "checker"
    ground = spec.geom(GROUND)
    if sim_cfg.terrain.kind == "flat":
        ground.material = "ground"
        ground.rgba = [1.0, 1.0, 1.0, 1.0]
    else:
        spec.delete(ground)
        heights = fractal_heights(sim_cfg.terrain)
        half = (0.5 * sim_cfg.terrain.size[0], 0.5 * sim_cfg.terrain.size[1])
        for k, centre in enumerate(centres):
            _add_ground_patch(spec, heights, half, centre, cfg.ground_half_width, k)
    spec.body(robot.base_body).add_light(  # directional: a spot light's shadows speckle the rough ground
        name="sun", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[0.8, 0.5, 3.0], dir=[-0.8, -0.5, -3.0], castshadow=cfg.shadows, bulbradius=0.0,
        diffuse=[0.6, 0.6, 0.6], specular=[0.15, 0.15, 0.15], ambient=[0.0, 0.0, 0.0])
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    spec.visual.headlight.specular = [0.05, 0.05, 0.05]
    spec.visual.quality.shadowsize = 2048
    spec.visual.global_.offwidth, spec.visual.global_.offheight = cfg.width, cfg.height
    spec.visual.rgba.fog = [*SKY_RGB[1], 1.0]
    return spec


def follow_yaw(headings: Sequence[float], restarts: Sequence[bool], alpha: float) -> list[float]:
    """The camera's yaw [rad] per frame: each step moves ``alpha`` (in [0, 1]) of the way towards the frame's
    heading (the wrapped difference), and a frame that starts an episode takes its heading as it is."""
    out: list[float] = []
    for k, (heading, restart) in enumerate(zip(headings, restarts, strict=True)):
        if k == 0 or restart:
            out.append(heading)
            continue
        diff = math.remainder(heading - out[-1], 2.0 * math.pi)
        out.append(out[-1] + alpha * diff)
    return out


def episode_yaw(headings: Sequence[float], restarts: Sequence[bool]) -> list[float]:
    """The camera's yaw [rad] per frame when it does not turn with the robot: the heading of the episode's first
    frame (the first frame, and each frame that starts an episode), held until the next episode."""
    out: list[float] = []
    for k, (heading, restart) in enumerate(zip(headings, restarts, strict=True)):
        out.append(heading if k == 0 or restart else out[-1])
    return out


def yaw_arc(centre: np.ndarray, heading: float, yaw_rate: float, arc_s: float,
            radius: float = ARC_RADIUS) -> np.ndarray:
    """(K + 1, 3) points of the yaw-rate arc: a horizontal circle arc around ``centre`` of ``radius`` [m], from the
    heading ``heading`` [rad] through ``yaw_rate * arc_s`` [rad] (counter-clockwise for a positive rate; at most
    1.9 pi), in ``ARC_SEGMENTS`` pieces per half turn; a single point at a zero rate."""
    sweep = float(np.clip(yaw_rate * arc_s, -1.9 * math.pi, 1.9 * math.pi))
    pieces = max(1, math.ceil(abs(sweep) / math.pi * ARC_SEGMENTS)) if sweep else 0
    angles = heading + np.linspace(0.0, sweep, pieces + 1)
    return np.stack([centre[0] + radius * np.cos(angles), centre[1] + radius * np.sin(angles),
                     np.full_like(angles, centre[2])], axis=-1)


class RobotScene:
    """One world as a MuJoCo model: set a simulated pose (:meth:`set_pose`), then :meth:`render` it."""

    def __init__(self, sim_cfg: Any, robot: RobotDescription, cfg: RenderCfg | None = None,
                 path_xy: np.ndarray | None = None) -> None:
        """Compile the model of one world of ``sim_cfg`` (a ``SimCfg``) for ``robot``, with the rough ground's patches
        along ``path_xy`` (F, 2), the base positions [m] it will be drawn at (None: one patch at the origin); no GL
        context yet."""
        self.cfg = cfg = cfg or RenderCfg()
        self.robot = robot
        centres = [(0.0, 0.0)]
        if path_xy is not None and sim_cfg.terrain.kind != "flat":
            centres = ground_windows(path_xy, cfg.ground_recentre, sim_cfg.terrain.horizontal_scale)
        self.model = m = render_spec(sim_cfg, robot, cfg, centres).compile()
        self.data = mujoco.MjData(m)
        self._root_adr = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, ROOT_JOINT)])
        self._joint_adr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]
                                    for name in robot.all_joints])
        """qpos address of each joint, in policy order."""
        patches = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"ground_{k}") for k in range(len(centres))]
        self._patches = np.array([g for g in patches if g >= 0], dtype=int)
        """Geom ids of the rough ground's patches (none on flat ground)."""
        self._centres = np.asarray(centres)[: len(self._patches)]
        m.vis.map.fogstart, m.vis.map.fogend = (d / m.stat.extent for d in cfg.haze)
        m.vis.map.shadowclip = SHADOW_HALF_WIDTH / m.stat.extent
        self._renderer: mujoco.Renderer | None = None
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0  # the foot and EE sites stay hidden

    def set_pose(self, root_pos: np.ndarray, root_quat: np.ndarray, joint_pos: np.ndarray) -> None:
        """Pose the robot: ``root_pos`` (3,) [m], ``root_quat`` (4,) xyzw, ``joint_pos`` (J,) in policy order; then
        ``mj_forward`` (kinematics; nothing is stepped)."""
        q = self.data.qpos
        q[self._root_adr:self._root_adr + 3] = root_pos
        x, y, z, w = (float(v) for v in root_quat)
        q[self._root_adr + 3:self._root_adr + 7] = (w, x, y, z)
        q[self._joint_adr] = joint_pos
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def site_pos(self, name: str) -> np.ndarray:
        """(3,) world position [m] of site ``name`` at the current pose (``ee``, or a foot link's name)."""
        return self.data.site(name).xpos.copy()

    def ee_pos(self) -> np.ndarray:
        """(3,) end-effector position [m] at the current pose."""
        return self.site_pos(EE_SITE)

    def foot_pos(self) -> np.ndarray:
        """(L, 3) foot centres [m] at the current pose, legs in the robot's order."""
        return np.stack([self.site_pos(foot) for foot in self.robot.foot_bodies])

    @property
    def num_patches(self) -> int:
        """Patches of rough ground in the model (0 on flat ground)."""
        return len(self._patches)

    def open(self) -> None:
        """Make the GL context and the renderer (raises :class:`NoGLError` when there is no GL)."""
        if self._renderer is None:
            self._renderer = open_renderer(self.model, self.cfg.width, self.cfg.height)

    def render(self, *, goal: np.ndarray, ee: np.ndarray, command_velocity: np.ndarray,
               measured_velocity: np.ndarray, camera_yaw: float, heading: float = 0.0, command_yaw_rate: float = 0.0,
               measured_yaw_rate: float = 0.0) -> np.ndarray:
        """The (H, W, 3) uint8 image of the current pose with the EE goal, the line from ``ee`` to it, the commanded
        and measured base velocities (world frame, (3,) [m/s]; their horizontal parts are drawn) as arrows, the
        commanded and measured yaw rates [rad/s] as arcs from the base's ``heading`` [rad] (:func:`yaw_arc`), seen
        by the camera following the base at ``camera_yaw`` [rad]."""
        self.open()
        assert self._renderer is not None
        base = self.data.body(self.robot.base_body).xpos.copy()
        if len(self._patches):  # show the patch centred nearest the base; MuJoCo skips geoms of alpha 0
            nearest = int(np.abs(self._centres - base[:2]).max(axis=1).argmin())
            self.model.geom_rgba[self._patches, 3] = 0.0
            self.model.geom_rgba[self._patches[nearest], 3] = 1.0
        cam = self._camera
        cam.lookat[:] = base + np.array([0.0, 0.0, 0.1])
        cam.distance, cam.elevation = self.cfg.distance, self.cfg.elevation
        cam.azimuth = math.degrees(camera_yaw) + self.cfg.azimuth
        self._renderer.update_scene(self.data, camera=cam, scene_option=self._option)
        scene = self._renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.cfg.shadows
        scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = True
        _add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, (*GOAL_RGBA[:3], GOAL_ALPHA), pos=goal, size=GOAL_RADIUS)
        _add_connector(scene, mujoco.mjtGeom.mjGEOM_LINE, GOAL_RGBA, ee, goal, width=2.0)
        arrows = ((command_velocity, command_yaw_rate, COMMAND_RGBA, ARROW_GAP),
                  (measured_velocity, measured_yaw_rate, MEASURED_RGBA, 0.0))
        for (velocity, yaw_rate, rgba, dz), radius in zip(arrows, (ARC_RADIUS, 0.8 * ARC_RADIUS), strict=True):
            start = base + np.array([0.0, 0.0, self.cfg.arrow_height + dz])
            tip = start + self.cfg.arrow_s * np.array([velocity[0], velocity[1], 0.0])
            _add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, rgba, pos=start, size=ARROW_WIDTH)  # seen at zero too
            if np.linalg.norm(tip - start) > ARROW_WIDTH:
                _add_connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, rgba, start, tip, width=ARROW_WIDTH)
            arc = yaw_arc(start, heading, yaw_rate, self.cfg.arc_s, radius)
            for a, b in itertools.pairwise(arc[:-1]):
                _add_connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, rgba, a, b, width=0.7 * ARROW_WIDTH)
            if len(arc) >= 2:  # the last piece is the arrowhead: which way it turns
                _add_connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, rgba, arc[-2], arc[-1], width=ARROW_WIDTH)
        return self._renderer.render()

    def close(self) -> None:
        """Free the renderer and its GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _new_geom(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    """The scene's next free geom slot, counted in (None when the scene is full)."""
    if scene.ngeom >= scene.maxgeom:
        return None
    scene.ngeom += 1
    return scene.geoms[scene.ngeom - 1]


def _add_geom(scene: mujoco.MjvScene, kind: mujoco.mjtGeom, rgba: tuple[float, ...], *, pos: np.ndarray,
              size: float) -> None:
    """Append a marker geom of type ``kind`` and radius ``size`` [m] at ``pos`` to ``scene``."""
    geom = _new_geom(scene)
    if geom is not None:
        mujoco.mjv_initGeom(geom, kind, np.array([size, size, size]), np.asarray(pos, dtype=np.float64),
                            np.eye(3).reshape(-1), np.asarray(rgba, dtype=np.float32))


def _add_connector(scene: mujoco.MjvScene, kind: mujoco.mjtGeom, rgba: tuple[float, ...], start: np.ndarray,
                   end: np.ndarray, width: float) -> None:
    """Append a line or arrow geom from ``start`` to ``end`` (``width``: pixels for a line, metres for an arrow)."""
    geom = _new_geom(scene)
    if geom is not None:
        mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.eye(3).reshape(-1),
                            np.asarray(rgba, dtype=np.float32))
        mujoco.mjv_connector(geom, kind, width, np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64))


__all__ = ["COMMAND_RGBA", "GL_BACKENDS", "GOAL_RGBA", "MEASURED_RGBA", "NoGLError", "RenderCfg", "RobotScene",
           "episode_yaw", "follow_yaw", "gl_backend", "ground_windows", "open_renderer", "render_spec", "yaw_arc"]
