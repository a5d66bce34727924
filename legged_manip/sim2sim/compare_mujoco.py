"""The MuJoCo C model against the Newton one: the same start, the same controller, side by side.

    python -m legged_manip.sim2sim.compare_mujoco <run-dir> [--seconds 6] [--policy FILE]

Builds the run's Newton env (one world, CPU, flat ground, randomization off; ``evaluate commands``' settings) and
the MuJoCo model of :mod:`legged_manip.sim2sim.mujoco_robot`, puts both at the same state (base ``reset.base_height``
up at the default pose, level, at rest), and steps both with action zero and then with the exported policy (one
:class:`~legged_manip.deploy.runtime.PolicyRuntime` per simulator, the EE goal held at ``home_sphere``, velocity
command zero). It prints the total masses and, per controller, the base heights, the EE errors and the largest
joint difference at a few times. Imports the Newton simulator (minutes with a cold kernel cache).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from legged_manip.cli import run_main


def compare(run_dir: str | Path, seconds: float = 6.0, policy: Path | None = None) -> dict[str, Any]:
    """Step the Newton env and the MuJoCo model side by side; returns per controller (``zero``, ``policy``) the
    per-step ``height_newton``, ``height_mujoco``, ``ee_error_newton``, ``ee_error_mujoco`` [m] and
    ``joint_difference`` (largest |q_newton - q_mujoco|), and ``mass_newton``, ``mass_mujoco`` [kg]."""
    import torch

    from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime
    from legged_manip.evaluate.commands import CommandsEvalCfg
    from legged_manip.evaluate.drive import CommandDriver, evaluation_env_cfg
    from legged_manip.runs import load_run_args
    from legged_manip.sim2sim.mujoco_robot import MujocoRobot, MujocoSimCfg
    from legged_manip.sim2sim.run import read_robot
    from legged_manip.tasks.registry import make_env

    run_args = load_run_args(Path(run_dir))
    cfg = evaluation_env_cfg(run_args.env, num_envs=1, device="cpu", seed=0, terrain="flat",
                             randomize_dynamics=False, episode_length_s=seconds + 10.0)
    env = make_env(cfg, task=run_args.task)
    driver = CommandDriver(env)
    mj = MujocoRobot(env.robot, MujocoSimCfg.from_env_cfg(cfg))
    home = np.asarray(CommandsEvalCfg().home_sphere, dtype=np.float32)
    deploy = DeployCfg(action_clip=cfg.control.action_clip, finger_opening=cfg.sim.resolved_pd.finger_opening)
    policy = policy or Path(run_dir) / "exported" / "policy.onnx"
    steps = round(seconds / env.dt)
    out: dict[str, Any] = {"mass_newton": env.sim.total_mass, "mass_mujoco": mj.total_mass}
    for mode in ("zero", "policy"):
        env.reset()
        pose = torch.tensor([[0.0, 0.0, cfg.reset.base_height, 0.0, 0.0, 0.0, 1.0]])
        env.sim.reset_worlds(torch.ones(1, dtype=torch.bool), pose, torch.zeros(1, 6),
                             env.default_joint_pos.unsqueeze(0).clone(), torch.zeros(1, env.robot.num_joints))
        env.sim.q_target.copy_(env.default_q)
        mj.reset()
        runtimes = [PolicyRuntime.from_file(policy, deploy, env.robot) for _ in range(2)]
        spec = runtimes[0].spec
        rows: dict[str, list[float]] = {k: [] for k in ("height_newton", "height_mujoco", "ee_error_newton",
                                                        "ee_error_mujoco", "joint_difference")}
        with torch.no_grad():
            for k in range(steps):
                driver.set_goal_sphere(torch.as_tensor(home).unsqueeze(0))
                driver.set_velocity(torch.zeros(2))
                a_newton = np.zeros(env.robot.num_actuated)
                a_mujoco = np.zeros(env.robot.num_actuated)
                if mode == "policy":
                    targets = runtimes[0].step(read_robot(env), episode_start=k == 0)
                    a_newton = (targets - spec.default_joint_pos) / spec.action_delta_range
                    targets = runtimes[1].step(mj.read_robot(np.zeros(2, np.float32), home), episode_start=k == 0)
                    a_mujoco = (targets - spec.default_joint_pos) / spec.action_delta_range
                env.step(torch.as_tensor(a_newton, dtype=torch.float32).unsqueeze(0))
                mj.step(a_mujoco)
                rows["height_newton"].append(float(env.sim.root_pos[0, 2]))
                rows["height_mujoco"].append(float(mj.base_pos[2]))
                rows["ee_error_newton"].append(float(torch.linalg.vector_norm(env.sim.ee_pos()[0]
                                                                              - env.ee_goal_world()[0])))
                rows["ee_error_mujoco"].append(mj.ee_goal_error(home, cfg.commands.ee.frame_height))
                rows["joint_difference"].append(float(np.abs(env.sim.joint_pos[0].numpy() - mj.joint_pos).max()))
        out[mode] = rows
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point; prints the comparison and returns what :func:`compare` returns."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.sim2sim.compare_mujoco", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", help="run directory with params/ and exported/")
    parser.add_argument("--seconds", type=float, default=6.0, help="simulated seconds per controller")
    parser.add_argument("--policy", type=Path, default=None, help="exported policy (default: <run-dir>/exported)")
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if not 0.1 <= ns.seconds <= 600.0:
        parser.error(f"--seconds: {ns.seconds} is outside [0.1, 600]")
    out = compare(ns.run_dir, ns.seconds, ns.policy)
    print(f"total mass: Newton {out['mass_newton']:.6f} kg, MuJoCo {out['mass_mujoco']:.6f} kg")
    for mode in ("zero", "policy"):
        rows = out[mode]
        print(f"{'action zero' if mode == 'zero' else 'policy'}:")
        for k in sorted({0, 10, 50, 100, len(rows["height_newton"]) // 2, len(rows["height_newton"]) - 1}):
            print(f"  step {k + 1:4d}: base height Newton {rows['height_newton'][k]:.4f} m, MuJoCo "
                  f"{rows['height_mujoco'][k]:.4f} m; EE error Newton {100 * rows['ee_error_newton'][k]:.1f} cm, "
                  f"MuJoCo {100 * rows['ee_error_mujoco'][k]:.1f} cm; largest joint difference "
                  f"{rows['joint_difference'][k]:.4f}")
    return out


if __name__ == "__main__":
    run_main(main)
