"""Sim-to-sim: the simulator as the robot process, the exported policy in a separate policy process, over UDP.

    python -m legged_manip.deploy.sim2sim <run-dir> [--seconds 10] [--policy FILE | --zero] [--deadline-ms 20]
        [--real-time] [--inject N:KIND,...] [--inject-obs N:KIND,...] [--seed S]

The robot process builds the run's env (one world, CPU; randomization, action delay and EE goals as trained) and
starts ``python -m legged_manip.deploy.policy_node`` (the run's ``exported/policy.onnx`` by default). Each policy
step it reads the robot's sensors from the simulator, exchanges them for joint targets over the bridge
(:class:`~legged_manip.deploy.bridge.RobotBridge`: deadline, safe stop), turns the targets back into the env's
action (``(target - default) / delta range``) and steps the env. Lock-step by default: the simulator on a CPU is
slower than real time, so the robot waits for each action up to the deadline and then steps as fast as it can;
``--real-time`` paces the steps at 50 Hz of wall time and counts the overruns.

The robot is the env's (``env.robot``, a :class:`~legged_manip.robot.RobotDescription`): the readings, the bridge's
payloads and safe-stop pose follow it, and the policy process is started for it by name (``--robot``).

It prints the survived steps, the EE and velocity errors, the bridge counters of both sides and the safe-stop events.
This module imports the simulator; the policy process does not.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from legged_manip.deploy.bridge import BridgeCfg, FaultySocket, RobotBridge, parse_faults
from legged_manip.deploy.policy_node import spawn_policy_process, stop_policy_process
from legged_manip.deploy.runtime import RobotObservation


@dataclass(kw_only=True)
class Sim2SimArgs:
    """What a sim-to-sim run is made of."""

    run_dir: str
    """Run directory (``logs/<task>/<run>`` or ``resources/policies/widow_go1``): its env config."""
    policy: str = ""
    """Exported policy for the policy process; default ``<run_dir>/exported/policy.onnx``."""
    zero: bool = False
    """Serve the zero-action standing controller instead of a policy."""
    seconds: float = 10.0
    """Simulated time [s] (policy steps = seconds / dt)."""
    deadline_ms: float = 20.0
    """Wall time the robot waits for each action before the safe stop [ms]."""
    real_time: bool = False
    """Pace the robot loop at the policy rate in wall time instead of lock-step."""
    inject: str = ""
    """Faults on the policy's outgoing actions, ``N:KIND,...`` (``bridge.FAULT_KINDS``; datagram N, 1-based)."""
    inject_obs: str = ""
    """Faults on the robot's outgoing observations, same syntax."""
    seed: int | None = None
    """Override ``env.sim.seed``."""
    quiet: bool = False
    """Print only the summary."""

    def __post_init__(self) -> None:
        """Validate the numbers and the fault lists."""
        if not (math.isfinite(self.seconds) and 0.0 < self.seconds <= 3600.0):
            raise ValueError(f"--seconds: {self.seconds} is outside (0, 3600]")
        if not (math.isfinite(self.deadline_ms) and 0.0 < self.deadline_ms <= 10_000.0):
            raise ValueError(f"--deadline-ms: {self.deadline_ms} is outside (0, 10000]")
        if self.zero and self.policy:
            raise ValueError("--zero and --policy exclude each other")
        parse_faults(self.inject)
        parse_faults(self.inject_obs)

    def policy_file(self) -> Path:
        """The exported policy the policy process loads."""
        return Path(self.policy) if self.policy else Path(self.run_dir) / "exported" / "policy.onnx"


def build_env(run_dir: str | Path, seed: int | None = None) -> Any:
    """The run's env with one world on the CPU (imports the simulator)."""
    from legged_manip.runs import load_run_args
    from legged_manip.tasks.registry import make_env

    run_args = load_run_args(Path(run_dir))
    env_cfg = run_args.env
    sim = dataclasses.replace(env_cfg.sim, num_envs=1, device="cpu", **({} if seed is None else {"seed": seed}))
    return make_env(dataclasses.replace(env_cfg, sim=sim), task=run_args.task)


def read_robot(env: Any) -> RobotObservation:
    """World 0's sensor readings and commands, as a real robot would report them, in the layout of ``env.robot``."""
    from legged_manip.envs import math_utils as mu

    sim = env.sim
    quat = sim.root_quat
    roll, pitch, _ = mu.euler_xyz_from_quat(quat)
    ang_vel_b = mu.quat_rotate_inverse(quat, sim.root_ang_vel_w)
    host = lambda t: t[0].detach().float().cpu().numpy()  # noqa: E731
    return RobotObservation(
        base_roll_pitch=np.array([float(roll[0]), float(pitch[0])], dtype=np.float32),
        base_ang_vel=host(ang_vel_b), joint_pos=host(sim.joint_pos), joint_vel=host(sim.joint_vel),
        foot_contacts=host(sim.foot_contact()), vel_commands=host(env.vel_commands),
        ee_goal_sphere=host(env.ee_goal.current_sphere), robot=env.robot,
    )


def run_sim2sim(args: Sim2SimArgs, env: Any | None = None) -> dict[str, Any]:
    """Run the robot process against a freshly started policy process; returns the summary.

    Args:
        args: The run's settings.
        env: An env to reuse (reset first); by default the run's env with one world on the CPU is built.

    Returns:
        ``steps``, ``survived_steps`` (before the first termination), ``terminations``, ``ee_error_cm``,
        ``vel_error``, ``min_base_height``, ``robot`` and ``policy`` (the bridge summaries of both sides),
        ``overruns``, ``wall_s``, and per step ``applied`` (targets), ``from_policy``, ``obs_seq``; ``policy_sent``
        maps an observation's seq to the targets the policy process sent for it.
    """
    import torch

    log = (lambda line: None) if args.quiet else (lambda line: print(line, flush=True))
    if env is None:
        env = build_env(args.run_dir, args.seed)
    else:
        env.reset()
    dt = float(env.dt)
    num_steps = max(1, round(args.seconds / dt))
    robot = env.robot
    default_q = env.default_q.detach().cpu().float()  # (num_actuated,)
    action_scale = env.action_scale.detach().cpu().float()

    with tempfile.TemporaryDirectory() as tmp:
        record = Path(tmp) / "sent.npz"
        proc, port = spawn_policy_process(None if args.zero else args.policy_file(), inject=args.inject,
                                          record=record, action_clip=float(env.cfg.control.action_clip),
                                          finger_opening=float(env.cfg.sim.pd.finger_opening), robot=robot.name)
        sock: Any = None
        if args.inject_obs:
            import socket

            sock = FaultySocket(socket.socket(socket.AF_INET, socket.SOCK_DGRAM), parse_faults(args.inject_obs))
            sock.bind(("127.0.0.1", 0))
        bridge = RobotBridge(BridgeCfg(policy_port=port, robot_port=0, action_deadline_s=args.deadline_ms / 1000.0),
                             robot, sock=sock, log=log)
        log(f"robot: {env.num_envs} world on {env.device}, {num_steps} steps of {1000 * dt:.0f} ms; "
            f"policy process {proc.pid} on 127.0.0.1:{port} ({'zero' if args.zero else args.policy_file()})")
        applied, from_policy, obs_seqs = [], [], []
        ee_errors, vel_errors, heights = [], [], []
        terminations = time_outs = overruns = 0
        survived: int | None = None
        prev_ee = prev_vel = 0.0
        episode_start = True
        start = time.monotonic()
        try:
            with torch.no_grad():  # not inference_mode: the env may be reset (in place) by a later caller
                for k in range(num_steps):
                    result = bridge.exchange(read_robot(env), episode_start=episode_start)
                    targets = torch.from_numpy(result.targets)
                    actions = ((targets - default_q) / action_scale).unsqueeze(0).to(env.device)
                    _, _, dones, extras = env.step(actions)
                    # Per-step errors from the episode sums (taken before the env zeroed finished episodes)
                    ee_sum, vel_sum = float(env.episode_sums["ee_error"][0]), float(env.episode_sums["vel_error"][0])
                    ee_errors.append(ee_sum - prev_ee)
                    vel_errors.append(vel_sum - prev_vel)
                    heights.append(float(env.step_info["base_height"][0]))
                    done, time_out = bool(dones[0]), bool(extras["time_outs"][0])
                    prev_ee, prev_vel = (0.0, 0.0) if done else (ee_sum, vel_sum)
                    if done and not time_out:
                        terminations += 1
                        survived = k + 1 if survived is None else survived
                        log(f"terminated at step {k + 1}")
                    time_outs += int(done and time_out)
                    episode_start = done
                    applied.append(result.targets)
                    from_policy.append(result.from_policy)
                    obs_seqs.append(result.obs_seq)
                    if args.real_time:
                        lag = start + (k + 1) * dt - time.monotonic()
                        if lag > 0:
                            time.sleep(lag)
                        else:
                            overruns += 1
        finally:
            wall = time.monotonic() - start
            bridge.close()
            policy_summary = stop_policy_process(proc)
        sent: dict[int, np.ndarray] = {}
        if record.is_file():
            with np.load(record) as data:
                sent = {int(s): t for s, t in zip(data["obs_seq"], data["targets"], strict=True)}

    robot_summary = bridge.summary()
    robot_summary["injected"] = dict(sock.injected) if sock is not None else {}
    return {
        "steps": num_steps, "seconds": num_steps * dt, "survived_steps": num_steps if survived is None else survived,
        "terminations": terminations, "time_outs": time_outs,
        "ee_error_cm": 100.0 * float(np.mean(ee_errors)), "vel_error": float(np.mean(vel_errors)),
        "min_base_height": float(np.min(heights)), "robot": robot_summary, "policy": policy_summary,
        "overruns": overruns, "wall_s": wall, "real_time": args.real_time,
        "applied": np.stack(applied), "from_policy": np.asarray(from_policy), "obs_seq": np.asarray(obs_seqs),
        "policy_sent": sent,
    }


def _nonzero(counts: dict[str, int]) -> str:
    """``a 1, b 2`` of the non-zero counters (``none`` when all are zero)."""
    items = [f"{k} {v}" for k, v in counts.items() if v and k not in ("received", "accepted")]
    return ", ".join(items) or "none"


def format_summary(s: dict[str, Any]) -> str:
    """The printed summary of :func:`run_sim2sim`'s result."""
    robot, policy = s["robot"], s["policy"]
    events = robot["safe_stop_events"]
    lines = [
        f"sim2sim: {s['steps']} steps ({s['seconds']:.1f} s simulated) in {s['wall_s']:.1f} s wall "
        f"({'real-time' if s['real_time'] else 'lock-step'}, {s['overruns']} overruns)",
        f"survived {s['survived_steps']}/{s['steps']} steps, terminations {s['terminations']}, "
        f"min base height {s['min_base_height']:.3f} m",
        f"EE error {s['ee_error_cm']:.1f} cm (mean per step), velocity error {s['vel_error']:.2f} per step",
        f"robot side: actions applied {robot['actions_applied']}/{robot['steps']}, deadline missed "
        f"{robot['deadline_missed']}, received {robot['received']['received']} accepted "
        f"{robot['received']['accepted']}, rejected: {_nonzero(robot['received'])}",
        f"policy side: actions sent {policy.get('actions_sent', '?')}, received "
        f"{policy.get('received', {}).get('received', '?')} accepted {policy.get('received', {}).get('accepted', '?')}"
        f", rejected: {_nonzero(policy.get('received', {}))}",
        f"safe-stop events: {len(events)} ({sum(n for _, n in events)} steps)"
        + (": " + ", ".join(f"step {a} for {n}" for a, n in events) if events else ""),
        f"faults injected: actions {_nonzero(policy.get('injected', {}))}; observations "
        f"{_nonzero(robot.get('injected', {}))}",
    ]
    if robot["round_trip_ms_mean"] is not None:
        lines.append(f"round trip {robot['round_trip_ms_mean']:.2f} ms mean, {robot['round_trip_ms_p99']:.2f} ms p99; "
                     f"policy compute {policy.get('compute_ms_mean') or 0:.2f} ms mean, "
                     f"{policy.get('compute_ms_p99') or 0:.2f} ms p99")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point; returns what :func:`run_sim2sim` returns."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.deploy.sim2sim", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", help="run directory with params/ and exported/")
    parser.add_argument("--policy", default="", help="exported policy (default: <run-dir>/exported/policy.onnx)")
    parser.add_argument("--zero", action="store_true", help="the zero-action standing controller instead")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--deadline-ms", type=float, default=20.0, help="action deadline [ms]")
    parser.add_argument("--real-time", action="store_true", help="pace the robot loop at 50 Hz of wall time")
    parser.add_argument("--inject", default="", metavar="N:KIND,...", help="faults on the actions")
    parser.add_argument("--inject-obs", default="", metavar="N:KIND,...", help="faults on the observations")
    parser.add_argument("--seed", type=int, default=None, help="override env.sim.seed")
    parser.add_argument("--quiet", action="store_true", help="print the summary only")
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        args = Sim2SimArgs(**vars(ns))
        if not args.zero and not args.policy_file().is_file():
            raise ValueError(f"--policy: {args.policy_file()} does not exist (export it with legged_manip.export)")
        result = run_sim2sim(args)
    except (ValueError, FileNotFoundError) as err:
        raise SystemExit(f"error: {err}") from None
    print(format_summary(result), flush=True)
    return result


if __name__ == "__main__":
    main()
