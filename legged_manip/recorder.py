"""The rerun recording of a replay: a 3-D scene of the first worlds and time series of commands and errors.

Entities, for the first ``num_recorded`` worlds ``i``: ``world/env_<i>/robot/<body>`` (the pose of each simulated
body, one per name of the simulator's ``body_names``) with the body's collision primitives below it, static, in its
frame: ``boxes``, ``cylinders``, ``spheres``, ``capsules`` (``legged_manip.geometry``: the URDF's primitives on the
bodies the simulator keeps, the legs and the arm in two colours); ``world/env_<i>/bodies``, ``links``, ``trunk``,
``feet``, ``ee``, ``ee_goal``, ``ee_trajectory``, ``ee_goal_trajectory``; ``world/terrain`` (static);
``plots/env_<i>/`` ``lin_vel_x/{command,measured}``, ``ang_vel_yaw/{command,measured}``, ``error/<name>`` and
``episodes`` (text). Timelines ``step`` (policy steps) and ``sim_time``. Open a file with ``rerun FILE.rrd``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

APP_ID = "legged_manip_play"
"""Application id of the recordings."""
TRUNK_HALF_SIZE = (0.3762 / 2.0, 0.0935 / 2.0, 0.114 / 2.0)
"""Half extents of the Go1 trunk collision box [m] (URDF)."""
PRIMITIVE_ENTITIES = {"box": "boxes", "cylinder": "cylinders", "sphere": "spheres", "capsule": "capsules"}
"""Primitive kind (``legged_manip.geometry.Primitive.kind``) -> the entity below ``world/env_<i>/robot/<body>``."""


class Recorder:
    """The rerun recording: 3-D scene of the first worlds and time series of commands and errors."""

    def __init__(self, env: Any, num_recorded: int, trail: int, out: Path | None, spawn: bool) -> None:
        """Open the stream (a viewer when ``spawn``, else the file ``out``) and log the static scene."""
        import rerun as rr

        self.rr = rr
        self.env = env
        self.n = min(num_recorded, env.num_envs)
        self.trail = trail
        self.rec = rr.RecordingStream(APP_ID)
        if spawn:
            self.rec.spawn()
        else:
            assert out is not None
            out.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(out)
        self.ee_trail: list[list[list[float]]] = [[] for _ in range(self.n)]
        self.goal_trail: list[list[list[float]]] = [[] for _ in range(self.n)]
        self.links = self._skeleton()
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_terrain()
        self._log_primitives()

    def _skeleton(self) -> list[tuple[int, int]]:
        """Parent-child body pairs of one world (empty when the model does not expose its joints)."""
        from legged_manip.video import skeleton_links

        return skeleton_links(self.env.sim)

    def _log_terrain(self) -> None:
        """A coarse mesh of the ground around the recorded worlds (static)."""
        rr, sim = self.rr, self.env.sim
        if self.n == 0:
            return
        xy = sim.root_pos[: self.n, :2].detach().cpu()
        lo, hi = xy.min(0).values - 4.0, xy.max(0).values + 4.0
        res = 0.1
        nx, ny = int((hi[0] - lo[0]) / res) + 1, int((hi[1] - lo[1]) / res) + 1
        gx = torch.linspace(float(lo[0]), float(hi[0]), nx)
        gy = torch.linspace(float(lo[1]), float(hi[1]), ny)
        grid = torch.stack(torch.meshgrid(gx, gy, indexing="ij"), dim=-1).reshape(-1, 2)
        z = sim.terrain_height(grid.to(sim.device)).detach().cpu().reshape(-1, 1)
        vertices = torch.cat((grid, z), dim=-1).numpy()
        idx = torch.arange(nx * ny).reshape(nx, ny)
        a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
        tris = torch.cat((torch.stack((a, b, c), -1).reshape(-1, 3), torch.stack((a, c, d), -1).reshape(-1, 3)))
        self.rec.log("world/terrain", rr.Mesh3D(vertex_positions=vertices, triangle_indices=tris.numpy(),
                                                albedo_factor=[120, 120, 110, 255]), static=True)

    def _log_primitives(self) -> None:
        """The collision primitives of every body of the recorded worlds, static, in their bodies' frames."""
        from legged_manip.geometry import robot_primitives

        sim = self.env.sim
        by_body: dict[str, dict[str, list[Any]]] = {}
        for prim in robot_primitives(sim.robot):
            by_body.setdefault(prim.body, {}).setdefault(prim.kind, []).append(prim)
        for i in range(self.n):
            for body, kinds in by_body.items():
                for kind, prims in kinds.items():
                    self.rec.log(f"world/env_{i}/robot/{body}/{PRIMITIVE_ENTITIES[kind]}",
                                 primitives_archetype(self.rr, kind, prims), static=True)
        names = list(sim.body_names)
        self._posed = [(b, names.index(b)) for b in by_body if b in names]
        """(name, index in ``body_names``) of the bodies posed at each step."""

    def log_step(self, step: int, errors: dict[str, torch.Tensor]) -> None:
        """Log the current state of the recorded worlds at ``step`` (``errors``: per-step values per env)."""
        if self.n == 0:
            return
        from legged_manip import math_utils as mu

        rr, env, sim, n = self.rr, self.env, self.env.sim, self.n
        self.rec.set_time("step", sequence=step)
        self.rec.set_time("sim_time", duration=step * float(env.dt))
        body = sim.body_pos[:n].detach().cpu()
        feet = sim.foot_pos()[:n].detach().cpu()
        ee = sim.ee_pos()[:n].detach().cpu()
        goal = env.ee_goal_world()[:n].detach().cpu()
        root_pos, root_quat = sim.root_pos[:n].detach().cpu(), sim.root_quat[:n].detach().cpu()
        lin_b = mu.quat_rotate_inverse(sim.root_quat, sim.root_lin_vel_w)[:n].detach().cpu()
        ang_b = mu.quat_rotate_inverse(sim.root_quat, sim.root_ang_vel_w)[:n].detach().cpu()
        body_quat = sim.body_quat[:n].detach().cpu()
        cmds = env.vel_commands[:n].detach().cpu()
        calves = list(sim.body_idx.calves)
        gripper = sim.body_idx.gripper
        err = {k: v[:n].detach().cpu() for k, v in errors.items()}
        for i in range(n):
            p = f"world/env_{i}"
            for name, k in self._posed:
                self.rec.log(f"{p}/robot/{name}", rr.Transform3D(
                    translation=body[i, k].numpy(), quaternion=rr.Quaternion(xyzw=body_quat[i, k].numpy())))
            segments = [[body[i, a].tolist(), body[i, b].tolist()] for a, b in self.links]
            segments += [[body[i, c].tolist(), feet[i, k].tolist()] for k, c in enumerate(calves)]
            segments.append([body[i, gripper].tolist(), ee[i].tolist()])
            self.rec.log(f"{p}/bodies", rr.Points3D(body[i].numpy(), radii=0.015, colors=[230, 230, 230]))
            self.rec.log(f"{p}/links", rr.LineStrips3D(segments, radii=0.008, colors=[90, 140, 230]))
            self.rec.log(f"{p}/trunk", rr.Boxes3D(half_sizes=[TRUNK_HALF_SIZE], centers=[root_pos[i].numpy()],
                                                  quaternions=[rr.Quaternion(xyzw=root_quat[i].numpy())],
                                                  colors=[90, 140, 230]))
            self.rec.log(f"{p}/feet", rr.Points3D(feet[i].numpy(), radii=0.02, colors=[60, 60, 60]))
            self.rec.log(f"{p}/ee", rr.Points3D([ee[i].numpy()], radii=0.02, colors=[40, 120, 255]))
            self.rec.log(f"{p}/ee_goal", rr.Points3D([goal[i].numpy()], radii=0.03, colors=[255, 60, 60]))
            self.ee_trail[i] = (self.ee_trail[i] + [ee[i].tolist()])[-self.trail:] if self.trail else []
            self.goal_trail[i] = (self.goal_trail[i] + [goal[i].tolist()])[-self.trail:] if self.trail else []
            if len(self.ee_trail[i]) >= 2:
                self.rec.log(f"{p}/ee_trajectory", rr.LineStrips3D([self.ee_trail[i]], radii=0.005,
                                                                   colors=[40, 120, 255]))
                self.rec.log(f"{p}/ee_goal_trajectory", rr.LineStrips3D([self.goal_trail[i]], radii=0.004,
                                                                        colors=[255, 60, 60]))
            s = f"plots/env_{i}"
            self.rec.log(f"{s}/lin_vel_x/command", rr.Scalars(float(cmds[i, 0])))
            self.rec.log(f"{s}/lin_vel_x/measured", rr.Scalars(float(lin_b[i, 0])))
            self.rec.log(f"{s}/ang_vel_yaw/command", rr.Scalars(float(cmds[i, 1])))
            self.rec.log(f"{s}/ang_vel_yaw/measured", rr.Scalars(float(ang_b[i, 2])))
            for name, values in err.items():
                self.rec.log(f"{s}/error/{name}", rr.Scalars(float(values[i])))

    def episode_end(self, env_id: int, text: str) -> None:
        """Clear the trajectories of a recorded world whose episode ended, and log ``text`` (its result)."""
        if env_id >= self.n:
            return
        self.ee_trail[env_id] = []
        self.goal_trail[env_id] = []
        self.rec.log(f"plots/env_{env_id}/episodes", self.rr.TextLog(text))

    def close(self) -> None:
        """Flush and close the stream."""
        self.rec.flush()
        self.rec.disconnect()


def primitives_archetype(rr: Any, kind: str, prims: list[Any]) -> Any:
    """The rerun archetype of primitives ``prims`` (``legged_manip.geometry.Primitive``) of one ``kind``, solid."""
    from legged_manip.geometry import rgba_u8

    centers = [p.pos for p in prims]
    quats = [rr.Quaternion(xyzw=p.quat) for p in prims]
    colors = [rgba_u8(p.rgba) for p in prims]
    if kind == "box":
        return rr.Boxes3D(half_sizes=[p.size for p in prims], centers=centers, quaternions=quats, colors=colors,
                          fill_mode="solid")
    if kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[[p.size[0]] * 3 for p in prims], centers=centers, colors=colors,
                               fill_mode="solid")
    lengths, radii = [2.0 * p.size[1] for p in prims], [p.size[0] for p in prims]
    if kind == "cylinder":
        return rr.Cylinders3D(lengths=lengths, radii=radii, centers=centers, quaternions=quats, colors=colors,
                              fill_mode="solid")
    if kind == "capsule":  # rerun's capsule starts at its translation and runs along its +z
        starts = [np.asarray(p.pos) - _rotate_z(p.quat, p.size[1]) for p in prims]
        return rr.Capsules3D(lengths=lengths, radii=radii, translations=starts, quaternions=quats, colors=colors)
    raise ValueError(f"no rerun archetype for primitives of kind {kind!r}")


def _rotate_z(quat_xyzw: tuple[float, ...], length: float) -> np.ndarray:
    """The vector ``length`` along the local z axis of orientation ``quat_xyzw``, in the parent frame."""
    x, y, z, w = quat_xyzw
    return length * np.array([2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)])
