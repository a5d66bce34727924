"""Sim-to-sim: the simulator as the robot process, the exported policy in a separate policy process, over UDP.

    python -m legged_manip.sim2sim <run-dir> [--seconds 10] [--policy FILE | --zero] [--deadline-ms 20]
        [--real-time] [--inject N:KIND,...] [--inject-obs N:KIND,...] [--seed S]
    python -m legged_manip.sim2sim <run-dir> --sim mujoco [--policy FILE | --zero] [--seconds 4]
        [--command VX YAW ...] [--out DIR]

``--sim newton`` (the default): the robot process builds the run's env (one world, CPU; randomization, action
delay and EE goals as trained), steps its simulator once to compile the kernels (with a cold kernel cache that
takes minutes, longer than the policy process waits for a datagram) and puts the state back, then
starts ``python -m legged_manip.deploy.policy_node`` (the run's ``exported/policy.onnx`` by default). Each policy
step it reads the robot's sensors from the simulator, exchanges them for joint targets over the bridge
(:class:`~legged_manip.deploy.bridge.RobotBridge`: deadline, safe stop), turns the targets back into the env's
action (``(target - default) / delta range``) and steps the env. Lock-step by default: the simulator on a CPU is
slower than real time, so the robot waits for each action up to the deadline and then steps as fast as it can;
``--real-time`` paces the steps at 50 Hz of wall time and counts the overruns.

The robot is the env's (``env.robot``, a :class:`~legged_manip.robot.RobotDescription`): the readings, the bridge's
payloads and safe-stop pose follow it, and the policy process is started for it by name (``--robot``).

It prints the steps that got a fresh action from the policy (count and percent), the survived steps, the EE and
velocity errors, the bridge counters of both sides and the safe-stop events; it exits non-zero when fewer than
``MIN_FRESH_FRACTION`` (95 %) of the steps got a fresh action, since the rest of the summary then describes the
safe stop rather than the policy. This module imports the simulator; the policy process does not.

``--sim mujoco``: the fixed velocity commands of ``python -m legged_manip.evaluate commands`` on the run's robot in
plain MuJoCo (C, CPU, flat ground), the policy in-process through the deploy runtime, printed as a table
(:mod:`legged_manip.sim2sim.mujoco_commands`).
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

from legged_manip.cli import RunFailed, run_main
from legged_manip.deploy.bridge import BridgeCfg, FaultySocket, RobotBridge, parse_faults
from legged_manip.deploy.policy_node import spawn_policy_process, stop_policy_process
from legged_manip.deploy.runtime import RobotObservation

SIMS: tuple[str, ...] = ("newton", "mujoco")
"""The robot simulators of ``--sim``: the training simulator (Newton, over the UDP bridge) or plain MuJoCo C."""
MIN_FRESH_FRACTION = 0.95
"""Least share of steps that must get a fresh action from the policy process for a Newton run to pass."""
NEWTON_ONLY = ("deadline_ms", "real_time", "inject", "inject_obs", "seed")
"""Options of the Newton run over the bridge that a MuJoCo run (policy in-process) refuses."""
MUJOCO_ONLY = ("command_list", "out", "ee_goal")
"""Options of the MuJoCo commands run that a Newton run refuses."""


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


def warm_up(env: Any) -> float:
    """Step the simulator once and put its state back: compiles the simulator's kernels before the policy process
    starts (with a cold kernel cache the first step takes minutes, and a policy process started earlier passed its
    idle timeout waiting for the second observation). The env's episode (start state, commands, goals, random
    stream) is left as it was. Returns the wall time [s]."""
    start = time.monotonic()
    env.sim.warm_up()
    return time.monotonic() - start


def read_robot(env: Any) -> RobotObservation:
    """World 0's sensor readings and commands, as a real robot would report them, in the layout of ``env.robot``."""
    from legged_manip import math_utils as mu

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
        ``steps``, ``fresh_actions`` (steps whose targets are a fresh action from the policy process),
        ``survived_steps`` (before the first termination), ``terminations``, ``ee_error_cm``, ``vel_error``,
        ``min_base_height``, ``robot`` and ``policy`` (the bridge summaries of both sides), ``overruns``,
        ``wall_s``, and per step ``applied`` (targets), ``from_policy``, ``obs_seq``; ``policy_sent`` maps an
        observation's seq to the targets the policy process sent for it.
    """
    import torch

    log = (lambda line: None) if args.quiet else (lambda line: print(line, flush=True))
    if env is None:
        env = build_env(args.run_dir, args.seed)
    else:
        env.reset()
    log(f"robot: simulator warm-up step in {warm_up(env):.1f} s (state restored)")
    dt = float(env.dt)
    num_steps = max(1, round(args.seconds / dt))
    robot = env.robot
    default_q = env.default_q.detach().cpu().float()  # (num_actuated,)
    action_scale = env.action_scale.detach().cpu().float()

    with tempfile.TemporaryDirectory() as tmp:
        record = Path(tmp) / "sent.npz"
        proc, port = spawn_policy_process(None if args.zero else args.policy_file(), inject=args.inject,
                                          record=record, action_clip=float(env.cfg.control.action_clip),
                                          finger_opening=float(env.sim.pd.finger_opening),
                                          robot=robot.name)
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
        "steps": num_steps, "seconds": num_steps * dt, "fresh_actions": int(np.sum(from_policy)),
        "survived_steps": num_steps if survived is None else survived,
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


def fresh_fraction(s: dict[str, Any]) -> float:
    """Share of the steps of :func:`run_sim2sim`'s result ``s`` whose targets were a fresh action from the policy."""
    return s["fresh_actions"] / max(1, s["steps"])


def check_fresh_actions(s: dict[str, Any], minimum: float = MIN_FRESH_FRACTION) -> None:
    """Raise SystemExit when fewer than ``minimum`` of the steps of result ``s`` got a fresh action from the policy.

    Below it the run mostly shows the safe stop (the default pose), not the policy, whatever it survived.
    """
    if fresh_fraction(s) < minimum:
        raise RunFailed(
            f"error: only {s['fresh_actions']}/{s['steps']} steps ({100.0 * fresh_fraction(s):.1f} %) got a fresh "
            f"action from the policy process, below {100.0 * minimum:.0f} %: the other steps held the default pose "
            f"(safe stop), so the errors above are not the policy's. Deadline misses: "
            f"{s['robot']['deadline_missed']}; see the safe-stop events (a slow machine wants a longer --deadline-ms)")


def format_summary(s: dict[str, Any]) -> str:
    """The printed summary of :func:`run_sim2sim`'s result."""
    robot, policy = s["robot"], s["policy"]
    events = robot["safe_stop_events"]
    lines = [
        f"sim2sim: {s['steps']} steps ({s['seconds']:.1f} s simulated) in {s['wall_s']:.1f} s wall "
        f"({'real-time' if s['real_time'] else 'lock-step'}, {s['overruns']} overruns)",
        f"fresh actions from the policy: {s['fresh_actions']}/{s['steps']} steps ({100.0 * fresh_fraction(s):.1f} %)"
        + (f"; the other {missed} held the default pose" if (missed := s["steps"] - s["fresh_actions"]) else ""),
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


def _sim_choice(value: str) -> str:
    """``--sim``'s value, if it names one of :data:`SIMS`."""
    if value not in SIMS:
        raise argparse.ArgumentTypeError(f"{value!r} is not one of {list(SIMS)}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m legged_manip.sim2sim`` (options of one simulator default to None, so
    that :func:`main` can refuse them for the other)."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.sim2sim", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", help="run directory with params/ and exported/")
    parser.add_argument("--sim", type=_sim_choice, default="newton", metavar="{" + ",".join(SIMS) + "}",
                        help="the robot's simulator: newton (the training simulator, policy over UDP; default) or "
                             "mujoco (plain MuJoCo C, the velocity-command table, policy in-process)")
    parser.add_argument("--policy", default="", help="exported policy (default: <run-dir>/exported/policy.onnx)")
    parser.add_argument("--zero", action="store_true", help="the zero-action standing controller instead")
    parser.add_argument("--seconds", type=float, default=None,
                        help="newton: simulated seconds (default 10); mujoco: measured seconds per command (default 4)")
    parser.add_argument("--deadline-ms", type=float, default=None, help="newton: action deadline [ms] (default 20)")
    parser.add_argument("--real-time", action="store_true", default=None,
                        help="newton: pace the robot loop at 50 Hz of wall time")
    parser.add_argument("--inject", default=None, metavar="N:KIND,...", help="newton: faults on the actions")
    parser.add_argument("--inject-obs", default=None, metavar="N:KIND,...", help="newton: faults on the observations")
    parser.add_argument("--seed", type=int, default=None, help="newton: override env.sim.seed")
    parser.add_argument("--command", type=float, nargs=2, action="append", metavar=("VX", "YAW"), default=None,
                        dest="command_list",
                        help="mujoco: a (v_x [m/s], yaw rate [rad/s]) command; repeat for several (default: the 6 of "
                             "evaluate commands)")
    parser.add_argument("--out", default=None, metavar="DIR", help="mujoco: write commands.md and commands.json here")
    parser.add_argument("--ee-goal", type=float, nargs=3, default=None, metavar=("L", "P", "Y"),
                        help="mujoco: the EE goal held, spherical (l [m], pitch, yaw [rad]) in the goal frame "
                             "(default: that of evaluate commands)")
    parser.add_argument("--quiet", action="store_true", help="print the summary only")
    return parser


def _refuse(ns: argparse.Namespace, names: tuple[str, ...], sim: str, why: str) -> None:
    """Raise ValueError naming the first option of ``names`` given on the command line of a ``--sim sim`` run."""
    for name in names:
        if getattr(ns, name) is not None:
            flag = "--command" if name == "command_list" else "--" + name.replace("_", "-")
            raise ValueError(f"{flag}: not an option of --sim {sim} ({why})")


def main(argv: list[str] | None = None, *, env: Any | None = None) -> dict[str, Any]:
    """Command-line entry point; returns what :func:`run_sim2sim` (``--sim newton``) or
    :func:`~legged_manip.sim2sim.mujoco_commands.run_mujoco_commands` (``--sim mujoco``) returns.

    ``env``: an env to reuse for ``--sim newton`` (as :func:`run_sim2sim`'s). Raises SystemExit on a bad option and,
    for ``--sim newton``, when fewer than :data:`MIN_FRESH_FRACTION` of the steps got a fresh action from the
    policy (:func:`check_fresh_actions`; after printing the summary).
    """
    ns = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if ns.sim == "mujoco":
            return _main_mujoco(ns)
        _refuse(ns, MUJOCO_ONLY, "newton", "the Newton run steps the run's env for --seconds; use --sim mujoco for "
                                           "the command table")
        values = {k: v for k, v in vars(ns).items() if v is not None and k not in (*MUJOCO_ONLY, "sim")}
        args = Sim2SimArgs(**values)
        if not args.zero and not args.policy_file().is_file():
            raise ValueError(f"--policy: {args.policy_file()} does not exist (export it with legged_manip.export)")
        result = run_sim2sim(args, env=env)
    except (ValueError, FileNotFoundError) as err:
        raise SystemExit(f"error: {err}") from None
    print(format_summary(result), flush=True)
    check_fresh_actions(result)
    return result


def _main_mujoco(ns: argparse.Namespace) -> dict[str, Any]:
    """``--sim mujoco``: the velocity commands of ``evaluate commands`` in MuJoCo; prints (and writes) the table."""
    from confcheck import ConfigError
    from legged_manip.evaluate.commands import CommandsEvalCfg
    from legged_manip.sim2sim.mujoco_commands import run_mujoco_commands, write_results

    _refuse(ns, NEWTON_ONLY, "mujoco", "its policy runs in-process, without the UDP bridge, from one deterministic "
                                       "start")
    if ns.zero and ns.policy:
        raise ValueError("--zero and --policy exclude each other")
    if not Path(ns.run_dir).is_dir():
        raise ValueError(f"run_dir: {ns.run_dir} is not a directory")
    policy = None if ns.zero else (Path(ns.policy) if ns.policy else Path(ns.run_dir) / "exported" / "policy.onnx")
    if policy is not None and not policy.is_file():
        raise ValueError(f"--policy: {policy} does not exist (export it with legged_manip.export)")
    changes: dict[str, Any] = {}
    if ns.seconds is not None:
        changes["measure_s"] = ns.seconds
    if ns.command_list:
        changes["commands"] = tuple(tuple(c) for c in ns.command_list)
    if ns.ee_goal is not None:
        changes["home_sphere"] = tuple(ns.ee_goal)
    try:
        cfg = CommandsEvalCfg(**changes)
    except ConfigError as err:
        raise ValueError(str(err)) from None
    log = (lambda line: None) if ns.quiet else (lambda line: print(line, flush=True))
    result = run_mujoco_commands(ns.run_dir, policy, cfg, log=log)
    print(f"\n{result['header']}\n\n{result['table']}\n\n{len(cfg.commands)} commands in {result['wall_s']:.1f} s "
          f"wall", flush=True)
    if ns.out is not None:
        print(f"table: {write_results(result, Path(ns.out), cfg)}", flush=True)
    return result


if __name__ == "__main__":
    run_main(main)
