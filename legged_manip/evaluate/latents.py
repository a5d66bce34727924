"""Deployment with phi against the privileged encoder mu: the gap that Regularized Online Adaptation closes.

    python -m legged_manip.evaluate latents <run-dir> [<run-dir> ...] [--worlds K] [--seconds S] [--seed S]

For each run the task is rebuilt as it was trained (randomization, pushes and random commands included) and every
world plays one episode per latent with the deterministic policy: once with z_t from the adaptation module phi (the
proprio history, what a robot deploys) and once from the privileged encoder mu (the simulator's extrinsics e_t).
Both use the same seed, so the same start states, commands and dynamics draws. The table gives, per run and latent,
the velocity error per step (|v_x^cmd - v_x| + |w^cmd - w_z|), the EE error [cm], the episode length and the share
of episodes that ran to the time limit; the gap rows give phi's value minus mu's. An expert-mode run has no phi:
it gets the mu row only.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import torch

from confcheck import Range
from legged_manip.envs.config import EnvCfg
from legged_manip.evaluate.checks import check_config
from legged_manip.progress import Progress, count

LATENTS_PATH = "latents"
"""Name of a :class:`LatentsEvalCfg` in messages of fields without a flag."""
LATENTS_FLAGS: dict[str, str] = {"worlds": "--worlds", "seconds": "--seconds", "seed": "--seed", "device": "--device"}
"""Field path -> the flag of ``python -m legged_manip.evaluate latents`` that sets it."""


@dataclass(kw_only=True, frozen=True)
class LatentsEvalCfg:
    """Settings of a phi-against-mu evaluation."""

    worlds: Annotated[int, Range(1, 100000, integer=True)] = 64
    """Worlds, one episode each per latent."""
    seconds: Annotated[float | None, Range(0.0, 3600.0, low_open=True)] = None
    """Episode length [s]; ``None``: the run's (``termination.episode_length_s``)."""
    seed: Annotated[int, Range(0, 2**63 - 1, integer=True)] = 0
    """``sim.seed`` of the evaluation env (the same for both latents)."""
    device: str = "cpu"
    """Simulation and policy device."""

    def __post_init__(self) -> None:
        """Check the declared bounds once (names: :data:`LATENTS_FLAGS`)."""
        check_config(self, LATENTS_PATH, LATENTS_FLAGS)


@dataclass(frozen=True)
class LatentResult:
    """What the worlds did under one run's policy with one latent."""

    run: str
    """The run directory."""
    mode: str
    """The run's training mode (``roa``, ``rma``, ``expert``)."""
    latent: str
    """``phi`` or ``mu``."""
    episodes: int
    """Episodes measured (one per world)."""
    vel_error_per_step: float
    """Mean over the episodes of the velocity error per step |v_x^cmd - v_x| + |w^cmd - w_z|."""
    ee_error_cm: float
    """Mean over the episodes of the episode's mean EE error [cm]."""
    episode_steps: float
    """Mean episode length [policy steps]."""
    timed_out: float
    """Share of the episodes that ran to the time limit."""
    max_steps: int
    """The episode limit [policy steps]."""


def episode_means(vel_sum: torch.Tensor, ee_sum: torch.Tensor, steps: torch.Tensor,
                  timed_out: torch.Tensor) -> dict[str, float]:
    """Means over episodes of the per-step velocity error, the mean EE error [cm], the length and the time-outs.

    Args:
        vel_sum: (E,) episode sums of the velocity error.
        ee_sum: (E,) episode sums of the EE error [m].
        steps: (E,) episode lengths [steps] (at least 1).
        timed_out: (E,) bool, the episode ran to the time limit.
    """
    n = steps.to(torch.float64).clamp(min=1.0)
    return {"vel_error_per_step": float((vel_sum.double() / n).mean()),
            "ee_error_cm": float((100.0 * ee_sum.double() / n).mean()),
            "episode_steps": float(steps.double().mean()), "timed_out": float(timed_out.double().mean())}


def run_episodes(env: Any, policy: Callable[[Any], torch.Tensor],
                 progress: Progress | None = None) -> dict[str, torch.Tensor]:
    """Step ``env`` under ``policy`` until every world has ended its first episode; returns per world the episode
    sums ``vel_sum``, ``ee_sum`` [m], ``steps`` and ``timed_out`` of that first episode.

    The env's running sums (``env.episode_sums``, read after each step and before it zeroes the finished worlds)
    are the ones training logs. ``progress`` (its total: the episode limit + 1 steps) hears of every step.
    """
    n, dev = env.num_envs, env.device
    done = torch.zeros(n, dtype=torch.bool, device=dev)
    out = {"vel_sum": torch.zeros(n, device=dev), "ee_sum": torch.zeros(n, device=dev),
           "steps": torch.zeros(n, device=dev), "timed_out": torch.zeros(n, dtype=torch.bool, device=dev)}
    obs = env.get_observations()
    limit = int(env.max_episode_length) + 1
    with torch.inference_mode():
        for step in range(limit):
            obs, _, dones, extras = env.step(policy(obs))
            first = dones & ~done
            sums = env.episode_sums
            out["vel_sum"] = torch.where(first, sums["vel_error"], out["vel_sum"])
            out["ee_sum"] = torch.where(first, sums["ee_error"], out["ee_sum"])
            out["steps"] = torch.where(first, sums["steps"].to(out["steps"].dtype), out["steps"])
            out["timed_out"] = torch.where(first, extras["time_outs"].to(torch.bool), out["timed_out"])
            done |= dones
            if progress is not None:
                progress.update(step + 1,
                                lambda done=done: f"{int(done.sum())} of {count(n, 'world')} ended their episode")
            if bool(done.all()):
                break
    if not bool(done.all()):
        raise RuntimeError(f"{int((~done).sum())} of {n} worlds did not end an episode in {limit} steps")
    return out


def evaluate_run(run: str, env_cfg: EnvCfg, mode: str, cfg: LatentsEvalCfg,
                 load_policy: Callable[[Any, str], Callable[[Any], torch.Tensor]],
                 log: Callable[[str], None] = print,
                 on_result: Callable[[LatentResult], None] | None = None) -> list[LatentResult]:
    """One :class:`LatentResult` per latent the run has (mu alone for an expert-mode run).

    Args:
        run: The run directory (for the table).
        env_cfg: The run's env config; the worlds, device, seed and (if set) episode length are replaced.
        mode: The run's training mode (``agent.algorithm.mode``).
        cfg: Evaluation settings.
        load_policy: ``policy = load_policy(env, latent)``.
        log: Progress lines.
        on_result: Called with each latent's result as soon as it is measured (what a Ctrl-C later keeps).
    """
    from legged_manip.tasks.registry import make_env

    sim = dataclasses.replace(env_cfg.sim, num_envs=cfg.worlds, device=cfg.device, seed=cfg.seed)
    changes: dict[str, Any] = {"sim": sim}
    if cfg.seconds is not None:
        changes["termination"] = dataclasses.replace(env_cfg.termination, episode_length_s=cfg.seconds)
    env_cfg = dataclasses.replace(env_cfg, **changes)
    results = []
    for latent in (("mu",) if mode == "expert" else ("phi", "mu")):
        started = time.monotonic()
        env = make_env(env_cfg)
        policy = load_policy(env, latent)
        progress = Progress(f"{run}, latent {latent}", int(env.max_episode_length) + 1, "step", at_most=True,
                            out=log)
        ep = run_episodes(env, policy, progress)
        means = episode_means(ep["vel_sum"], ep["ee_sum"], ep["steps"], ep["timed_out"])
        results.append(LatentResult(run=run, mode=mode, latent=latent, episodes=cfg.worlds,
                                    max_steps=int(env.max_episode_length), **means))
        if on_result is not None:
            on_result(results[-1])
        log(f"{run} ({mode}), latent {latent}: {count(cfg.worlds, 'episode')} ({time.monotonic() - started:.0f} s "
            f"wall)")
    return results


def latents_table(results: Sequence[LatentResult]) -> str:
    """The results as a Markdown table (one row per run and latent), then the phi - mu gap of each run."""
    rows = ["| run | mode | latent | vel error per step | EE error [cm] | episode steps | timed out |",
            "|---|---|---|---|---|---|---|"]
    for r in results:
        rows.append(f"| {r.run} | {r.mode} | {r.latent} | {r.vel_error_per_step:.3f} | {r.ee_error_cm:.1f} | "
                    f"{r.episode_steps:.0f} / {r.max_steps} | {100 * r.timed_out:.0f} % |")
    gaps = latent_gaps(results)
    if gaps:
        rows += ["", "| run | mode | gap phi - mu: vel error per step | EE error [cm] | episode steps | timed out |",
                 "|---|---|---|---|---|---|"]
        for g in gaps:
            rows.append(f"| {g['run']} | {g['mode']} | {g['vel_error_per_step']:+.3f} | {g['ee_error_cm']:+.1f} | "
                        f"{g['episode_steps']:+.0f} | {100 * g['timed_out']:+.0f} % |")
    return "\n".join(rows)


def latent_gaps(results: Sequence[LatentResult]) -> list[dict[str, Any]]:
    """Per run with both latents: phi's value minus mu's for each measured quantity."""
    by_run: dict[str, dict[str, LatentResult]] = {}
    for r in results:
        by_run.setdefault(r.run, {})[r.latent] = r
    gaps = []
    for run, rs in by_run.items():
        if "phi" in rs and "mu" in rs:
            phi, mu = rs["phi"], rs["mu"]
            gaps.append({"run": run, "mode": phi.mode, **{
                k: getattr(phi, k) - getattr(mu, k)
                for k in ("vel_error_per_step", "ee_error_cm", "episode_steps", "timed_out")}})
    return gaps


def write_results(results: Sequence[LatentResult], out: Path, cfg: LatentsEvalCfg, header: str) -> Path:
    """Write ``latents.md`` (header and tables) and ``latents.json`` (config, results, gaps) into ``out``; returns
    the table's path."""
    out.mkdir(parents=True, exist_ok=True)
    table = out / "latents.md"
    table.write_text(f"{header}\n\n{latents_table(results)}\n")
    (out / "latents.json").write_text(json.dumps(
        {"config": dataclasses.asdict(cfg), "results": [dataclasses.asdict(r) for r in results],
         "gaps": latent_gaps(results)}, indent=1))
    return table
