"""Replay a trained policy in deployment mode and record it for the rerun viewer.

    python -m legged_manip.play <run-dir> [--checkpoint N] [--episodes K] [--num-envs M] [--out FILE.rrd]
    python -m legged_manip.play --policy exported.onnx|exported.pt [--task widow_go1 | <run-dir>] [...]

Deployment mode: the actor's latent comes from the adaptation module phi (history of proprio states), and the
action is the distribution's mean. The env is the task as it was trained (randomization and pushes included), with
``--num-envs`` worlds on ``--device``. With ``--policy`` an exported TorchScript or ONNX file is run instead of a
checkpoint, through the deploy runtime's backends (``legged_manip.deploy.runtime``); it is fed the ``policy`` and
``history`` observation groups.

For every finished episode it prints the Vel Error (episode sum of |v_x^cmd - v_x| + |w^cmd - w_z|), the EE error
(mean over the episode [cm]) and the survival (steps survived / the episode limit, and whether it timed out). The
recording (``.rrd``, open with ``rerun FILE.rrd``; see ``legged_manip.recorder``) holds the bodies, the EE goal and
trajectory, the commands and the error curves over time of the first ``--record-envs`` worlds. It goes into the
run directory when the run is one's own (under ``logs/`` or outside the repository), and under
``logs/evaluations/`` for a folder of the repository such as the shipped ``resources/policies/widow_go1``
(``legged_manip.runs.outputs_dir``); ``--out`` sets the file. rsl-rl's printout of the networks is shown with
``--verbose`` only.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import torch
import tyro

from confcheck import ConfigError
from legged_manip import LOGS_DIR, policies
from legged_manip.cli import INTERRUPTED, check_device, run_main
from legged_manip.cli_help import help_registry, plain_help
from legged_manip.deploy.runtime import POLICY_SUFFIXES
from legged_manip.envs.config import EnvCfg
from legged_manip.progress import Progress, count
from legged_manip.recorder import Recorder
from legged_manip.run_args import TrainArgs
from legged_manip.runs import checkpoint_path, load_run_args, outputs_dir
from legged_manip.tasks.registry import get_task, make_env


@dataclass(kw_only=True)
class PlayArgs:
    """What a replay is made of."""

    run_dir: Annotated[str, tyro.conf.Positional, tyro.conf.arg(metavar="RUN-DIR")] = ""
    """Run directory (``logs/<task>/<run>``): its env config and, without ``policy``, its checkpoint."""
    checkpoint: int | None = None
    """Iteration of the checkpoint ``model_<N>.pt`` to load; the newest when ``None``."""
    episodes: int = 1
    """Stop after this many finished episodes (over all envs)."""
    num_envs: int = 1
    """Number of simulated worlds (``env.sim.num_envs``)."""
    out: str = ""
    """Recording file (``.rrd``); default: ``play_<checkpoint>.rrd`` in the run directory (or the policy's folder),
    or in its folder under ``<logs-dir>/evaluations/`` when that is a folder of the repository (a shipped policy)."""
    logs_dir: str = str(LOGS_DIR)
    """Root of the default outputs about the repository's own (read-only) folders: ``<logs-dir>/evaluations/``."""
    spawn: bool = False
    """Stream to a rerun viewer started for the purpose instead of writing a file."""
    device: str = "cpu"
    """Simulation and policy device (``cpu`` or ``cuda:<k>``)."""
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
    """Also render world 0 offscreen to this ``.mp4`` or ``.gif`` (the shaded robot on its terrain, EE goal,
    commanded and measured velocity; ``legged_manip.video``)."""
    video_every: int = 2
    """Policy steps per video frame (2: 25 frames per second of simulated time)."""
    frame: str = ""
    """Also write the middle frame of the ``--video`` to this ``.png``."""
    mode: str = "replay"
    """``replay`` (the task's commands), ``teleop`` (keyboard) or ``tags`` (simulated tag tracking); see
    ``legged_manip.evaluate.interactive``."""
    tag_noise: float = 0.0
    """``tags`` mode: detection noise per tag and camera axis [m]."""
    tag_latency: float = 0.0
    """``tags`` mode: detection latency [s]."""
    two_tags: bool = False
    """``tags`` mode: average two tags on the target."""
    verbose: bool = False
    """Print rsl-rl's printout of the networks (observation sets, actor and critic) when the checkpoint loads."""


def parse_args(argv: list[str]) -> PlayArgs:
    """Parse and check the command line (nothing is built); an unknown flag exits with status 2, naming it."""
    args = tyro.cli(PlayArgs, args=argv, prog="python -m legged_manip.play", description=plain_help(__doc__),
                    registry=help_registry())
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
    if args.run_dir and not Path(args.run_dir).exists():
        raise ConfigError(f"RUN-DIR: run directory {args.run_dir} does not exist")
    check_device(args.device)
    if args.video:
        from legged_manip.video import check_video_path

        try:
            check_video_path(args.video)
        except ValueError as err:
            raise ConfigError(str(err)) from None
        if args.video_every < 1:
            raise ConfigError(f"--video-every: {args.video_every} must be >= 1")
    if args.frame:
        from legged_manip.video import check_frame_path

        if not args.video:
            raise ConfigError(f"--frame: {args.frame} is a frame of the video; give --video FILE too")
        try:
            check_frame_path(args.frame)
        except ValueError as err:
            raise ConfigError(str(err)) from None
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
    if args.mode == "teleop" and not sys.stdin.isatty():
        raise ConfigError("--mode teleop reads keys from a terminal, and standard input is none here: run it in a "
                          "terminal (or replay a policy: --mode replay)")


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


def load_policy(args: PlayArgs, env: Any, train_args: TrainArgs | None) -> tuple[Callable[[Any], torch.Tensor], str]:
    """The deployment-mode policy of ``args`` (``--policy`` or the run's checkpoint) and where it comes from."""
    return policies.load_policy(env, run_dir=args.run_dir, checkpoint=args.checkpoint, device=args.device,
                                policy_file=args.policy, train_args=train_args, verbose=args.verbose)


def default_out(args: PlayArgs) -> Path:
    """Where the recording goes when ``--out`` is not given: ``play_<checkpoint>.rrd`` (``play_<name>_<type>.rrd``
    with ``--policy``) in :func:`~legged_manip.runs.outputs_dir` of the run directory (of the policy's folder); when
    that file exists already (an earlier replay of the same checkpoint), ``..._2.rrd``, ``..._3.rrd``: a replay never
    overwrites another."""
    if args.policy:
        p = Path(args.policy)
        path = outputs_dir(p.parent, args.logs_dir) / f"play_{p.stem}_{p.suffix.lstrip('.')}.rrd"
    else:
        run_dir = Path(args.run_dir)
        ckpt = checkpoint_path(run_dir, args.checkpoint)
        path = outputs_dir(run_dir, args.logs_dir) / f"play_{ckpt.stem}.rrd"
    k = 2
    free = path
    while free.exists():
        free = path.with_name(f"{path.stem}_{k}{path.suffix}")
        k += 1
    return free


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


def step_bound(args: PlayArgs, num_envs: int, max_episode_steps: int) -> int:
    """The most policy steps the replay can take: each world ends an episode within ``max_episode_steps``, so
    ``--episodes K`` over ``num_envs`` worlds have ended after ``ceil(K / num_envs)`` episode lengths; ``--max-steps``
    caps it."""
    bound = -(-args.episodes // num_envs) * (max_episode_steps + 1)
    return min(bound, args.max_steps) if args.max_steps else bound


def summarize(results: list[dict[str, Any]]) -> dict[str, float]:
    """Means over the episodes of each numeric result."""
    keys = ("vel_error", "ee_error_cm", "ee_error_sum", "steps", "survival", "timed_out")
    return {k: sum(float(r[k]) for r in results) / len(results) for k in keys} if results else {}


def play(args: PlayArgs) -> dict[str, Any]:
    """Run the replay; returns ``{"episodes": [per-episode dicts], "summary": means, "recording": path | None,
    "steps": policy steps run, "policy": description}``.

    Each episode dict has ``episode``, ``env``, ``vel_error`` (episode sum), ``ee_error_cm`` (episode mean [cm]),
    ``ee_error_sum`` (episode sum [m]), ``steps``, ``max_steps``, ``survival`` (steps / max_steps) and ``timed_out``.
    Ctrl-C stops the replay: the recording and the video are closed with every step run, the finished episodes'
    table is printed, and ``SystemExit(130)`` follows.
    """
    check_args(args)
    env_cfg, train_args = env_config(args)
    out = None if args.spawn else (Path(args.out) if args.out else default_out(args))
    task = train_args.task if train_args is not None else args.task or "widow_go1"
    env = make_env(env_cfg, task=task)
    policy, source = load_policy(args, env, train_args)
    print(f"policy: {source}\nenv: {count(env.num_envs, 'world')} on {env.device}, episodes of "
          f"{count(int(env.max_episode_length), 'step')}")
    recorder = Recorder(env, args.record_envs, args.trail, out, args.spawn)
    video = None
    if args.video:
        from legged_manip.video import VideoRecorder

        video = VideoRecorder(env, Path(args.video), every=args.video_every,
                              frame_path=Path(args.frame) if args.frame else None)

    from legged_manip.evaluate.interactive import make_mode
    from legged_manip.evaluate.tags import TagCfg

    mode = make_mode(args.mode, env, TagCfg(noise_std=args.tag_noise, latency_s=args.tag_latency,
                                            two_tags=args.two_tags))
    n, dev = env.num_envs, env.device
    prev_vel = torch.zeros(n, device=dev)
    prev_ee = torch.zeros(n, device=dev)
    results: list[dict[str, Any]] = []
    step = 0
    progress = None if args.mode == "teleop" else Progress("play", step_bound(args, n, int(env.max_episode_length)),
                                                            "step", at_most=True)
    obs = env.get_observations()
    recorder.log_step(step, {"vel_error": prev_vel, "ee_error_cm": prev_ee})
    if video is not None:
        video.log_step(step)
    interrupted = False
    try:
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
                    recorder.episode_end(env_id, format_result(result))
                    if video is not None:
                        video.episode_end(env_id, step)
                    print(format_result(result), flush=True)
                if progress is not None:
                    progress.update(step, f"{len(results)} of {count(args.episodes, 'episode')} finished")
    except KeyboardInterrupt:  # Ctrl-C: keep the recording, the video and the finished episodes
        interrupted = True
    if mode is not None:
        mode.close()
    recorder.close()
    video_path = video.close() if video is not None else None
    if interrupted:
        print(f"\ninterrupted (Ctrl-C) after {count(step, 'step')}: {len(results)} of {args.episodes} episodes "
              f"finished; the recording and the video keep every step run")
    elif len(results) < args.episodes:
        print(f"stopped after --max-steps {args.max_steps}: {len(results)} of {args.episodes} episodes finished")
    print()
    print(summary_table(results))
    if out is not None:
        print(f"\nrecording: {out} (open with `rerun {out}`)")
    if video_path is not None:
        print(f"video: {video_path}" + (f" (frame: {args.frame})" if args.frame else ""))
    if interrupted:
        raise SystemExit(INTERRUPTED)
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
    run_main(main)
