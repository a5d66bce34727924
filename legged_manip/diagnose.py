"""Why episodes end: termination causes, episode lengths and per-step reward terms under scripted actions.

    python -m legged_manip.diagnose <task> [--envs 16] [--seconds 5] [--terrain rough|flat|reference] [--device cpu]
                                           [--actions zero gaussian trot] [--seed 0] [--set field=value ...]

For each action source it rolls the task's env out for ``--seconds`` and prints:

- ``zero``: all actions 0 (every joint held at its default target: the standing controller);
- ``gaussian``: actions drawn from N(0, std) with the task's initial policy std (``agent.actor.init_std``), i.e.
  the exploration noise of an untrained policy around a zero mean;
- ``trot``: the scripted open-loop trot of :mod:`legged_manip.gaits` (2 Hz, about 0.6 m/s forward on flat ground),
  the arm held at its default: what the reward pays a gait, against ``zero``'s standing still;

the number of finished episodes by cause (height, tilt split into roll and pitch, time-out, non-finite), their
mean length, the base height above the ground, and the mean per step of every reward term's contribution
(weight x term / divisor) and of both streams. The penalties count at their full weights (``rewards.penalty_ramp_steps``
is set to 0; ``--set rewards.penalty_ramp_steps=8000`` shows the start of the ramp instead). Nothing is trained
or written.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from dataclasses import dataclass

import torch

from confcheck import ConfigError
from legged_manip.cli import run_main
from legged_manip.envs.config import EnvCfg
from legged_manip.sim.config import TERRAIN_KINDS
from legged_manip.tasks.registry import get_task, make_env, task_names

ACTION_SOURCES = ("zero", "gaussian", "trot")


@dataclass
class RolloutReport:
    """What one scripted rollout measured."""

    actions: str
    """Action source (one of :data:`ACTION_SOURCES`)."""
    env_steps: int
    """Env steps simulated (envs x policy steps)."""
    finished: dict[str, int]
    """Finished episodes by cause: height, tilt, time_out, nonfinite (one cause each)."""
    tilt_roll: int
    """Tilt terminations in which the roll rule fired."""
    tilt_pitch: int
    """Tilt terminations in which the pitch rule fired."""
    mean_episode_steps: float
    """Mean length of the finished episodes [policy steps] (nan when none finished)."""
    first_termination_step: float
    """Mean step at which each env's first episode ended early (height or tilt), nan when none did."""
    base_height_mean: float
    """Mean base height above the ground under the feet over all env steps [m]."""
    base_height_min: float
    """Lowest base height seen [m]."""
    term_means: dict[str, float]
    """Mean per env step of each term's contribution to its stream."""
    stream_means: dict[str, float]
    """Mean per env step of each stream (manip, loco) as the learner gets it (after ``rewards.positive_streams``)."""
    raw_stream_means: dict[str, float]
    """Mean per env step of each stream's sum of terms, before any clipping."""
    positive_fraction: dict[str, float]
    """Fraction of env steps in which each stream's sum of terms is positive."""

    def format(self) -> str:
        """A human-readable block."""
        total = sum(self.finished.values())
        lines = [f"== actions: {self.actions} ({self.env_steps} env steps) ==",
                 f"finished episodes: {total}  " + "  ".join(f"{k} {v}" for k, v in self.finished.items())
                 + f"  (tilt: roll rule {self.tilt_roll}, pitch rule {self.tilt_pitch})",
                 f"mean episode length of finished episodes: {self.mean_episode_steps:.1f} steps; "
                 f"first early termination at step {self.first_termination_step:.1f} on average",
                 f"base height above ground: mean {self.base_height_mean:.4f} m, min {self.base_height_min:.4f} m",
                 "reward per step (weight x term / divisor):"]
        for name, value in self.term_means.items():
            lines.append(f"  {name:<28s} {value:+.6f}")
        for name, value in self.stream_means.items():
            lines.append(f"  {'stream ' + name:<28s} {value:+.6f}   (sum of terms {self.raw_stream_means[name]:+.6f}, "
                         f"positive in {100.0 * self.positive_fraction[name]:.1f} % of steps)")
        return "\n".join(lines)


def rollout(env_cfg: EnvCfg, actions: str, steps: int, std: tuple[float, ...], seed: int = 0) -> RolloutReport:
    """Run one env of ``env_cfg`` for ``steps`` policy steps under the ``actions`` source and measure it.

    Args:
        env_cfg: The task's env config (number of envs, device and terrain included).
        actions: One of :data:`ACTION_SOURCES`.
        steps: Policy steps to run.
        std: Per-action std of the Gaussian actions (18 values).
        seed: Seed of the Gaussian actions.
    """
    if actions not in ACTION_SOURCES:
        raise ConfigError(f"actions: {actions!r} is not one of {list(ACTION_SOURCES)}")
    env = make_env(env_cfg)
    n, dev = env.num_envs, env.device
    gen = torch.Generator(device=dev).manual_seed(seed)
    std_t = torch.tensor(std, device=dev)
    finished = {k: 0 for k in ("height", "tilt", "time_out", "nonfinite")}
    tilt_roll = tilt_pitch = 0
    term_sums: dict[str, float] = {}
    stream_sums = torch.zeros(2, device=dev)
    raw_sums = torch.zeros(2, device=dev)
    positive_counts = torch.zeros(2, device=dev)
    length_sum, length_count = 0.0, 0
    first_term = torch.full((n,), float("nan"), device=dev)
    height_sum, height_min = 0.0, float("inf")
    from legged_manip.envs.rewards import STREAMS
    from legged_manip.gaits import trot_offsets

    term_stream = {t.name: STREAMS.index(t.stream) for t in env.reward_terms}
    legs = env.robot.leg_slice
    leg_scale = torch.tensor(env_cfg.control.leg_delta_range, device=dev)

    for t in range(1, steps + 1):
        if actions == "zero":
            a = torch.zeros(n, env.num_actions, device=dev)
        elif actions == "trot":
            a = torch.zeros(n, env.num_actions, device=dev)
            a[:, legs] = (trot_offsets((t - 1) * env.dt, env.robot).to(dev) / leg_scale).expand(n, -1)
        else:
            a = torch.randn(n, env.num_actions, generator=gen, device=dev) * std_t
        lengths_before = env.episode_length_buf.clone() + 1
        env.step(a)
        info = env.step_info
        causes = info["causes"]
        done = torch.zeros(n, dtype=torch.bool, device=dev)
        for k in finished:
            finished[k] += int(causes[k].sum())
            done |= causes[k]
        early = causes["height"] | causes["tilt"]
        tilt_roll += int((causes["tilt"] & info["roll_tilt"]).sum())
        tilt_pitch += int((causes["tilt"] & info["pitch_tilt"]).sum())
        first_term = torch.where(early & first_term.isnan(), torch.full_like(first_term, float(t)), first_term)
        length_sum += float(lengths_before[done].sum())
        length_count += int(done.sum())
        raw = torch.zeros(n, 2, device=dev)
        for name, value in info["contributions"].items():
            term_sums[name] = term_sums.get(name, 0.0) + float(value.sum())
            raw[:, term_stream[name]] += value
        raw_sums += raw.sum(0)
        positive_counts += (raw > 0.0).sum(0)
        stream_sums += info["streams"].sum(0)
        height_sum += float(info["base_height"].sum())
        height_min = min(height_min, float(info["base_height"].min()))
    total = n * steps
    valid = first_term[~first_term.isnan()]
    return RolloutReport(
        actions=actions, env_steps=total, finished=finished, tilt_roll=tilt_roll, tilt_pitch=tilt_pitch,
        mean_episode_steps=length_sum / length_count if length_count else float("nan"),
        first_termination_step=float(valid.mean()) if valid.numel() else float("nan"),
        base_height_mean=height_sum / total, base_height_min=height_min,
        term_means={k: v / total for k, v in term_sums.items()},
        stream_means={s: float(stream_sums[i]) / total for i, s in enumerate(STREAMS)},
        raw_stream_means={s: float(raw_sums[i]) / total for i, s in enumerate(STREAMS)},
        positive_fraction={s: float(positive_counts[i]) / total for i, s in enumerate(STREAMS)},
    )


def _apply_override(cfg: object, dotted: str, raw: str) -> object:
    """``cfg`` with the field at ``dotted`` (e.g. ``termination.base_height``) set to ``raw`` parsed as a literal."""
    import ast

    head, _, rest = dotted.partition(".")
    if isinstance(cfg, dict):  # e.g. rewards.terms.<name>: an entry of a dict-valued field
        if head not in cfg:
            raise ConfigError(f"--set {dotted}: no entry {head!r} here; entries are {sorted(cfg)}")
        current = cfg[head]
    elif dataclasses.is_dataclass(cfg) and head in {f.name for f in dataclasses.fields(cfg)}:
        current = getattr(cfg, head)
    else:
        raise ConfigError(f"--set {dotted}: no field {head!r} here")
    if rest:
        value = _apply_override(current, rest, raw)
    else:
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = raw
    return {**cfg, head: value} if isinstance(cfg, dict) else dataclasses.replace(cfg, **{head: value})


def main(argv: list[str] | None = None) -> list[RolloutReport]:
    """Command-line entry point; returns the reports it printed."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.diagnose", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("task", choices=task_names())
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--terrain", choices=TERRAIN_KINDS, default=None, help="default: the task's terrain")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--actions", nargs="+", choices=ACTION_SOURCES, default=list(ACTION_SOURCES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                        help="env config overrides, e.g. termination.base_height=0.25")
    args = parser.parse_args(argv)
    spec = get_task(args.task)
    try:
        env_cfg = spec.env_cfg_factory(num_envs=args.envs, device=args.device)
        env_cfg = dataclasses.replace(env_cfg, rewards=dataclasses.replace(env_cfg.rewards, penalty_ramp_steps=0))
        if args.terrain is not None:
            terrain = dataclasses.replace(env_cfg.sim.terrain, kind=args.terrain)
            env_cfg = dataclasses.replace(env_cfg, sim=dataclasses.replace(env_cfg.sim, terrain=terrain))
        for item in args.set:
            field, sep, raw = item.partition("=")
            if not sep:
                raise ConfigError(f"--set {item!r}: expected FIELD=VALUE")
            env_cfg = _apply_override(env_cfg, field, raw)
    except ConfigError as err:
        raise SystemExit(f"error: {err}") from None
    std = spec.agent_cfg_factory().actor.init_std
    steps = env_cfg.seconds_to_steps(args.seconds)
    print(f"task {args.task}: {args.envs} envs, {steps} policy steps, terrain {env_cfg.sim.terrain.kind}, "
          f"height termination {env_cfg.termination.base_height} m, tilt {env_cfg.termination.roll_limit} rad")
    reports = []
    for source in args.actions:
        report = rollout(env_cfg, source, steps, std, seed=args.seed)
        print(report.format(), flush=True)
        reports.append(report)
    return reports


if __name__ == "__main__":
    run_main(main, sys.argv[1:])
