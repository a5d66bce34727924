"""Replay a trained policy in deployment mode and record it for the rerun viewer.

    python -m legged_manip.play <run-dir> [--checkpoint N] [--episodes K] [--num-envs M] [--out FILE.rrd]
    python -m legged_manip.play --policy exported.onnx|exported.pt [--task widow_go1 | <run-dir>] [...]

Deployment mode: the actor's latent comes from the adaptation module phi (history of proprio states), and the
action is the distribution's mean. The env is the task as it was trained (randomization and pushes included), with
``--num-envs`` worlds on ``--device``. With ``--policy`` an exported TorchScript or ONNX file is run instead of a
checkpoint; it is fed the ``policy`` and ``history`` observation groups.

For every finished episode it prints the Vel Error (episode sum of |v_x^cmd - v_x| + |w^cmd - w_z|), the EE error
(mean over the episode [cm]) and the survival (steps survived / the episode limit, and whether it timed out). The
recording (``.rrd``, open with ``rerun FILE.rrd``) holds the bodies, the EE goal and trajectory, the commands and
the error curves over time of the first ``--record-envs`` worlds.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from legged_manip.envs.config import EnvCfg
from legged_manip.tasks.registry import get_task, make_env
from legged_manip.train import TrainArgs, check_device, latest_checkpoint, load_run_args, readable_checkpoint
from legged_manip.validation import ConfigError

APP_ID = "legged_manip_play"
"""Application id of the recordings."""
TRUNK_HALF_SIZE = (0.3762 / 2.0, 0.0935 / 2.0, 0.114 / 2.0)
"""Half extents of the Go1 trunk collision box [m] (URDF)."""
POLICY_SUFFIXES = {".onnx": "onnx", ".pt": "torchscript", ".jit": "torchscript", ".ts": "torchscript"}
"""Exported-policy file suffixes and the runtime that loads them."""


@dataclass(kw_only=True)
class PlayArgs:
    """What a replay is made of."""

    run_dir: str = ""
    """Run directory (``logs/<task>/<run>``): its env config and, without ``policy``, its checkpoint."""
    checkpoint: int | None = None
    """Iteration of the checkpoint ``model_<N>.pt`` to load; the newest when ``None``."""
    episodes: int = 1
    """Stop after this many finished episodes (over all envs)."""
    num_envs: int = 1
    """Number of simulated worlds (``env.sim.num_envs``)."""
    out: str = ""
    """Recording file (``.rrd``); default: ``play_<checkpoint>.rrd`` in the run directory (or the policy's)."""
    spawn: bool = False
    """Stream to a rerun viewer started for the purpose instead of writing a file."""
    device: str = "cpu"
    """Simulation and policy device."""
    policy: str = ""
    """Exported policy (``.onnx`` or TorchScript ``.pt``) to run instead of a checkpoint."""
    task: str | None = None
    """Registered task whose default env config is used when no run directory is given (``widow_go1``)."""
    episode_length_s: float | None = None
    """Override ``termination.episode_length_s`` [s] (shorter episodes for a quick look)."""
    max_steps: int = 0
    """Stop after this many policy steps even if fewer episodes finished (0: no limit)."""
    record_envs: int = 4
    """Worlds drawn in the recording (the first ones); the metrics cover every world."""
    trail: int = 250
    """Points of the EE and EE-goal trajectories drawn (the most recent ones)."""
    seed: int | None = None
    """Override ``env.sim.seed`` (randomization, commands, goals)."""
    video: str = ""
    """Also render world 0 offscreen to this ``.mp4`` or ``.gif`` (robot, EE goal, velocity command)."""
    video_every: int = 2
    """Policy steps per video frame (2: 25 frames per second of simulated time)."""
    mode: str = "replay"
    """``replay`` (the task's commands), ``teleop`` (keyboard) or ``tags`` (simulated tag tracking); see
    ``legged_manip.evaluate.interactive``."""
    tag_noise: float = 0.0
    """``tags`` mode: detection noise per tag and camera axis [m]."""
    tag_latency: float = 0.0
    """``tags`` mode: detection latency [s]."""
    two_tags: bool = False
    """``tags`` mode: average two tags on the target."""


def parse_args(argv: list[str]) -> PlayArgs:
    """Parse and check the command line (nothing is built)."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.play", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    d = PlayArgs()
    parser.add_argument("run_dir", nargs="?", default=d.run_dir, help="run directory (logs/<task>/<run>)")
    parser.add_argument("--checkpoint", type=int, default=d.checkpoint, metavar="N",
                        help="load model_<N>.pt (default: the newest)")
    parser.add_argument("--episodes", type=int, default=d.episodes, metavar="K", help="finished episodes to run")
    parser.add_argument("--num-envs", type=int, default=d.num_envs, metavar="M", help="simulated worlds")
    parser.add_argument("--out", default=d.out, metavar="FILE.rrd", help="recording file")
    parser.add_argument("--spawn", action="store_true", help="open a rerun viewer instead of writing a file")
    parser.add_argument("--device", default=d.device, help="cpu or cuda:<k>")
    parser.add_argument("--policy", default=d.policy, metavar="FILE", help="exported policy (.onnx or .pt)")
    parser.add_argument("--task", default=d.task, help="registered task, when no run directory is given")
    parser.add_argument("--episode-length-s", type=float, default=d.episode_length_s, metavar="SECONDS",
                        help="override termination.episode_length_s")
    parser.add_argument("--max-steps", type=int, default=d.max_steps, help="stop after this many steps (0: no limit)")
    parser.add_argument("--record-envs", type=int, default=d.record_envs, help="worlds drawn in the recording")
    parser.add_argument("--trail", type=int, default=d.trail, help="points of the drawn EE trajectories")
    parser.add_argument("--seed", type=int, default=d.seed, help="override env.sim.seed")
    parser.add_argument("--video", default=d.video, metavar="FILE", help="render world 0 to FILE.mp4 or FILE.gif")
    parser.add_argument("--video-every", type=int, default=d.video_every, metavar="N",
                        help="policy steps per video frame")
    parser.add_argument("--mode", default=d.mode, help="replay, teleop (keyboard) or tags (simulated tag tracking)")
    parser.add_argument("--tag-noise", type=float, default=d.tag_noise, metavar="METRES", help="tags: detection noise")
    parser.add_argument("--tag-latency", type=float, default=d.tag_latency, metavar="SECONDS",
                        help="tags: detection latency")
    parser.add_argument("--two-tags", action="store_true", help="tags: average two tags on the target")
    ns = parser.parse_args(argv)
    args = PlayArgs(**vars(ns))
    check_args(args)
    return args


def check_args(args: PlayArgs) -> None:
    """Raise ``ConfigError`` naming the first bad option."""
    for name in ("episodes", "num_envs"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')}: {getattr(args, name)} must be >= 1")
    for name in ("max_steps", "record_envs", "trail"):
        if getattr(args, name) < 0:
            raise ConfigError(f"--{name.replace('_', '-')}: {getattr(args, name)} must be >= 0")
    if args.episode_length_s is not None and not (math.isfinite(args.episode_length_s) and args.episode_length_s > 0):
        raise ConfigError(f"--episode-length-s: {args.episode_length_s} must be a positive number of seconds")
    if not args.run_dir and not args.policy:
        raise ConfigError("give a run directory, or an exported policy with --policy FILE")
    check_device(args.device)
    if args.video:
        from legged_manip.video import check_video_path

        try:
            check_video_path(args.video)
        except ValueError as err:
            raise ConfigError(str(err)) from None
        if args.video_every < 1:
            raise ConfigError(f"--video-every: {args.video_every} must be >= 1")
    if args.policy:
        if args.checkpoint is not None:
            raise ConfigError("--checkpoint and --policy exclude each other (an exported policy needs no checkpoint)")
        suffix = Path(args.policy).suffix.lower()
        if suffix not in POLICY_SUFFIXES:
            raise ConfigError(f"--policy: {args.policy} must end in one of {sorted(POLICY_SUFFIXES)}")
        if not Path(args.policy).is_file():
            raise ConfigError(f"--policy: {args.policy} does not exist")
    from legged_manip.evaluate.interactive import MODES
    from legged_manip.evaluate.tags import TagCfg

    if args.mode not in MODES:
        raise ConfigError(f"--mode: {args.mode!r} must be one of {list(MODES)}")
    TagCfg(noise_std=args.tag_noise, latency_s=args.tag_latency, two_tags=args.two_tags)  # --tag-* in range
    if args.out and not args.spawn and Path(args.out).suffix != ".rrd":
        raise ConfigError(f"--out: {args.out} must end in .rrd")


def env_config(args: PlayArgs) -> tuple[EnvCfg, TrainArgs | None]:
    """The env config of the replay (the run's, or the task's defaults) with the play overrides applied."""
    train_args: TrainArgs | None = None
    if args.run_dir:
        train_args = load_run_args(Path(args.run_dir))
        if args.task is not None and args.task != train_args.task:
            raise ConfigError(f"--task: {args.task!r} differs from the run's task {train_args.task!r}")
        env_cfg = train_args.env
    else:
        task = args.task or "widow_go1"
        try:
            spec = get_task(task)
        except KeyError as err:
            raise ConfigError(f"--task: {err.args[0]}") from None
        env_cfg = spec.env_cfg_factory(num_envs=args.num_envs, device=args.device)
    sim = dataclasses.replace(env_cfg.sim, num_envs=args.num_envs, device=args.device,
                              **({} if args.seed is None else {"seed": args.seed}))
    changes: dict[str, Any] = {"sim": sim}
    if args.episode_length_s is not None:
        changes["termination"] = dataclasses.replace(env_cfg.termination, episode_length_s=args.episode_length_s)
    env_cfg = dataclasses.replace(env_cfg, **changes)
    if args.mode != "replay":  # commands come from the mode: no resampling, no pushes, long episodes for teleop
        from legged_manip.evaluate.drive import evaluation_env_cfg

        length = args.episode_length_s or (3600.0 if args.mode == "teleop" else env_cfg.termination.episode_length_s)
        env_cfg = evaluation_env_cfg(env_cfg, num_envs=args.num_envs, device=args.device, seed=env_cfg.sim.seed,
                                     terrain=env_cfg.sim.terrain.kind, episode_length_s=length)
    return env_cfg, train_args


def checkpoint_path(run_dir: Path, iteration: int | None) -> Path:
    """``model_<iteration>.pt`` of ``run_dir`` (the newest when ``None``); the error lists the ones there."""
    if iteration is None:
        return readable_checkpoint(latest_checkpoint(run_dir))
    path = run_dir / f"model_{iteration}.pt"
    if not path.is_file():
        have = sorted(int(p.stem.split("_")[1]) for p in run_dir.glob("model_*.pt"))
        raise FileNotFoundError(f"--checkpoint: no model_{iteration}.pt in {run_dir}; checkpoints there: {have}")
    return readable_checkpoint(path)


class ExportedPolicy:
    """An exported deployable policy (TorchScript or ONNX) called on the env's observations."""

    def __init__(self, path: Path, obs_dim: int, history_shape: tuple[int, int], device: torch.device) -> None:
        """Load ``path`` and check its input widths against the env's ``(obs_dim, (T, d))``."""
        self.path = path
        self.device = device
        self.kind = POLICY_SUFFIXES[path.suffix.lower()]
        if self.kind == "onnx":
            import onnxruntime as ort

            from rsl_rl_ext.export import read_onnx_metadata

            self.meta = read_onnx_metadata(path)
            self._session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        else:
            from rsl_rl_ext.export import read_torchscript_metadata

            try:
                self.meta = read_torchscript_metadata(path)
            except ValueError:
                self.meta = {}
            self._module = torch.jit.load(str(path), map_location="cpu")
            self._module.eval()
        inputs = self.meta.get("inputs")
        if inputs:
            want = {"obs": [-1, obs_dim], "history": [-1, *history_shape]}
            for name, shape in want.items():
                if list(inputs.get(name, shape)) != shape:
                    raise ConfigError(f"--policy: {path} takes {name} of shape {inputs[name]}, the env gives {shape}")

    def __call__(self, obs: Any) -> torch.Tensor:
        """Actions ``(N, A)`` on the env device from the ``policy`` and ``history`` groups."""
        state = obs["policy"].detach().float().cpu()
        history = obs["history"].detach().float().cpu()
        if self.kind == "onnx":
            (actions,) = self._session.run(["actions"], {"obs": state.numpy(), "history": history.numpy()})
            return torch.as_tensor(actions).to(self.device)
        with torch.no_grad():
            return self._module(state, history).to(self.device)


def load_policy(args: PlayArgs, env: Any, train_args: TrainArgs | None) -> tuple[Callable[[Any], torch.Tensor], str]:
    """The deployment-mode policy and a one-line description of where it comes from."""
    if args.policy:
        obs = env.get_observations()
        policy = ExportedPolicy(Path(args.policy), int(obs["policy"].shape[-1]),
                                (int(obs["history"].shape[1]), int(obs["history"].shape[2])), env.device)
        return policy, f"{policy.kind} policy {args.policy}"
    from rsl_rl_ext.runner import ROAOnPolicyRunner

    assert train_args is not None
    ckpt = checkpoint_path(Path(args.run_dir), args.checkpoint)
    runner = ROAOnPolicyRunner(env, train_args.agent.to_rsl_rl_dict(), log_dir=None, device=args.device)
    runner.load(str(ckpt), map_location=args.device)
    actor = runner.get_inference_policy(device=args.device)
    source = getattr(actor, "latent_source", "none")
    return actor, f"checkpoint {ckpt} (latent from {'phi' if source == 'adaptation' else source}, deterministic)"


def default_out(args: PlayArgs) -> Path:
    """Where the recording goes when ``--out`` is not given."""
    if args.policy:
        p = Path(args.policy)
        return p.with_name(f"play_{p.stem}_{p.suffix.lstrip('.')}.rrd")
    run_dir = Path(args.run_dir)
    ckpt = checkpoint_path(run_dir, args.checkpoint)
    return run_dir / f"play_{ckpt.stem}.rrd"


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

    def log_step(self, step: int, errors: dict[str, torch.Tensor]) -> None:
        """Log the current state of the recorded worlds at ``step`` (``errors``: per-step values per env)."""
        if self.n == 0:
            return
        from legged_manip.envs import math_utils as mu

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
        cmds = env.vel_commands[:n].detach().cpu()
        calves = list(sim.body_idx.calves)
        gripper = sim.body_idx.gripper
        err = {k: v[:n].detach().cpu() for k, v in errors.items()}
        for i in range(n):
            p = f"world/env_{i}"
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

    def episode_end(self, env_id: int, result: dict[str, Any]) -> None:
        """Clear the trajectories of a recorded world whose episode ended, and log the result as text."""
        if env_id >= self.n:
            return
        self.ee_trail[env_id] = []
        self.goal_trail[env_id] = []
        self.rec.log(f"plots/env_{env_id}/episodes", self.rr.TextLog(format_result(result)))

    def close(self) -> None:
        """Flush and close the stream."""
        self.rec.flush()
        self.rec.disconnect()


def format_result(r: dict[str, Any]) -> str:
    """One line describing an episode's result."""
    end = "timed out" if r["timed_out"] else "terminated"
    return (f"episode {r['episode']} (env {r['env']}): Vel Error {r['vel_error']:.2f} | EE error "
            f"{r['ee_error_cm']:.1f} cm | survival {r['steps']}/{r['max_steps']} ({100 * r['survival']:.0f} %, {end})")


def summary_table(results: list[dict[str, Any]]) -> str:
    """A plain-text table of the episodes and their means."""
    head = f"{'episode':>7} {'env':>4} {'Vel Error':>10} {'EE err [cm]':>11} {'steps':>11} {'survival':>8} {'end':>10}"
    lines = [head, "-" * len(head)]
    for r in results:
        lines.append(f"{r['episode']:>7} {r['env']:>4} {r['vel_error']:>10.2f} {r['ee_error_cm']:>11.1f} "
                     f"{str(r['steps']) + '/' + str(r['max_steps']):>11} {100 * r['survival']:>7.0f}% "
                     f"{'time-out' if r['timed_out'] else 'terminated':>10}")
    if results:
        m = summarize(results)
        time_outs = f"{100 * m['timed_out']:.0f}% t-out"  # the share of episodes that ran to the time limit
        lines.append("-" * len(head))
        lines.append(f"{'mean':>7} {'':>4} {m['vel_error']:>10.2f} {m['ee_error_cm']:>11.1f} {m['steps']:>11.0f} "
                     f"{100 * m['survival']:>7.0f}% {time_outs:>10}")
    return "\n".join(lines)


def summarize(results: list[dict[str, Any]]) -> dict[str, float]:
    """Means over the episodes of each numeric result."""
    keys = ("vel_error", "ee_error_cm", "ee_error_sum", "steps", "survival", "timed_out")
    return {k: sum(float(r[k]) for r in results) / len(results) for k in keys} if results else {}


def play(args: PlayArgs) -> dict[str, Any]:
    """Run the replay; returns ``{"episodes": [per-episode dicts], "summary": means, "recording": path | None,
    "steps": policy steps run, "policy": description}``.

    Each episode dict has ``episode``, ``env``, ``vel_error`` (episode sum), ``ee_error_cm`` (episode mean [cm]),
    ``ee_error_sum`` (episode sum [m]), ``steps``, ``max_steps``, ``survival`` (steps / max_steps) and ``timed_out``.
    """
    check_args(args)
    env_cfg, train_args = env_config(args)
    out = None if args.spawn else (Path(args.out) if args.out else default_out(args))
    env = make_env(env_cfg)
    policy, source = load_policy(args, env, train_args)
    print(f"policy: {source}\nenv: {env.num_envs} worlds on {env.device}, episodes of {env.max_episode_length} steps")
    recorder = Recorder(env, args.record_envs, args.trail, out, args.spawn)
    video = None
    if args.video:
        from legged_manip.video import VideoRecorder

        video = VideoRecorder(env, Path(args.video), every=args.video_every)

    from legged_manip.evaluate.interactive import make_mode
    from legged_manip.evaluate.tags import TagCfg

    mode = make_mode(args.mode, env, TagCfg(noise_std=args.tag_noise, latency_s=args.tag_latency,
                                            two_tags=args.two_tags))
    n, dev = env.num_envs, env.device
    prev_vel = torch.zeros(n, device=dev)
    prev_ee = torch.zeros(n, device=dev)
    results: list[dict[str, Any]] = []
    step = 0
    obs = env.get_observations()
    recorder.log_step(step, {"vel_error": prev_vel, "ee_error_cm": prev_ee})
    if video is not None:
        video.log_step(step)
    with torch.inference_mode():
        while len(results) < args.episodes and (args.max_steps == 0 or step < args.max_steps):
            if mode is not None:
                mode.before_step(step)
            actions = policy(obs)
            obs, _, dones, extras = env.step(actions)
            step += 1
            sums = env.episode_sums  # this step's episode sums, before the env zeroed the finished envs
            vel_sum, ee_sum, steps_sum = sums["vel_error"], sums["ee_error"], sums["steps"]
            errors = {"vel_error": vel_sum - prev_vel, "ee_error_cm": 100.0 * (ee_sum - prev_ee)}
            prev_vel = vel_sum.masked_fill(dones, 0.0)
            prev_ee = ee_sum.masked_fill(dones, 0.0)
            recorder.log_step(step, errors)
            if video is not None:
                video.log_step(step)
            if mode is not None and mode.after_step(step, recorder):
                break
            time_outs = extras["time_outs"]
            for env_id in dones.nonzero().flatten().tolist():
                if len(results) >= args.episodes:
                    break
                steps = int(steps_sum[env_id])
                result = {
                    "episode": len(results), "env": env_id,
                    "vel_error": float(vel_sum[env_id]),
                    "ee_error_cm": 100.0 * float(ee_sum[env_id]) / max(steps, 1),
                    "ee_error_sum": float(ee_sum[env_id]),
                    "steps": steps, "max_steps": int(env.max_episode_length),
                    "survival": steps / float(env.max_episode_length), "timed_out": bool(time_outs[env_id]),
                }
                results.append(result)
                recorder.episode_end(env_id, result)
                if video is not None:
                    video.episode_end(env_id, step)
                print(format_result(result), flush=True)
    if mode is not None:
        mode.close()
    recorder.close()
    video_path = video.close() if video is not None else None
    if len(results) < args.episodes:
        print(f"stopped after --max-steps {args.max_steps}: {len(results)} of {args.episodes} episodes finished")
    print()
    print(summary_table(results))
    if out is not None:
        print(f"\nrecording: {out} (open with `rerun {out}`)")
    if video_path is not None:
        print(f"video: {video_path}")
    return {"episodes": results, "summary": summarize(results), "recording": None if out is None else str(out),
            "steps": step, "policy": source, "video": None if video_path is None else str(video_path)}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point; returns what :func:`play` returns."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        args = parse_args(argv)
        return play(args)
    except (ConfigError, FileNotFoundError) as err:
        raise SystemExit(f"error: {err}") from None


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    main()
