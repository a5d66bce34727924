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

``--solver ITER:LS_ITER:TOL ...`` measures each solver setting in turn on the same worlds and the same random
targets, and prints beside its speed what it changes: the mean solver iterations a step used, and the ensemble
differences from the first setting after the run (mean base height [mm], mean joint angle [rad]), the figures the
graph-vs-eager test bounds (5 mm, 0.02 rad, or 3x the chaos floor)::

    python -m legged_manip.bench.raw_mjwarp --device cuda:0 --envs 4096 --terrain rough \
        --solver 100:50:1e-8 20:10:1e-8 10:5:1e-6 4:4:1e-6
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from legged_manip.cli import run_main
from legged_manip.sim.config import SimCfg, TerrainCfg

SolverSetting = tuple[int, int, float]
"""(iterations, line-search iterations, tolerance) of MuJoCo's Newton solver."""

NEWTON_SOLVER: SolverSetting = (100, 50, 1e-8)
"""What Newton's ``SolverMuJoCo`` passes (MuJoCo-Warp raises the tolerance to at least 1e-6)."""


def parse_solver(text: str) -> SolverSetting:
    """``"ITER:LS_ITER:TOL"`` as a solver setting; a clear error names the field and the allowed range."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(f"--solver {text!r}: expected ITER:LS_ITER:TOL, e.g. 100:50:1e-8")
    it, ls, tol = int(parts[0]), int(parts[1]), float(parts[2])
    if it < 1 or ls < 1 or not 0.0 < tol < 1.0:
        raise ValueError(f"--solver {text!r}: iterations and line-search iterations >= 1, 0 < tolerance < 1")
    return it, ls, tol


def raw_model(terrain: str, solver: SolverSetting = NEWTON_SOLVER) -> mujoco.MjModel:
    """The robot's MuJoCo model on ``terrain`` with Newton's solver settings (or ``solver``'s)."""
    from legged_manip.sim.mujoco_backend import build_world_spec

    cfg = SimCfg(backend="mujoco", terrain=TerrainCfg(kind=terrain))
    spec = build_world_spec(cfg, cfg.description)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.iterations, spec.option.ls_iterations, spec.option.tolerance = solver
    return spec.compile()


def measure_raw(num_envs: int, device: str, terrain: str, steps: int, warmup: int, graph: bool = True,
                substeps: int = 4, solver: SolverSetting = NEWTON_SOLVER) -> dict:
    """Step ``num_envs`` worlds of :func:`raw_model` from the default stand with small random joint targets every
    10 policy steps; returns env-steps/s (a policy step = ``substeps`` physics steps), contacts per world, whether a
    CUDA graph ran, the final mean base height (a check that the robots stand), the solver iterations of the last
    step (mean over worlds) and the final ``qpos`` of every world (numpy, for comparing settings)."""
    import mujoco_warp as mjw
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING  # no per-module load messages
    mjm = raw_model(terrain, solver)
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
        qpos = d.qpos.numpy().copy()
        niter = float(d.solver_niter.numpy().mean())
    return {"env_steps_per_s": num_envs * steps / dt, "contacts_per_world": contacts,
            "graph": float(captured is not None), "base_height": float(qpos[:, 2].mean()), "solver_iterations": niter,
            "qpos": qpos}


def ensemble_differences(a, b) -> dict[str, float]:
    """Mean base height [m] and mean joint angle [rad] of two final ``qpos`` arrays (worlds x coordinates), as the
    absolute difference of the ensemble means (the graph-vs-eager test's statistics)."""
    return {"mean_height": abs(float(a[:, 2].mean() - b[:, 2].mean())),
            "mean_joint": float(abs(a[:, 7:].mean(axis=0) - b[:, 7:].mean(axis=0)).mean())}


def main() -> None:
    """Parse arguments, measure every configuration, print a Markdown table."""
    from legged_manip.bench.physics import physics_parser

    parser = physics_parser(__doc__)
    parser.add_argument("--no-graph", action="store_true", help="on CUDA, step without a CUDA graph")
    parser.add_argument("--solver", nargs="+", type=parse_solver, default=None, metavar="ITER:LS_ITER:TOL",
                        help="solver settings to compare (the first is the reference); default: Newton's only")
    args = parser.parse_args()
    if args.solver:
        solver_table(args)
        return
    print(f"raw MuJoCo-Warp, device {args.device}, 4 substeps of 5 ms a policy step")
    print("| terrain | envs | CUDA graph | env-steps/s | contacts/world | mean base height [m] |")
    print("|---|---|---|---|---|---|")
    for terrain in args.terrain:
        for n in args.envs:
            r = measure_raw(n, args.device, terrain, args.steps, args.warmup, graph=not args.no_graph)
            print(f"| {terrain} | {n} | {'yes' if r['graph'] else 'no'} | {r['env_steps_per_s']:,.0f} | "
                  f"{r['contacts_per_world']:.1f} | {r['base_height']:.3f} |", flush=True)


def solver_table(args) -> None:
    """Print one row per solver setting of ``args.solver``: speed, iterations used, differences from the first."""
    print(f"raw MuJoCo-Warp, device {args.device}, {args.steps} policy steps of 4 x 5 ms, solver settings compared "
          "with the first on the same worlds and targets")
    print("| terrain | envs | iterations : line search : tolerance | env-steps/s | solver iterations used | "
          "mean base height vs first [mm] | mean joint vs first [rad] |")
    print("|---|---|---|---|---|---|---|")
    for terrain in args.terrain:
        for n in args.envs:
            ref = None
            for setting in args.solver:
                r = measure_raw(n, args.device, terrain, args.steps, args.warmup, graph=not args.no_graph,
                                solver=setting)
                ref = r if ref is None else ref
                d = ensemble_differences(r["qpos"], ref["qpos"])
                print(f"| {terrain} | {n} | {setting[0]} : {setting[1]} : {setting[2]:g} | "
                      f"{r['env_steps_per_s']:,.0f} | {r['solver_iterations']:.1f} | {1e3 * d['mean_height']:.2f} | "
                      f"{d['mean_joint']:.4f} |", flush=True)


if __name__ == "__main__":
    run_main(main)
