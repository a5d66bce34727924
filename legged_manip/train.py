"""Train a unified whole-body policy.

    python -m legged_manip.train <task> [--preset cpu|cpu-mujoco|paper] [--device cpu|cuda:0] [--field.sub-field value]
    python -m legged_manip.train --resume logs/<task>/<run> [--agent.max-iterations N]

Every field of the env and agent configs is a flag (--help lists them with their docstrings). The presets:

    cpu          Newton on Warp's CPU device, 16 envs x 24 steps x 80 iterations: the pipeline, not learning
    cpu-mujoco   MuJoCo C worlds on the CPU's cores, 256 envs x 40 steps x 3000 iterations, flat: learns without a GPU
    paper        5000 envs x 40 steps x 10000 iterations, for a GPU (--device cuda:0)

Without --preset: cpu-mujoco on a machine without CUDA (one line says so), else cpu; --device or
--env.sim.backend without --preset keeps cpu. An explicit --preset is always used. Timing: the README.
A run lives in logs/<task>/<timestamp>_<run-name>/.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import datetime
import io
import itertools
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import yaml

from confcheck import ConfigError
from legged_manip.cli import RunFailed, check_device, run_main
from legged_manip.cli_help import help_registry
from legged_manip.obs_layout import ACTOR_EXTRA_GROUPS, ACTOR_GROUP_FLAGS
from legged_manip.progress import count
from legged_manip.run_args import TrainArgs, plain
from legged_manip.runs import (
    ARGS_FILE,
    METRICS_FILE,
    checkpoint_file,
    checkpoint_iteration,
    checkpoints,
    latest_checkpoint,
    load_run_args,
    new_run_dir,
    readable_checkpoint,
    record_session,
    write_configs,
    write_git_state,
)
from legged_manip.sim.config import warp_device_error
from legged_manip.sim.mujoco_chunks import WorkerFailure
from legged_manip.tasks.presets import PRESET_DEVICES, preset_cfgs
from legged_manip.tasks.registry import get_task, make_env, task_names

RESUME_OVERRIDES = ("agent.max_iterations", "agent.save_interval", "agent.algorithm.adaptation_interval", "device",
                    "plot", "rsl_rl_console")
"""Fields that ``--resume RUN`` accepts as flags (the rest of a run's config is fixed by its checkpoint).

``--agent.algorithm.adaptation-interval 1`` on a resume makes every further iteration an adaptation iteration: the
policy, mu and the critic stay frozen and phi is fitted to mu's latent on the rollouts of its own latent, which is
RMA's second phase after an ``--agent.algorithm.mode rma`` run (``docs/workflows.md``)."""


def parse_args(argv: list[str], devices: bool = True) -> TrainArgs | tuple[str, Path] | tuple[str, Path, TrainArgs]:
    """Parse the command line; returns the run's args, ``("resume", run_dir)``, or, when flags follow the run
    directory, ``("resume", run_dir, args)`` with the run's args and those flags applied. ``devices=False`` skips
    the check that ``--device`` exists on this machine."""
    import tyro

    if "--resume" in argv:
        i = argv.index("--resume")
        if i + 1 >= len(argv):
            raise SystemExit("--resume needs a run directory")
        run_dir, rest = Path(argv[i + 1]), argv[:i] + argv[i + 2:]
        if rest and not rest[0].startswith("-"):
            raise SystemExit(f"--resume takes the task and every setting from the run's record: drop {rest[0]!r} "
                             f"(python -m legged_manip.train --resume {run_dir} [--agent.max-iterations N])")
        if not rest:
            return ("resume", run_dir)
        return ("resume", run_dir, resume_args(run_dir, rest))
    if len(argv) >= 2 and argv[0] == "--task":  # the task as a flag, as --help lists it
        argv = [argv[1], *argv[2:]]
    if not argv or argv[0].startswith("-"):
        if argv[:1] in (["--help"], ["-h"]):
            print(__doc__)
            print(f"registered tasks: {', '.join(task_names())}\nrun `python -m legged_manip.train <task> --help`")
            raise SystemExit(0)
        raise SystemExit(f"usage: python -m legged_manip.train <task> [flags]; tasks: {', '.join(task_names())}")
    task, rest = argv[0], argv[1:]
    try:
        get_task(task)
    except KeyError as err:
        raise SystemExit(str(err.args[0])) from None
    if "--preset" in rest:
        i = rest.index("--preset")
        preset = rest[i + 1] if i + 1 < len(rest) else ""
    else:
        preset, note = default_preset(rest)
        if note and not {"-h", "--help"} & set(rest):
            print(note, flush=True)
    env, agent = preset_cfgs(task, preset)
    device = PRESET_DEVICES.get(preset, "cpu")
    default = TrainArgs(task=task, preset=preset, device=device, env=env, agent=agent)  # type: ignore[arg-type]
    args = tyro.cli(TrainArgs, default=default, args=rest, description=__doc__, registry=help_registry(),
                    prog=f"python -m legged_manip.train {task}")
    if args.task != task:
        raise SystemExit("the task is the first positional argument; do not pass --task")
    return resolve(args, devices=devices)


PINNING_FLAGS = ("--device", "--env.sim.backend", "--env.sim.device")
"""Flags after which a command line without ``--preset`` keeps the ``cpu`` preset: they choose the simulator."""


def default_preset(flags: list[str], cuda: bool | None = None) -> tuple[str, str]:
    """The preset of a command line without ``--preset``, and a line saying why (empty when there is nothing to say).

    Without CUDA (``cuda``: ``torch.cuda.is_available()`` when None) it is ``cpu-mujoco``, the preset that learns on
    a CPU; with CUDA, or when ``flags`` choose the device or backend (:data:`PINNING_FLAGS`), it is ``cpu``, the
    Newton pipeline check. An explicit ``--preset`` is always honoured (the caller does not ask then)."""
    if any(f == p or f.startswith(p + "=") for f in flags for p in PINNING_FLAGS):
        return "cpu", ""
    if cuda is None:
        import torch

        cuda = torch.cuda.is_available()
    if cuda:
        return "cpu", ("no --preset: the cpu preset (Newton, 16 envs x 24 steps x 80 iterations, a pipeline check); "
                       "--preset paper for the GPU run that learns")
    return "cpu-mujoco", ("no --preset and no CUDA here: --preset cpu-mujoco, the preset that learns on a CPU "
                          "(MuJoCo C worlds, 256 envs x 40 steps x 3000 iterations, hours on 2 cores; add "
                          "--agent.max-iterations 100 for a few minutes, or --preset cpu for the Newton pipeline)")


def _leaves(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Dotted field paths of a (nested) dataclass -> values."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out.update(_leaves(value, f"{prefix}{f.name}."))
        else:
            out[f"{prefix}{f.name}"] = value
    return out


def _flag(path: str) -> str:
    """The command-line flag of a dotted field path."""
    return "--" + path.replace("_", "-")


def resume_args(run_dir: Path, flags: list[str]) -> TrainArgs:
    """The run's args with ``flags`` applied; only :data:`RESUME_OVERRIDES` may change (a ConfigError names the
    others)."""
    import tyro

    stored = load_run_args(run_dir)
    changed = tyro.cli(TrainArgs, default=stored, args=flags, description=__doc__, registry=help_registry(),
                       prog=f"python -m legged_manip.train --resume {run_dir}")
    before, after = _leaves(stored), _leaves(changed)
    refused = [p for p in after if after[p] != before[p] and p not in RESUME_OVERRIDES and p != "env.sim.device"]
    if refused:
        allowed = ", ".join(_flag(p) for p in RESUME_OVERRIDES)
        raise ConfigError(f"--resume keeps the run's config; {', '.join(_flag(p) for p in refused)} cannot change "
                          f"(allowed: {allowed}); start a new run to change it")
    sim = dataclasses.replace(changed.env.sim, device=changed.device)
    return dataclasses.replace(changed, env=dataclasses.replace(changed.env, sim=sim))


def record_resume(run_dir: Path, args: TrainArgs, checkpoint: Path) -> dict[str, list[Any]]:
    """Store the resumed run's args and append what changed to ``params/resumes.yaml``; returns the changes."""
    before, after = _leaves(load_run_args(run_dir)), _leaves(args)
    changes = {p: [plain(before[p]), plain(after[p])] for p in after if after[p] != before[p]}
    log = run_dir / "params" / "resumes.yaml"
    entries = yaml.safe_load(log.read_text()) if log.exists() else []
    entries.append({"time": datetime.datetime.now().isoformat(timespec="seconds"), "checkpoint": checkpoint.name,
                    "changes": changes})
    log.write_text(yaml.safe_dump(entries, sort_keys=False))
    write_configs(run_dir, args)
    return changes


def resolve(args: TrainArgs, devices: bool = True) -> TrainArgs:
    """Apply ``--device`` to the env config and validate the combination (before anything is built); ``devices``:
    also check that the device exists here."""
    problem = warp_device_error(args.device)
    if problem:
        raise ConfigError(f"--device: {problem}")
    if devices:
        check_device(args.device)
    sim = dataclasses.replace(args.env.sim, device=args.device)
    env = dataclasses.replace(args.env, sim=sim)
    agent = with_actor_groups(args.agent, env)
    if args.run_dir and (Path(args.run_dir) / ARGS_FILE).exists() and int(os.getenv("RANK", "0")) == 0:
        raise ConfigError(f"run_dir: {args.run_dir} already holds a run; continue it with --resume {args.run_dir}")
    if args.init_from:
        init_checkpoint(args.init_from)  # a missing or unreadable checkpoint fails here, before anything is built
    return dataclasses.replace(args, env=env, agent=agent)


def with_actor_groups(agent: Any, env: Any) -> Any:
    """``agent`` with the groups its env gives the actor besides s_t (``ee_error`` with ``env.policy_ee_error``,
    ``height_scan`` with ``env.policy_height_scan``) after the actor's groups, in that order, where not named yet.

    Raises:
        ConfigError: the actor's groups name such a group while the env does not give it.
    """
    actor = tuple(agent.obs_groups.get("actor", ()))
    for group in ACTOR_EXTRA_GROUPS:
        field_name = ACTOR_GROUP_FLAGS[group]
        if group in actor and not getattr(env, field_name):
            raise ConfigError(f"--agent.obs-groups: the actor reads {group!r}, which the env gives only with "
                              f"--env.{field_name.replace('_', '-')}")
    added = tuple(group for group in ACTOR_EXTRA_GROUPS
                  if getattr(env, ACTOR_GROUP_FLAGS[group]) and group not in actor)
    if not added:
        return agent
    return dataclasses.replace(agent, obs_groups={**agent.obs_groups, "actor": (*actor, *added)})


def init_checkpoint(path: str | Path) -> Path:
    """The readable checkpoint that ``--init-from`` names: the file itself, or a run directory's newest; raises
    ConfigError naming the field otherwise."""
    path = Path(path)
    if path.is_dir():
        if not checkpoints(path):
            raise ConfigError(f"init_from: {path} holds no checkpoint (model_<it>.pt)")
        path = latest_checkpoint(path)
    elif not path.is_file():
        raise ConfigError(f"init_from: {path} is neither a checkpoint file nor a run directory")
    return readable_checkpoint(path)


INIT_LOAD_CFG = {"actor": True, "critic": True, "optimizer": False, "iteration": False, "adaptation_optimizer": False,
                 "num_updates": False}
"""What ``--init-from`` takes from a checkpoint: the networks only (rsl-rl's ``load_cfg``)."""


def source_beta(checkpoint: Path) -> float | None:
    """The advantage-mixing beta that the run of ``checkpoint`` had reached at its iteration, from the run's
    ``metrics.csv`` beside it (None when the file or the row is missing or unreadable)."""
    try:
        iteration = checkpoint_iteration(checkpoint)
        with open(checkpoint.parent / METRICS_FILE, newline="") as f:
            for row in csv.DictReader(f):
                if int(float(row["iteration"])) == iteration:
                    return float(row["beta"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return None


def beta_restart_note(checkpoint: Path, start_beta: float) -> str | None:
    """A warning when ``--init-from`` restarts beta below what the checkpoint's run had reached, else None (every
    schedule of a new run starts at its first update)."""
    reached = source_beta(checkpoint)
    if reached is None or start_beta >= reached - 1e-6:
        return None
    return (f"note: beta starts at {start_beta:g}, the run of {checkpoint.name} had reached {reached:g}; to carry "
            f"the mixing on, pass --agent.algorithm.beta-schedule.start {reached:g}")


STD_PARAMETERS = ("std_param", "log_std_param")
"""Names of the action-std parameters in the actor's state dict (its distribution's ``scalar`` or ``log`` std)."""
CRITIC_INPUT_WEIGHT = "mlp.trunk.0.weight"
"""The critic's first layer in its state dict: (hidden, input width)."""


def insert_zero_columns(state: dict, key: str, current: dict, spans: Sequence[tuple[int | None, int]]) -> int:
    """Widen ``state[key]`` (a first layer, (hidden, inputs)) to ``current[key]``'s width, in place, with zero
    columns at each ``(at, count)`` of ``spans`` (columns of the widened layer; ``at`` None: the last ``count``), so
    the widened layer maps every old input as before and ignores the new ones.

    Returns:
        The columns added (0 when a key is missing, the hidden widths differ, the spans overlap or leave the layer, or
        the widths differ by anything but the spans' total; loading then reports the mismatch).
    """
    import torch

    old, new = state.get(key), current.get(key)
    inserted = sum(n for _, n in spans)
    if old is None or new is None or inserted <= 0 or old.shape[0] != new.shape[0]:
        return 0
    width = new.shape[1]
    if old.shape[1] + inserted != width:
        return 0
    added = torch.zeros(width, dtype=torch.bool)
    for at, n in spans:
        at = width - n if at is None else at
        if n < 0 or not 0 <= at <= width - n:
            return 0
        added[at:at + n] = True
    if int(added.sum()) != inserted:
        return 0
    widened = old.new_zeros(new.shape)
    widened[:, ~added.to(old.device)] = old
    state[key] = widened
    return inserted


def widen_critic_input(loaded: dict, current: dict, appended: int) -> int:
    """Widen the first layer of checkpoint ``loaded``'s critic to ``current``'s input, in place, when this run's
    critic reads the checkpoint's inputs followed by ``appended`` more (``--env.critic-height-scan`` appends its
    heights last): the new inputs get zero weights, so the widened critic values every state as the old one did.
    Returns the columns added (:func:`insert_zero_columns`)."""
    return insert_zero_columns(loaded.get("critic_state_dict") or {}, CRITIC_INPUT_WEIGHT, current, ((None, appended),))


ACTOR_INPUT_WEIGHT = "mlp.trunk.0.weight"
"""The actor's first layer in its state dict: (hidden, the actor's groups then the latent)."""


def widen_actor_input(loaded: dict, current: dict, optional: Sequence[tuple[int, int]]) -> int:
    """Widen the first layer of checkpoint ``loaded``'s actor to ``current``'s, in place, when the checkpoint's actor
    lacks some of this run's ``optional`` groups, each an ``(at, count)`` span of this run's columns (the groups
    after s_t, before the latent: ``--env.policy-ee-error``, ``--env.policy-height-scan``): the groups it lacks are
    the one combination of spans whose counts add up to the widths' difference, and their inputs get zero weights,
    so the widened actor acts as the checkpoint's did. Returns the columns added (:func:`insert_zero_columns`; 0
    when no single combination fits)."""
    state = loaded.get("actor_state_dict") or {}
    old, new = state.get(ACTOR_INPUT_WEIGHT), current.get(ACTOR_INPUT_WEIGHT)
    if old is None or new is None:
        return 0
    missing = new.shape[1] - old.shape[1]
    fits = [spans for k in range(1, len(optional) + 1) for spans in itertools.combinations(optional, k)
            if sum(n for _, n in spans) == missing]
    if len(fits) != 1:
        return 0
    return insert_zero_columns(state, ACTOR_INPUT_WEIGHT, current, fits[0])


def keep_current_std(loaded: dict, current: dict) -> list[str]:
    """Replace, in place, the action-std parameters of checkpoint ``loaded``'s actor by those of ``current`` (this
    run's actor state, its ``agent.actor.init_std``), for ``--no-init-from-std``; returns the keys replaced."""
    state = loaded.get("actor_state_dict") or {}
    keys = [k for k in state if k.split(".")[-1] in STD_PARAMETERS and k in current]
    for key in keys:
        state[key] = current[key].detach().clone().to(state[key].device)
    return keys


def init_networks(runner: Any, path: Path, device: str, critic: bool = True, appended_critic_inputs: int = 0,
                  std: bool = True, optional_actor_inputs: Sequence[tuple[int, int]] = ()) -> int:
    """Load the actor (and with ``critic`` the critic) weights of checkpoint ``path`` into ``runner``
    (``--init-from``); a checkpoint of other network shapes raises ConfigError naming the field. A critic that
    reads ``appended_critic_inputs`` inputs more than the checkpoint's, appended last, is widened
    (:func:`widen_critic_input`); returns the critic's columns added. An actor whose ``optional_actor_inputs``
    spans ``(at, count)`` the checkpoint's lacks is widened the same way (:func:`widen_actor_input`). Without
    ``std`` the actor keeps its own initial action std (:func:`keep_current_std`)."""
    import torch

    loaded = torch.load(path, weights_only=False, map_location=device)
    if not std:
        keep_current_std(loaded, runner.alg._raw_actor.state_dict())
    widen_actor_input(loaded, runner.alg._raw_actor.state_dict(), optional_actor_inputs)
    added = widen_critic_input(loaded, runner.alg._raw_critic.state_dict(), appended_critic_inputs) if critic else 0
    try:
        runner.alg.load(loaded, {**INIT_LOAD_CFG, "critic": critic}, strict=True)
    except (RuntimeError, KeyError) as err:
        first = str(err).splitlines()[0]
        raise ConfigError(f"init_from: {path} does not fit this run's networks ({type(err).__name__}: {first}); "
                          f"the actor and critic configs must match the checkpoint's run") from None
    return added


def actor_group_columns(env: Any) -> tuple[tuple[int, int], ...]:
    """Where each group the actor reads besides s_t enters its first layer, ``(at, count)`` in order: after s_t
    (``env.actor_extra_blocks``); empty when the actor reads s_t alone."""
    spans, at = [], env.obs_layouts.policy.dim
    for _, width in env.actor_extra_blocks:
        spans.append((at, width))
        at += width
    return tuple(spans)


def init_env_state(env: Any, path: Path) -> bool:
    """Hand the env state saved in checkpoint ``path`` (``infos["env_state"]``, e.g. the curriculum's levels) to
    ``env.load_state_dict`` (``--init-from`` with ``--init-from-env-state``); False when the checkpoint holds none,
    the env keeps no state or the env did not take it (a state that does not fit it, or levels of a run without a
    curriculum)."""
    import torch

    infos = torch.load(path, weights_only=False, map_location="cpu").get("infos")
    restore = getattr(env, "load_state_dict", None)
    if not callable(restore) or not isinstance(infos, dict) or "env_state" not in infos:
        return False
    return restore(infos["env_state"]) is not False


class MetricsWriter:
    """Per-iteration scalars to ``metrics.csv`` and a one-line summary on the console (an iteration callback)."""

    COLUMNS = ("iteration", "env_steps", "samples_per_s", "reward_manip", "reward_loco", "episode_vel_error",
               "episode_ee_error", "ee_error_cm", "episode_steps", "vel_error_per_step", "term_height",
               "term_tilt", "term_time_out", "term_nonfinite", "penalty_scale", "beta", "lambda", "adaptation_phase",
               "surrogate_loss", "value_loss", "adaptation_loss", "roa_regularizer", "std_leg", "std_arm",
               "leg_action_change", "terrain_level", "episodes_ended", "mirror_loss")
    EPISODE_COLUMNS = ("reward_manip", "reward_loco", "episode_vel_error", "episode_ee_error", "ee_error_cm",
                       "episode_steps", "vel_error_per_step", "term_height", "term_tilt", "term_time_out",
                       "term_nonfinite", "leg_action_change")
    """Means over the episodes that ended in an iteration: left empty in an iteration where none did (the env's
    summary reads 0 then, which is no episode's value)."""

    def __init__(self, path: Path, num_envs: int, steps_per_env: int, max_iterations: int,
                 first_iteration: int = 0, resumed: bool = False) -> None:
        """Open (append to) the CSV file; rows of iterations from ``first_iteration`` on, which a run resumed from
        an earlier checkpoint trains again, are dropped first. ``resumed``: the first console line says that the
        envs restarted (their episodes start over at a resume)."""
        self.path = path
        self.num_envs = num_envs
        self.resumed = resumed
        self.batch = num_envs * steps_per_env
        self.max_iterations = max_iterations
        new = not path.exists()
        columns = self.COLUMNS
        if not new:  # a resumed run keeps the columns of its file (an older run's file may lack newer ones)
            with open(path, newline="") as f:
                rows = list(csv.reader(f))
            header = rows[0] if rows else None
            columns = tuple(header) if header else columns
            new = not header
            if header and "iteration" in header:
                at = header.index("iteration")
                kept = [r for r in rows[1:] if r and r[at] and float(r[at]) < first_iteration]
                if len(kept) < len(rows) - 1:
                    with open(path, "w", newline="") as f:
                        csv.writer(f).writerows([header, *kept])
        self._file = open(path, "a", newline="")  # noqa: SIM115 - closed in close()
        self._writer = csv.DictWriter(self._file, fieldnames=columns, extrasaction="ignore")
        if new:
            self._writer.writeheader()
        self._t = time.perf_counter()
        self._t_first = self._t
        self._it0: int | None = None
        self.last_row: dict[str, float] = {}
        """The newest row written (for the end-of-run summary)."""

    def __call__(self, runner: Any, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Write the row of iteration ``it``."""
        now = time.perf_counter()
        dt, self._t = now - self._t, now
        if self._it0 is None:
            self._it0 = it
        row: dict[str, float] = {"iteration": it, "env_steps": (it + 1) * self.batch,
                                 "samples_per_s": self.batch / max(dt, 1e-9)}
        extras = getattr(runner.logger, "ep_extras", [])
        for key, col in (("Metrics/episode_vel_error", "episode_vel_error"),
                         ("Metrics/episode_ee_error", "episode_ee_error"), ("Metrics/ee_error_cm", "ee_error_cm"),
                         ("Metrics/episode_steps", "episode_steps"),
                         ("Metrics/leg_action_change", "leg_action_change"),
                         ("Curriculum/mean_level", "terrain_level"),
                         ("Episode_Reward/manip/total", "reward_manip"), ("Episode_Reward/loco/total", "reward_loco")):
            values = [float(e[key].float().mean()) for e in extras if key in e]
            if values:
                row[col] = sum(values) / len(values)
        for cause in ("height", "tilt", "time_out", "nonfinite"):
            values = [float(e[f"Termination/{cause}"].float().mean()) for e in extras if f"Termination/{cause}" in e]
            if values:
                row[f"term_{cause}"] = sum(values) / len(values)
        if row.get("episode_steps"):
            row["vel_error_per_step"] = row.get("episode_vel_error", float("nan")) / row["episode_steps"]
        ended = [float(e["Metrics/num_episodes"]) for e in extras if "Metrics/num_episodes" in e]
        if ended:
            row["episodes_ended"] = sum(ended)
            if not row["episodes_ended"]:
                for col in self.EPISODE_COLUMNS:
                    row.pop(col, None)
        env = getattr(runner, "env", None)
        if env is not None and hasattr(env, "penalty_factor"):
            row["penalty_scale"] = env.penalty_factor
        for src in (loss_dict, stats_dict):
            for k, v in src.items():
                name = _metric_name(k)
                if name in self.COLUMNS:
                    row[name] = float(v)
        self._writer.writerow(row)
        self._file.flush()
        done = it - self._it0 + 1
        if done == 1:  # the first iteration also pays for first-use kernel compiles: time from its end on
            self._t_first = now
            eta_text = "ETA from the next iteration"
        else:
            eta = (now - self._t_first) / (done - 1) * (self.max_iterations - 1 - it)
            eta_text = f"ETA {eta:,.0f} s"
        self.last_row = row
        restarted = " | the envs restarted at the resume" if self.resumed and done == 1 else ""
        print(f"[it {it + 1} of {self.max_iterations}] {row['samples_per_s']:,.0f} samples/s | "
              f"{episode_text(row, self.num_envs)}{restarted} | {eta_text}", flush=True)

    def close(self) -> None:
        """Close the CSV file."""
        self._file.close()


def episode_text(row: dict[str, float], num_envs: int) -> str:
    """The episode part of a progress line: length, errors and how episodes ended, or that none ended."""
    if row.get("episodes_ended") == 0 or "episode_steps" not in row:
        return f"no episode ended (all {count(num_envs, 'env')} still running)"
    nan = float("nan")
    vel, ee = row.get("vel_error_per_step", nan), row.get("ee_error_cm", nan)
    ends = " ".join(f"{c} {100.0 * row.get(f'term_{c}', nan):.0f}%" for c in ("height", "tilt", "time_out"))
    n = row.get("episodes_ended")
    ended = f"{count(int(n), 'episode')} ended, " if n is not None else ""
    return (f"{ended}{row['episode_steps']:.1f} steps | vel error/step {vel:.3f} | EE error {ee:.1f} cm | "
            f"ends: {ends}")


def _metric_name(key: str) -> str:
    key = key.split("/")[-1]
    aliases = {"surrogate": "surrogate_loss", "value": "value_loss", "value_function": "value_loss",
               "adaptation": "adaptation_loss", "regularizer": "roa_regularizer", "roa_regulariser": "roa_regularizer",
               "mirror": "mirror_loss", "mean_std_leg": "std_leg", "mean_std_arm": "std_arm",
               "is_adaptation_iteration": "adaptation_phase"}
    return aliases.get(key, key)


def distributed_rank() -> tuple[int, int, int]:
    """``(world_size, rank, local_rank)`` from the variables ``torchrun`` sets; ``(1, 0, 0)`` without it."""
    return int(os.getenv("WORLD_SIZE", "1")), int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0"))


def for_rank(args: TrainArgs) -> TrainArgs:
    """This process's share of a ``torchrun`` job: its own GPU (``cuda:<LOCAL_RANK>``) and seeds offset by rank."""
    world, rank, local_rank = distributed_rank()
    if world == 1:
        return args
    device = f"cuda:{local_rank}" if args.device.startswith("cuda") else args.device
    sim = dataclasses.replace(args.env.sim, device=device, seed=args.env.sim.seed + rank)
    agent = dataclasses.replace(args.agent, seed=args.agent.seed + rank)
    return dataclasses.replace(args, device=device, env=dataclasses.replace(args.env, sim=sim), agent=agent)


def torch_threads(args: TrainArgs) -> int:
    """The training process's torch intra-op threads (:attr:`TrainArgs.torch_threads`; 0 resolves here)."""
    import torch

    if args.torch_threads < 0:
        raise ConfigError(f"--torch-threads: {args.torch_threads} is not >= 0 (0: chosen for the cores)")
    if args.torch_threads:
        return args.torch_threads
    sim = args.env.sim
    if sim.backend == "mujoco":
        cores = len(os.sched_getaffinity(0))
        workers = min(sim.num_workers or cores, sim.num_envs)
        return max(1, cores - (workers if workers > 1 else 0))
    return torch.get_num_threads()


INTERRUPT_SIGNALS = {signal.SIGINT: "Ctrl-C (SIGINT)", signal.SIGTERM: "SIGTERM"}
"""Signals that stop a run after saving a checkpoint; the command then exits with 128 + the signal number."""


class Interrupted(KeyboardInterrupt):
    """Raised inside the training loop by one of :data:`INTERRUPT_SIGNALS`."""

    def __init__(self, signum: int) -> None:
        """The signal that stopped the run."""
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[None]:
    """While active, SIGINT and SIGTERM (a scheduler's or a container's stop) interrupt the main thread.

    SIGINT gets its own handler too: a process started in the background by a script (``cmd &`` without job
    control, ``nohup``) inherits SIGINT ignored, and Python then installs no Ctrl-C handler, so ``kill -INT`` or
    ``timeout -s INT`` would not stop (or save) the run.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    previous = {signum: signal.signal(signum, stop) for signum in INTERRUPT_SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def train(args: TrainArgs, run_dir: Path, resume_from: Path | None = None, exit_on_interrupt: bool = False) -> Path:
    """Build the env and runner, train, save; returns the run directory.

    Under ``torchrun`` every rank runs its own envs on its own device; only rank 0 writes logs, metrics and
    checkpoints (rsl-rl's runner synchronizes the parameters and reduces the gradients).

    Ctrl-C or SIGTERM saves a checkpoint of the current iteration and prints how to resume; with
    ``exit_on_interrupt`` (the command line) the process then exits with 128 + the signal number (130, 143), so a
    script can tell an interrupted run from a finished one.
    """
    import torch

    from legged_manip.envs.observations import HEIGHT_SCAN_DIM
    from rsl_rl_ext.runner import ROAOnPolicyRunner

    args = for_rank(args)
    is_main = distributed_rank()[1] == 0
    torch.set_num_threads(torch_threads(args))
    torch.manual_seed(args.agent.seed)
    env = make_env(args.env, task=args.task)
    env.episode_log_interval = args.agent.num_steps_per_env  # one exact episode-statistics entry per iteration
    printout = io.StringIO()
    with contextlib.nullcontext() if args.rsl_rl_console else contextlib.redirect_stdout(printout):
        runner = ROAOnPolicyRunner(env, args.agent.to_rsl_rl_dict(), log_dir=str(run_dir) if is_main else None,
                                   device=args.device)
    runner.logger.git_status_repos = []  # git/commit.txt and git/diff.patch record the code; no second copy
    if not args.rsl_rl_console:
        if is_main:
            (run_dir / "model.txt").write_text(printout.getvalue())
        runner.logger.log = _without_console(runner.logger.log)
    start = 0
    if resume_from is None and args.init_from:
        source = init_checkpoint(args.init_from)
        added = init_networks(runner, source, args.device, critic=args.init_from_critic,
                              appended_critic_inputs=HEIGHT_SCAN_DIM if args.env.critic_height_scan else 0,
                              std=args.init_from_std, optional_actor_inputs=actor_group_columns(env))
        print(f"{'actor and critic' if args.init_from_critic else 'actor (a fresh critic)'} from {source}"
              f"{'' if args.init_from_std else ', the action std from agent.actor.init_std'}; the "
              f"optimizer, the counters and the schedules start at 0", flush=True)
        if added:
            print(f"the critic reads {added} height-scan inputs more than the checkpoint's: they start with zero "
                  f"weights", flush=True)
        if env.actor_extra_blocks:
            names = " and ".join(repr(name) for name, _ in env.actor_extra_blocks)
            print(f"the actor reads {names} after s_t: where the checkpoint's actor has no such inputs, they start "
                  f"with zero weights", flush=True)
        note = beta_restart_note(source, float(runner.alg.current_beta))
        if note:
            print(note, flush=True)
        if args.init_from_env_state and args.env.curriculum.enabled:
            if init_env_state(env, source):
                levels = env.terrain_levels.float()
                print(f"terrain levels from {source.name}: mean row {float(levels.mean()):.2f}, highest "
                      f"{int(levels.max())} (--no-init-from-env-state starts at the initial levels)", flush=True)
            else:
                print(f"terrain levels: {source.name} holds none of a curriculum of this run's envs and rows; the "
                      f"envs start at the initial levels", flush=True)
    if resume_from is not None:
        runner.load(str(resume_from), map_location=args.device)  # a GPU run may resume on another device
        start = runner.current_learning_iteration + 1 if runner.current_learning_iteration is not None else 0
        # The env's step count drives the penalty ramp and the pushes: continue it where the run stopped
        env.common_step_counter = start * args.agent.num_steps_per_env
    metrics = MetricsWriter(run_dir / METRICS_FILE, env.num_envs * distributed_rank()[0], args.agent.num_steps_per_env,
                            args.agent.max_iterations, first_iteration=start,
                            resumed=resume_from is not None) if is_main else None
    if metrics is not None:
        runner.iteration_callbacks.append(metrics)
        if args.agent.save_minutes > 0:
            runner.iteration_callbacks.append(
                TimedCheckpoints(run_dir, args.agent.save_minutes, args.agent.save_interval))
    remaining = args.agent.max_iterations - start
    if is_main and remaining > 0 and args.env.sim.backend == "newton":
        print("the first iteration includes Warp's kernel compiles on a cold kernel cache (minutes on a CPU)",
              flush=True)
    if resume_from is not None:
        print(f"iterations {start + 1} to {args.agent.max_iterations} of {args.agent.max_iterations}: "
              f"{count(max(remaining, 0), 'more iteration')}; the envs restart, at random steps of their episodes "
              f"as at a run's start, so that their time-outs stay spread" if remaining > 0
              else f"already at {start} iterations (--agent.max-iterations {args.agent.max_iterations}): nothing to "
                   f"train; pass --agent.max-iterations > {start} (a total) to continue")
    stopped_by: int | None = None
    try:
        with _stop_on_signals():
            if remaining > 0:
                runner.learn(num_learning_iterations=remaining, init_at_random_ep_len=True)
    except KeyboardInterrupt as err:
        stopped_by = err.signum if isinstance(err, Interrupted) else signal.SIGINT  # raised by other code
        if is_main:
            it = runner.current_learning_iteration or 0
            path = checkpoint_file(run_dir, it)
            runner.save(str(path))
            print(f"\ninterrupted by {INTERRUPT_SIGNALS.get(stopped_by, stopped_by)}: saved {path}; continue with "
                  f"`python -m legged_manip.train --resume {run_dir}`", flush=True)
    except WorkerFailure as err:
        saved = "no iteration had finished, nothing saved"
        if is_main and runner.current_learning_iteration is not None:
            path = checkpoint_file(run_dir, runner.current_learning_iteration)
            runner.save(str(path))
            saved = f"saved {path} (the last finished iteration); continue with `python -m legged_manip.train " \
                    f"--resume {run_dir}`"
        raise WorkerFailure(f"{err}\n{saved}") from None
    finally:
        if metrics is not None:
            metrics.close()
        env.close()
    if args.plot and is_main:
        from legged_manip.plots import plot_run

        plot_run(run_dir)
    if is_main and metrics is not None:
        print(run_summary(run_dir, metrics.last_row))
    if exit_on_interrupt and stopped_by is not None:
        raise SystemExit(128 + int(stopped_by))
    return run_dir


class TimedCheckpoints:
    """An iteration callback: a checkpoint whenever ``minutes`` have passed since the last one, the previous timed
    checkpoint removed unless it falls on the ``save_interval`` grid (which rsl-rl's own saves keep)."""

    def __init__(self, run_dir: Path, minutes: float, save_interval: int) -> None:
        """Count from now."""
        self.run_dir, self.seconds, self.save_interval = run_dir, 60.0 * minutes, save_interval
        self._last = time.monotonic()
        self._previous: Path | None = None

    def __call__(self, runner: Any, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Save ``model_<it>.pt`` when due (rsl-rl saves the grid's iterations itself, after this callback)."""
        if it % self.save_interval == 0:
            self._last = time.monotonic()
            return
        if time.monotonic() - self._last < self.seconds:
            return
        path = checkpoint_file(self.run_dir, it)
        runner.save(str(path))
        if self._previous is not None and self._previous != path:
            self._previous.unlink(missing_ok=True)
        self._previous, self._last = path, time.monotonic()


def _without_console(log: Any) -> Any:
    """rsl-rl's ``Logger.log`` with its console block swallowed (tensorboard still gets every scalar)."""

    def quiet(*a: Any, **kw: Any) -> Any:
        with contextlib.redirect_stdout(io.StringIO()):
            return log(*a, **kw)

    return quiet


def run_summary(run_dir: Path, row: dict[str, float]) -> str:
    """Where a finished (or interrupted) run's files are, its last numbers, and how to play and resume it."""
    nan = float("nan")
    lines = [f"run directory: {run_dir}"]
    if row:
        it = int(row["iteration"])
        if "episode_steps" in row:
            episodes = (f"episode {row['episode_steps']:.1f} steps, velocity error "
                        f"{row.get('vel_error_per_step', nan):.3f} per step, "
                        f"EE error {row.get('ee_error_cm', nan):.1f} cm")
        else:
            episodes = "no episode ended in it"
        lines.append(f"after {count(it + 1, 'iteration')}: {episodes}")
    ckpts = checkpoints(run_dir)
    if ckpts:
        lines.append(f"newest checkpoint: {ckpts[-1].name}; metrics.csv, curves.png and params/ beside it")
    lines.append(f"play:   python -m legged_manip.play {run_dir} --episodes 2")
    lines.append(f"resume: python -m legged_manip.train --resume {run_dir} --agent.max-iterations <more>")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> Path:
    """Command-line entry point."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        parsed = parse_args(argv)
        if isinstance(parsed, tuple):
            run_dir = parsed[1]
            args = parsed[2] if len(parsed) == 3 else load_run_args(run_dir)
            check_device(args.device)
            ckpt = readable_checkpoint(latest_checkpoint(run_dir))
            changes = record_resume(run_dir, args, ckpt) if len(parsed) == 3 else {}
            if distributed_rank()[1] == 0:
                record_session(run_dir, argv, args.device)
            print(f"resuming {run_dir} from {ckpt.name}"
                  + "".join(f"; {_flag(p)}: {a} -> {b}" for p, (a, b) in changes.items()))
            return train(args, run_dir, resume_from=ckpt, exit_on_interrupt=True)
    except WorkerFailure as err:  # a failure at run time, after its checkpoint: exit status 1
        raise RunFailed(f"error: {err}") from None
    except (ConfigError, FileNotFoundError) as err:
        raise SystemExit(f"error: {err}") from None
    if distributed_rank()[0] > 1 and not parsed.run_dir:
        raise SystemExit("error: under torchrun, pass --run-dir so that every rank agrees on the run directory")
    is_main = distributed_rank()[1] == 0
    run_dir = new_run_dir(parsed.logs_dir, parsed.task, parsed.run_name, parsed.run_dir) if is_main \
        else Path(parsed.run_dir)
    if is_main:
        write_configs(run_dir, parsed)
        write_git_state(run_dir)
        record_session(run_dir, argv, parsed.device)
        print(f"run directory: {run_dir}")
    try:
        return train(parsed, run_dir, exit_on_interrupt=True)
    except ConfigError as err:  # --init-from with networks of other shapes: known once they are built
        raise SystemExit(f"error: {err}") from None
    except WorkerFailure as err:  # a failure at run time, after its checkpoint: exit status 1
        raise RunFailed(f"error: {err}") from None


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    run_main(main)
