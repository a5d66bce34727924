"""The policy process: an exported policy (or the zero-action standing controller) behind the UDP bridge.

    python -m legged_manip.deploy.policy_node POLICY.onnx|POLICY.pt [--host 127.0.0.1] [--port 17001]
    python -m legged_manip.deploy.policy_node --zero [--robot NAME] [...]

It prints ``listening on HOST:PORT`` once bound (``--port 0`` picks a free port), answers every accepted observation
with joint targets, and exits on the robot's SHUTDOWN message or after ``--idle-timeout-s`` without datagrams,
printing its counters as one ``summary {json}`` line. ``--inject`` damages chosen outgoing actions (testing only).
The robot (payload widths, default pose, finger range) is the one the export's metadata names; ``--robot`` names
it for ``--zero`` (default ``legged_manip.robot.DEFAULT_ROBOT``) and, with a policy, must agree with the export.
Imports numpy, onnxruntime or torch, and the deploy package: nothing from the simulator or the training code.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import socket
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from legged_manip.deploy.bridge import DEFAULT_POLICY_PORT, FaultySocket, PolicyServer, parse_faults
from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime, RobotObservation, default_pose_targets
from legged_manip.robot import DEFAULT_ROBOT, RobotDescription, get_robot

STARTUP_TIMEOUT_S = 120.0
"""How long a spawned policy process may take to load its policy and bind its port [s]."""


def zero_controller(robot: RobotDescription) -> Callable[[RobotObservation, bool, bool], np.ndarray]:
    """The standing controller of ``robot``: action zero, i.e. its default pose held by the PD, whatever the
    observation (a ``controller(obs, episode_start, held_default) -> targets`` of :class:`PolicyServer`)."""
    targets = default_pose_targets(robot)

    def controller(obs: RobotObservation, episode_start: bool, held_default: bool) -> np.ndarray:
        """The default pose."""
        return targets.copy()

    return controller


def build_parser() -> argparse.ArgumentParser:
    """The command line of the policy process."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.deploy.policy_node", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", nargs="?", type=Path, default=None, help="exported policy (.onnx or .pt)")
    parser.add_argument("--zero", action="store_true", help="serve the zero-action standing controller instead")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind")
    parser.add_argument("--port", type=int, default=DEFAULT_POLICY_PORT, help="UDP port to bind (0: a free one)")
    parser.add_argument("--idle-timeout-s", type=float, default=30.0, help="exit after this long without datagrams")
    parser.add_argument("--action-clip", type=float, default=DeployCfg.action_clip, help="clip of the actions")
    parser.add_argument("--finger-opening", type=float, default=None,
                        help="default finger opening [m] (default: the robot's finger_open)")
    parser.add_argument("--robot", default=None,
                        help=f"registered robot (default: the export's, or {DEFAULT_ROBOT!r} with --zero)")
    parser.add_argument("--inject", default="", metavar="N:KIND,...",
                        help="damage outgoing datagram N (drop, corrupt, truncate, duplicate, delay, reorder)")
    parser.add_argument("--record", type=Path, default=None, metavar="FILE.npz",
                        help="write the targets sent, by observation seq")
    return parser


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point; returns the summary it prints."""
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if (args.policy is None) == (not args.zero):
        parser.error("give an exported policy file or --zero (not both)")
    if not 0 <= args.port <= 65535:
        parser.error(f"--port: {args.port} is outside [0, 65535]")
    if not args.idle_timeout_s > 0:
        parser.error(f"--idle-timeout-s: {args.idle_timeout_s} must be > 0")
    try:
        faults = parse_faults(args.inject)
        cfg = DeployCfg(action_clip=args.action_clip, finger_opening=args.finger_opening)
        robot = None if args.robot is None else get_robot(args.robot)
        if args.zero:
            robot = robot or get_robot(DEFAULT_ROBOT)
            cfg.finger_opening_for(robot)  # the same range check as a policy's
            controller = zero_controller(robot)
        else:
            runtime = PolicyRuntime.from_file(args.policy, cfg, robot)
            robot, controller = runtime.robot, runtime.step
    except KeyError as err:
        parser.error(f"--robot: {err.args[0]}")
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))

    sock: Any = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((args.host, args.port))
    host, port = sock.getsockname()
    if faults:
        sock = FaultySocket(sock, faults)
    print(f"listening on {host}:{port}", flush=True)
    server = PolicyServer(controller, robot, sock)
    try:
        server.serve(idle_timeout_s=args.idle_timeout_s)
    except KeyboardInterrupt:
        pass
    finally:
        sock.close()
    summary = server.summary()
    if args.record is not None:
        seqs = np.asarray(sorted(server.sent), dtype=np.int64)
        targets = (np.stack([server.sent[s] for s in seqs]) if seqs.size
                   else np.zeros((0, robot.num_actuated), np.float32))
        np.savez(args.record, obs_seq=seqs, targets=targets)
    print("summary " + json.dumps(summary), flush=True)
    return summary


def spawn_policy_process(policy: Path | None, *, host: str = "127.0.0.1", port: int = 0, inject: str = "",
                         record: Path | None = None, action_clip: float = DeployCfg.action_clip,
                         finger_opening: float | None = None, robot: str | None = None,
                         idle_timeout_s: float = 60.0) -> tuple[subprocess.Popen, int]:
    """Start a policy process (``policy`` file, or the zero controller when ``None``) and wait until it listens.

    ``finger_opening`` ``None`` is the robot's ``finger_open``; ``robot`` is a registered robot name (``--robot``:
    the zero controller's robot, or the one a policy's export must name), ``None`` for the default.

    Returns:
        The process (its stdout is a pipe) and the UDP port it bound.

    Raises:
        RuntimeError: when it does not print ``listening on`` within ``STARTUP_TIMEOUT_S``.
    """
    cmd = [sys.executable, "-m", "legged_manip.deploy.policy_node"]
    cmd += ["--zero"] if policy is None else [str(policy)]
    cmd += ["--host", host, "--port", str(port), "--idle-timeout-s", repr(float(idle_timeout_s)),
            "--action-clip", repr(float(action_clip))]
    if finger_opening is not None:
        cmd += ["--finger-opening", repr(float(finger_opening))]
    if robot is not None:
        cmd += ["--robot", robot]
    if inject:
        cmd += ["--inject", inject]
    if record is not None:
        cmd += ["--record", str(record)]
    environment = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=environment)
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], STARTUP_TIMEOUT_S)
    line = proc.stdout.readline() if ready else ""
    if not line.startswith("listening on "):
        proc.kill()
        proc.wait()
        raise RuntimeError(f"the policy process did not start (first line {line!r}, exit code {proc.poll()})")
    return proc, int(line.rsplit(":", 1)[1])


def stop_policy_process(proc: subprocess.Popen, timeout_s: float = 30.0) -> dict[str, Any]:
    """Wait for a spawned policy process to exit (after SHUTDOWN) and return its printed summary (``{}`` if none)."""
    try:
        out, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    for line in out.splitlines():
        if line.startswith("summary "):
            return json.loads(line[len("summary "):])
    return {}


if __name__ == "__main__":
    main()
