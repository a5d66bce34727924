"""The peer of our physics: MuJoCo-Warp alone stepping the same robot on the same ground (env-steps/s).

Newton's ``SolverMuJoCo`` wraps MuJoCo-Warp; this steps the robot's MuJoCo model (``legged_manip.sim.mjcf``, with
the PD as MuJoCo position actuators and the ground of the terrain config, as the MuJoCo C backend builds it:
:func:`legged_manip.sim.mujoco_backend.build_world_spec`) with ``mujoco_warp.step`` directly, with the solver
settings Newton passes (Newton solver, 100 iterations, 50 line-search iterations, pyramidal cone, ``implicitfast``)
and the contact and constraint buffers of ``SimCfg.contact``. On a CUDA device the substeps of a policy step are
captured in one CUDA graph. The ratio of ``legged_manip.bench.physics`` to this is the Newton-side overhead
(state conversion, its collision pipeline, the PD and sensor kernels)::

    python -m legged_manip.bench.raw_mjwarp --device cuda:0 --envs 4096 8192 16384 --terrain rough
    python -m legged_manip.bench.raw_mjwarp --device cpu --envs 4 --steps 5          # Warp's CPU device
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from legged_manip.cli import run_main
from legged_manip.sim.config import SimCfg, TerrainCfg


def raw_model(terrain: str) -> mujoco.MjModel:
    """The robot's MuJoCo model on ``terrain`` with Newton's solver settings."""
    from legged_manip.sim.mujoco_backend import build_world_spec

    cfg = SimCfg(backend="mujoco", terrain=TerrainCfg(kind=terrain))
    spec = build_world_spec(cfg, cfg.description)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.iterations, spec.option.ls_iterations = 100, 50
    return spec.compile()


def measure_raw(num_envs: int, device: str, terrain: str, steps: int, warmup: int, graph: bool = True,
                substeps: int = 4) -> dict[str, float]:
    """Step ``num_envs`` worlds of :func:`raw_model` from the default stand with small random joint targets every
    10 policy steps; returns env-steps/s (a policy step = ``substeps`` physics steps), contacts per world, whether a
    CUDA graph ran and the final mean base height (a check that the robots stand)."""
    import mujoco_warp as mjw
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING  # no per-module load messages
    mjm = raw_model(terrain)
    mjd = mujoco.MjData(mjm)
    mujoco.mj_resetData(mjm, mjd)
    cfg = SimCfg()
    robot = cfg.description
    acts = [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_ACTUATOR, j) for j in robot.actuated_joints]
    joints = [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_JOINT, j) for j in robot.actuated_joints]
    default = np.asarray(robot.default_actuated_pos)
    mjd.qpos[mjm.jnt_qposadr[joints]] = default
    mjd.ctrl[acts] = default
    for name in robot.finger_joints:
        mjd.ctrl[mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_ACTUATOR, name)] = mjm.qpos0[
            mjm.jnt_qposadr[mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_JOINT, name)]]
    mujoco.mj_forward(mjm, mjd)
    rng = np.random.default_rng(0)
    with wp.ScopedDevice(device):
        m = mjw.put_model(mjm)
        d = mjw.put_data(mjm, mjd, nworld=num_envs, nconmax=cfg.contact.nconmax_per_world,
                         njmax=cfg.contact.njmax_per_world)
        ctrl = d.ctrl.numpy()

        def substep_loop() -> None:
            for _ in range(substeps):
                mjw.step(m, d)

        substep_loop()  # compiles the kernels
        captured = None
        if graph and wp.get_device(device).is_cuda:
            with wp.ScopedCapture() as capture:
                substep_loop()
            captured = capture.graph

        def policy_step() -> None:
            if captured is not None:
                wp.capture_launch(captured)
            else:
                substep_loop()

        for _ in range(warmup):
            policy_step()
        wp.synchronize_device(device)
        t0 = time.perf_counter()
        for i in range(steps):
            if i % 10 == 0:
                ctrl[:, acts] = default + 0.1 * rng.standard_normal((num_envs, len(acts)))
                d.ctrl.assign(ctrl)
            policy_step()
        wp.synchronize_device(device)
        dt = time.perf_counter() - t0
        contacts = float(d.nacon.numpy()[0]) / num_envs
        height = float(d.qpos.numpy()[:, 2].mean())
    return {"env_steps_per_s": num_envs * steps / dt, "contacts_per_world": contacts,
            "graph": float(captured is not None), "base_height": height}


def main() -> None:
    """Parse arguments, measure every configuration, print a Markdown table."""
    from legged_manip.bench.physics import physics_parser

    parser = physics_parser(__doc__)
    parser.add_argument("--no-graph", action="store_true", help="on CUDA, step without a CUDA graph")
    args = parser.parse_args()
    print(f"raw MuJoCo-Warp, device {args.device}, 4 substeps of 5 ms a policy step")
    print("| terrain | envs | CUDA graph | env-steps/s | contacts/world | mean base height [m] |")
    print("|---|---|---|---|---|---|")
    for terrain in args.terrain:
        for n in args.envs:
            r = measure_raw(n, args.device, terrain, args.steps, args.warmup, graph=not args.no_graph)
            print(f"| {terrain} | {n} | {'yes' if r['graph'] else 'no'} | {r['env_steps_per_s']:,.0f} | "
                  f"{r['contacts_per_world']:.1f} | {r['base_height']:.3f} |", flush=True)


if __name__ == "__main__":
    run_main(main)
