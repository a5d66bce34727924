"""A scripted open-loop trot: what the simulated robot can do without a policy.

    python -m legged_manip.gaits [--terrain flat|rough|reference] [--command VX] [--gait HZ THIGH CALF ...]
    python -m legged_manip.gaits --backend mujoco ...     # the same task env on the MuJoCo C backend
    python -m legged_manip.gaits --sim mujoco [--arm-kp KP --arm-kd KD] [--gait HZ THIGH CALF ...]

It answers two questions a learning curve cannot: does the simulator let this robot walk at all (contacts,
friction, PD gains and action scales), and what does the task's reward pay for a gait against standing still
(``python -m legged_manip.diagnose <task> --actions trot``, ``docs/fidelity.md``)? The diagonal legs move together
(front-right with rear-left); each thigh swings as a sine and each calf flexes during the half period its foot
swings forward, lifting it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from dataclasses import dataclass
from typing import Annotated, Any

import torch

from confcheck import ConfigError, Range, validate
from legged_manip.robot import RobotDescription
from legged_manip.sim.config import BACKENDS, TERRAIN_KINDS


@dataclass(kw_only=True, frozen=True)
class TrotCfg:
    """An open-loop trot around the default leg pose."""

    frequency_hz: Annotated[float, Range(0.0, 10.0, low_open=True)] = 2.0
    """Stride frequency [Hz]."""
    thigh_amplitude: Annotated[float, Range(0.0, 1.0)] = 0.3
    """Thigh swing amplitude [rad] (forward walking swings the foot forward while it is lifted)."""
    calf_lift: Annotated[float, Range(0.0, 1.5)] = 0.6
    """Peak extra calf flexion in swing [rad]."""
    ramp_s: Annotated[float, Range(0.0, 60.0)] = 1.0
    """The amplitudes grow linearly from 0 over this time [s] (no jump at the start)."""

    def __post_init__(self) -> None:
        """Check the declared bounds (a ConfigError naming ``--gait``'s field)."""
        validate(self, "gait")


def trot_phases(robot: RobotDescription) -> torch.Tensor:
    """(num_legs,) phase of each leg [rad]: 0 for the legs whose nominal foot x and y have opposite signs
    (front-right and rear-left), pi for the other diagonal."""
    return torch.tensor([0.0 if x * y < 0.0 else math.pi for x, y in robot.nominal_feet_xy])


def trot_offsets(t: float, robot: RobotDescription, cfg: TrotCfg = TrotCfg()) -> torch.Tensor:
    """(num_leg_joints,) leg joint-target offsets [rad] from the default pose at time ``t`` [s], policy order.

    Hips stay at 0; thigh ``-A sin(2 pi f t + phase)``; calf ``-L max(0, cos(2 pi f t + phase))`` (flexed while
    the thigh swings forward); both scaled by ``min(1, t / ramp_s)``.
    """
    ramp = 1.0 if cfg.ramp_s == 0.0 else min(1.0, t / cfg.ramp_s)
    angle = 2.0 * math.pi * cfg.frequency_hz * t + trot_phases(robot)
    offsets = torch.zeros(robot.num_legs, len(robot.leg_joint_kinds))
    offsets[:, robot.leg_joint_kinds.index("thigh")] = -ramp * cfg.thigh_amplitude * torch.sin(angle)
    offsets[:, robot.leg_joint_kinds.index("calf")] = -ramp * cfg.calf_lift * torch.cos(angle).clamp(min=0.0)
    return offsets.reshape(-1)


DEFAULT_GAITS: tuple[tuple[float, float, float], ...] = ((2.0, 0.3, 0.6), (3.0, 0.3, 0.6), (2.0, 0.15, 0.6),
                                                        (2.0, 0.3, 0.3))
"""(frequency [Hz], thigh amplitude [rad], calf lift [rad]) of the rows of ``python -m legged_manip.gaits``: the
default trot, faster, shorter strides, and a low lift (stepping in place)."""
SETTLE_S = 2.0
"""Time before the measured window [s] (the ramp and the first strides)."""
MEASURE_S = 4.0
"""Measured time [s]."""
FALL_HEIGHT = 0.15
"""Base height [m] under which a MuJoCo C robot counts as fallen."""


def newton_rows(gaits: tuple[tuple[float, float, float], ...], terrain: str, command: float,
                backend: str = "newton") -> list[dict[str, Any]]:
    """Standing still and each gait in the default task's env on ``backend`` (``newton``, or ``mujoco``: the same env
    on MuJoCo C worlds; one world each, no randomization or pushes, the
    velocity command ``(command, 0)`` held, the penalties at full weight, falls only beyond 1 rad): per row the mean
    v_x [m/s], the largest roll or pitch [rad] and the mean per step of each loco term and of their sum, in
    pre-divisor units (x100), over the measured window, and whether the world fell (was reset) at any time."""
    from legged_manip import math_utils as mu
    from legged_manip.evaluate.drive import CommandDriver, evaluation_env_cfg
    from legged_manip.tasks.registry import get_task, make_env

    n = len(gaits) + 1
    base = get_task("widow_go1").env_cfg_factory(num_envs=n, device="cpu")
    base = dataclasses.replace(base, rewards=dataclasses.replace(base.rewards, penalty_ramp_steps=0))
    cfg = evaluation_env_cfg(base, num_envs=n, device="cpu", seed=0, terrain=terrain, randomize_dynamics=False,
                             episode_length_s=30.0, fall_tilt=1.0, backend=backend)
    env = make_env(cfg)
    driver = CommandDriver(env)
    scale = torch.tensor(cfg.control.leg_delta_range)
    loco = [t.name for t in env.reward_terms if t.stream == "loco"]
    home = torch.tensor((0.5, 0.35, 0.0)).expand(n, 3)
    sums = {name: torch.zeros(n) for name in loco}
    v_x, tilt, count = torch.zeros(n), torch.zeros(n), 0
    fell = torch.zeros(n, dtype=torch.bool)
    with torch.inference_mode():
        for k in range(round((SETTLE_S + MEASURE_S) / env.dt)):
            t = k * env.dt
            driver.set_goal_sphere(home)
            driver.set_velocity(torch.tensor([command, 0.0]))
            a = torch.zeros(n, env.num_actions)
            for i, (hz, thigh, calf) in enumerate(gaits, start=1):  # world 0 stands
                offsets = trot_offsets(t, env.robot, TrotCfg(frequency_hz=hz, thigh_amplitude=thigh, calf_lift=calf))
                a[i, env.robot.leg_slice] = offsets / scale
            _, _, dones, _ = env.step(a)
            fell |= dones
            if t >= SETTLE_S:
                for name in loco:
                    sums[name] += env.step_info["contributions"][name]
                roll, pitch, _ = mu.euler_xyz_from_quat(env.sim.root_quat)
                tilt = torch.maximum(tilt, torch.maximum(roll.abs(), pitch.abs()))
                v_x += mu.quat_rotate_inverse(env.sim.root_quat, env.sim.root_lin_vel_w)[:, 0]
                count += 1
    rows = []
    for i, gait in enumerate((None, *gaits)):
        terms = {name: 100.0 * float(sums[name][i]) / count for name in loco}
        rows.append({"gait": gait, "v_x": float(v_x[i]) / count, "tilt": float(tilt[i]), "terms": terms,
                     "loco": sum(terms.values()), "fell": bool(fell[i])})
    return rows


def mujoco_rows(gaits: tuple[tuple[float, float, float], ...], arm_kp: float, arm_kd: float) -> list[dict[str, Any]]:
    """Each gait in MuJoCo C (flat ground, the default robot, the arm's PD gains given): mean v_x [m/s] and mean
    |yaw rate| [rad/s] over the measured window, and whether it fell at any time (roll or pitch beyond 1 rad, or
    the base below :data:`FALL_HEIGHT`)."""
    import numpy as np

    from legged_manip.robot import get_robot
    from legged_manip.sim2sim.mujoco_robot import MujocoRobot, MujocoSimCfg

    rows = []
    for hz, thigh, calf in gaits:
        robot = MujocoRobot(get_robot("widow_go1"), MujocoSimCfg(arm_kp=arm_kp, arm_kd=arm_kd))
        robot.reset()
        legs = robot.robot.leg_slice
        trot = TrotCfg(frequency_hz=hz, thigh_amplitude=thigh, calf_lift=calf)
        v_x, yaw, fell = [], [], False
        for k in range(round((SETTLE_S + MEASURE_S) / robot.dt)):
            action = np.zeros(robot.robot.num_actuated)
            action[legs] = trot_offsets(k * robot.dt, robot.robot, trot).numpy() / robot.action_scale[legs]
            robot.step(action)
            roll, pitch, _ = robot.roll_pitch_yaw()
            fell |= max(abs(roll), abs(pitch)) > 1.0 or robot.base_pos[2] < FALL_HEIGHT
            if k * robot.dt >= SETTLE_S:
                v_x.append(robot.base_lin_vel_b[0])
                yaw.append(abs(robot.base_ang_vel_b[2]))
        rows.append({"gait": (hz, thigh, calf), "v_x": float(np.mean(v_x)), "yaw_rate": float(np.mean(yaw)),
                     "fell": bool(fell)})
    return rows


def _gait_name(gait: tuple[float, float, float] | None) -> str:
    return "standing" if gait is None else f"trot {gait[0]:g} Hz, thigh {gait[1]:g}, calf {gait[2]:g}"


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Command-line entry point: print the table of :func:`newton_rows` or :func:`mujoco_rows`; returns its rows."""
    p = argparse.ArgumentParser(prog="python -m legged_manip.gaits", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sim", choices=("newton", "mujoco"), default="newton")
    p.add_argument("--terrain", choices=TERRAIN_KINDS, default="flat", help="ground (newton)")
    p.add_argument("--backend", choices=BACKENDS, default="newton",
                   help="simulation backend of the task env (newton; mujoco: MuJoCo C worlds on CPU threads)")
    p.add_argument("--command", type=float, default=0.5, metavar="VX", help="held v_x command [m/s] (newton)")
    p.add_argument("--gait", type=float, nargs=3, action="append", metavar=("HZ", "THIGH", "CALF"), default=None,
                   help="a trot (frequency [Hz], thigh amplitude [rad], calf lift [rad]); repeat for several")
    p.add_argument("--arm-kp", type=float, default=5.0, help="arm PD stiffness (mujoco)")
    p.add_argument("--arm-kd", type=float, default=0.5, help="arm PD damping (mujoco)")
    ns = p.parse_args(argv)
    gaits = tuple(tuple(g) for g in ns.gait) if ns.gait else DEFAULT_GAITS
    try:
        for hz, thigh, calf in gaits:
            TrotCfg(frequency_hz=hz, thigh_amplitude=thigh, calf_lift=calf)
    except ConfigError as err:
        raise SystemExit(f"error: {err}") from None
    window = f"measured {SETTLE_S:g}-{SETTLE_S + MEASURE_S:g} s"
    if ns.sim == "mujoco":
        rows = mujoco_rows(gaits, ns.arm_kp, ns.arm_kd)
        print(f"MuJoCo C, flat, arm Kp {ns.arm_kp:g} Kd {ns.arm_kd:g}, {window}")
        print("| gait | v_x [m/s] | mean abs yaw rate [rad/s] |\n|---|---|---|")
        for r in rows:
            print(f"| {_gait_name(r['gait'])} | {r['v_x']:.2f} | {r['yaw_rate']:.2f} |")
        return rows
    rows = newton_rows(gaits, ns.terrain, ns.command, ns.backend)
    names = list(rows[0]["terms"])
    simulator = "Newton" if ns.backend == "newton" else "MuJoCo C worlds (--backend mujoco)"
    print(f"{simulator}, {ns.terrain}, v_x command {ns.command:g} m/s, penalties at full weight, no randomization, "
          f"{window}; loco terms per step x100")
    print("| gait | v_x [m/s] | largest tilt [rad] | " + " | ".join(names) + " | loco per step |")
    print("|---" * (len(names) + 4) + "|")
    for r in rows:
        print(f"| {_gait_name(r['gait'])} | {r['v_x']:+.2f} | {r['tilt']:.2f} | "
              + " | ".join(f"{r['terms'][k]:+.3f}" for k in names) + f" | {r['loco']:+.3f} |")
    return rows


if __name__ == "__main__":
    from legged_manip.cli import run_main

    run_main(main, sys.argv[1:])
