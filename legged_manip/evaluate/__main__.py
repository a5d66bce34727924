"""Evaluations of a trained policy.

    python -m legged_manip.evaluate pickup <run-dir> [--baseline ik|none] [--points FILE] [--trials K] [--seed S]
    python -m legged_manip.evaluate pickup --baseline ik            # the legs + IK baseline alone
    python -m legged_manip.evaluate commands <run-dir> [--worlds K] [--seconds S] [--command VX YAW ...]
    python -m legged_manip.evaluate latents <run-dir> [<run-dir> ...] [--worlds K] [--seconds S]

``pickup`` runs the pick-up experiment of the supplementary's Table 3 in simulation (see
``legged_manip.evaluate.pickup``): the policy of the run directory (its newest checkpoint, or ``--checkpoint``) and,
unless ``--baseline none``, the legs + IK baseline, on the same goal points, start states and randomization. It
writes ``trials.jsonl`` (one JSON line per trial), ``table.md`` (the table) and ``config.json`` into ``--out``
(default: ``<outputs>/pickup``, or ``<logs-dir>/pickup/<time>`` without a run) and prints the table.

``commands`` holds fixed velocity commands on groups of worlds and tables what the base does
(``legged_manip.evaluate.commands``): measured v_x and yaw rate, the tracking error per step and that of a robot
standing still. It writes ``commands.md`` and ``commands.json`` into ``--out`` (default ``<outputs>/commands``);
``--video DIR`` also renders one clip per command (its first world) into ``DIR``. All commands run at once: Ctrl-C
while measuring writes the table of the steps measured so far (its header says how many seconds).

``latents`` plays one episode per world of the task as trained, once with the latent of the adaptation module phi
and once with that of the privileged encoder mu, for each run given (``legged_manip.evaluate.latents``), and tables
both and their gap: what deployment loses against the expert's latent. It writes ``latents.md`` and
``latents.json`` into ``--out`` (default ``<outputs>/latents`` of the first run).

``pickup`` and ``commands`` use the deployable latent (phi) unless ``--latent mu`` is given.

``<outputs>`` is the run directory for a run of one's own (under ``logs/`` or outside the repository) and
``<logs-dir>/evaluations/<its path in the repository>`` for a folder of the repository, which is never written:
``resources/policies/widow_go1`` -> ``logs/evaluations/resources/policies/widow_go1``
(``legged_manip.runs.outputs_dir``). The output folder is printed at the end. rsl-rl's printout of the networks
is shown with ``--verbose`` only.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any, NoReturn

from confcheck import ConfigError
from legged_manip import LOGS_DIR
from legged_manip.cli import INTERRUPTED, run_main
from legged_manip.evaluate.baseline import IKBaselineCfg
from legged_manip.evaluate.checks import deferred_checks
from legged_manip.evaluate.commands import DEFAULT_COMMANDS, CommandsEvalCfg, run_commands
from legged_manip.evaluate.drive import DYNAMICS_FACTORS, TERRAINS
from legged_manip.evaluate.kinematics import IKCfg
from legged_manip.evaluate.latents import LatentsEvalCfg, evaluate_run, latents_table
from legged_manip.evaluate.pickup import DEFAULT_POINTS, PickupCfg, evaluate_system, write_results
from legged_manip.evaluate.points import read_points
from legged_manip.evaluate.report import pickup_table
from legged_manip.evaluate.trials import GripperCfg
from legged_manip.policies import LATENTS
from legged_manip.progress import count
from legged_manip.sim.config import BACKENDS, CONTACT_PIPELINES, ContactCfg


def _add_output_flags(p: argparse.ArgumentParser, evaluation: str) -> None:
    """The flags both evaluations share: where the results go, and the model printout."""
    p.add_argument("--out", default="", metavar="DIR",
                   help=f"output folder (default: <run-dir>/{evaluation} for a run under logs/ or outside the "
                        f"repository, <logs-dir>/evaluations/<run-dir>/{evaluation} for a folder of the repository "
                        f"such as resources/policies/widow_go1)")
    p.add_argument("--logs-dir", default=str(LOGS_DIR), metavar="DIR",
                   help="root of the default output folders of runs inside the repository: <logs-dir>/evaluations/ "
                        "(default: the repository's logs/)")
    p.add_argument("--verbose", action="store_true", help="print rsl-rl's printout of the networks")


def _add_latent_flag(p: argparse.ArgumentParser) -> None:
    """``--latent phi|mu``: where a checkpoint's actor takes z_t from (``legged_manip.policies.LATENTS``)."""
    p.add_argument("--latent", choices=LATENTS, default=None,
                   help="z_t from the adaptation module phi (deployment; the default) or the privileged encoder mu "
                        "(the expert's latent, simulation only; the default of an expert-mode run)")


def _randomization_words(cfg: PickupCfg) -> str:
    """How a pick-up table's worlds were randomized, for its header: ``dynamics randomized``, ``... randomized,
    motor_strength nominal`` or ``randomization off``."""
    if not cfg.randomize_dynamics:
        return "randomization off"
    return "dynamics randomized" + (f", {' and '.join(cfg.nominal)} nominal" if cfg.nominal else "")


def _check_run_dir(run_dir: str) -> None:
    """A ConfigError naming ``run_dir`` when it is given and is not an existing folder."""
    if run_dir and not Path(run_dir).exists():
        raise ConfigError(f"run_dir: run directory {run_dir} does not exist")
    if run_dir and not Path(run_dir).is_dir():
        raise ConfigError(f"run_dir: {run_dir} is not a directory")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m legged_manip.evaluate", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("pickup", help="the pick-up table (supplementary Table 3) for the policy and the baseline")
    d, g, ik = PickupCfg(), GripperCfg(), IKCfg()
    p.add_argument("run_dir", nargs="?", default="", help="run directory or shipped policy folder")
    p.add_argument("--checkpoint", type=int, default=None, metavar="N", help="load model_<N>.pt (default: newest)")
    p.add_argument("--baseline", choices=("ik", "none"), default="ik", help="also run the legs + IK baseline")
    p.add_argument("--task", default="widow_go1", help="task of the env when no run directory is given")
    p.add_argument("--points", default="", metavar="FILE", help="CSV of goal points (default: Table 3's 8)")
    p.add_argument("--trials", type=int, default=d.trials, help="trials per point")
    p.add_argument("--seed", type=int, default=d.seed, help="seed of start states and randomization")
    p.add_argument("--device", default=d.device, help="cpu or cuda:<k>")
    _add_output_flags(p, "pickup")
    _add_latent_flag(p)
    p.add_argument("--terrain", choices=TERRAINS, default=d.terrain, help="ground of the trials")
    p.add_argument("--no-randomization", action="store_true", help="switch off the dynamics randomization")
    p.add_argument("--nominal", action="append", default=[], choices=DYNAMICS_FACTORS, metavar="FACTOR",
                   help=f"hold one factor of the dynamics randomization at its nominal value, the others randomized; "
                        f"repeat for more ({', '.join(DYNAMICS_FACTORS)})")
    p.add_argument("--time-limit", type=float, default=g.time_limit_s, metavar="SECONDS", help="trial time limit")
    p.add_argument("--tolerance", type=float, default=g.tolerance, metavar="METRES", help="EE-on-goal distance")
    p.add_argument("--dwell", type=float, default=g.dwell_s, metavar="SECONDS", help="time on goal before closing")
    p.add_argument("--ik-tolerance", type=float, default=ik.tolerance, metavar="METRES",
                   help="IK convergence tolerance (the IK-failure rule)")
    c = sub.add_parser("commands", help="command following: measured base velocity under fixed velocity commands")
    e = CommandsEvalCfg()
    c.add_argument("run_dir", help="run directory or shipped policy folder")
    c.add_argument("--checkpoint", type=int, default=None, metavar="N", help="load model_<N>.pt (default: newest)")
    c.add_argument("--worlds", type=int, default=e.worlds_per_command, metavar="K", help="worlds per command")
    c.add_argument("--seconds", type=float, default=e.measure_s, metavar="S", help="measured time per command")
    c.add_argument("--command", type=float, nargs=2, action="append", metavar=("VX", "YAW"), default=None,
                   dest="command_list",
                   help="a (v_x [m/s], yaw rate [rad/s]) command; repeat for several (default: "
                        + ", ".join(f"({vx:g}, {yaw:+g})" for vx, yaw in DEFAULT_COMMANDS) + ")")
    c.add_argument("--seed", type=int, default=e.seed, help="seed of start states and randomization")
    c.add_argument("--device", default=e.device, help="cpu or cuda:<k>")
    c.add_argument("--terrain", choices=TERRAINS, default=e.terrain, help="ground")
    c.add_argument("--roughness", type=float, default=e.roughness, metavar="SHARE",
                   help="with --terrain rough: the share of the task's noise amplitude, in (0, 1] (default 1: the "
                        "task's ground; 0.5: every height halved)")
    c.add_argument("--terrain-seed", type=int, default=None, metavar="SEED",
                   help="with --terrain rough or reference: the seed of the ground's noise (default: the run's, the "
                        "field it trained on; another: a field it has never seen)")
    c.add_argument("--randomization", action="store_true", help="keep the task's dynamics randomization")
    c.add_argument("--backend", choices=BACKENDS, default=None,
                   help="simulation backend (mujoco: MuJoCo C on CPU threads, --device cpu; default: the run's)")
    c.add_argument("--contact-pipeline", choices=CONTACT_PIPELINES, default=None,
                   help="with the newton backend: who finds the contacts, mujoco (MuJoCo-Warp's detection) or newton "
                        "(Newton's collision pipeline, closer to MuJoCo C on rough ground; default: the run's)")
    c.add_argument("--ee-goal", type=float, nargs=3, default=e.home_sphere, metavar=("L", "P", "Y"),
                   help="EE goal every world holds, spherical (l [m], pitch, yaw [rad]) in the goal frame "
                        f"(default: {' '.join(f'{v:g}' for v in e.home_sphere)}, about the arm's default pose)")
    c.add_argument("--video", default="", metavar="DIR",
                   help="also render the first world of each command to DIR/command_<k>_vx<VX>_yaw<YAW>.mp4 (.gif "
                        "without ffmpeg)")
    _add_output_flags(c, "commands")
    _add_latent_flag(c)
    lt = sub.add_parser("latents", help="deployment with phi against the privileged encoder mu (the ROA gap)")
    le = LatentsEvalCfg()
    lt.add_argument("run_dirs", nargs="+", metavar="run_dir", help="run directories (e.g. an ROA, RMA and expert run)")
    lt.add_argument("--checkpoint", type=int, default=None, metavar="N", help="load model_<N>.pt (default: newest)")
    lt.add_argument("--worlds", type=int, default=le.worlds, metavar="K", help="worlds, one episode each per latent")
    lt.add_argument("--seconds", type=float, default=le.seconds, metavar="S",
                    help="episode length [s] (default: the run's)")
    lt.add_argument("--seed", type=int, default=le.seed, help="seed of start states, commands and randomization")
    lt.add_argument("--device", default=le.device, help="cpu or cuda:<k>")
    _add_output_flags(lt, "latents")
    return parser


def parse_args(argv: list[str]) -> tuple[argparse.Namespace, PickupCfg | CommandsEvalCfg | LatentsEvalCfg]:
    """Parse and check the command line; returns the namespace and the evaluation config."""
    from legged_manip.cli import check_device

    ns = _parser().parse_args(argv)
    if ns.command == "latents":
        for run_dir in ns.run_dirs:
            _check_run_dir(run_dir)
        check_device(ns.device)
        ns.run_dir = ns.run_dirs[0]  # the default output folder's run
        return ns, LatentsEvalCfg(worlds=ns.worlds, seconds=ns.seconds, seed=ns.seed, device=ns.device)
    if ns.command == "commands":
        _check_run_dir(ns.run_dir)
        check_device(ns.device)
        extra = {"commands": tuple(tuple(c) for c in ns.command_list)} if ns.command_list else {}
        return ns, CommandsEvalCfg(worlds_per_command=ns.worlds, measure_s=ns.seconds, seed=ns.seed,
                                   device=ns.device, terrain=ns.terrain, randomize_dynamics=ns.randomization,
                                   backend=ns.backend or "", home_sphere=tuple(ns.ee_goal), roughness=ns.roughness,
                                   terrain_seed=ns.terrain_seed, contact_pipeline=ns.contact_pipeline or "", **extra)
    if not ns.run_dir and ns.baseline == "none":
        raise ConfigError("nothing to evaluate: give a run directory, or --baseline ik")
    _check_run_dir(ns.run_dir)
    check_device(ns.device)
    with deferred_checks():  # one check of the whole tree by PickupCfg, naming the flags (pickup.PICKUP_FLAGS)
        cfg = PickupCfg(
            trials=ns.trials, seed=ns.seed, device=ns.device, terrain=ns.terrain,
            randomize_dynamics=not ns.no_randomization, nominal=tuple(ns.nominal),
            gripper=GripperCfg(tolerance=ns.tolerance, dwell_s=ns.dwell, time_limit_s=ns.time_limit),
            baseline=IKBaselineCfg(ik=IKCfg(tolerance=ns.ik_tolerance)),
        )
    return ns, cfg


def _policy_loader(ns: argparse.Namespace, device: str, train_args: Any, described: list[str],
                   run_dir: str | None = None) -> Any:
    """``load(env, latent=None) -> policy`` for the run ``run_dir`` (default ``ns.run_dir``; checkpoint
    ``ns.checkpoint``, latent ``ns.latent`` unless ``latent`` is given); appends each policy's description to
    ``described``."""
    from legged_manip.policies import load_policy

    run = ns.run_dir if run_dir is None else run_dir

    def load(env: Any, latent: str | None = None) -> Any:
        policy, description = load_policy(env, run_dir=run, checkpoint=ns.checkpoint, device=device,
                                          train_args=train_args, verbose=ns.verbose,
                                          latent=latent or getattr(ns, "latent", None))
        described.append(description)
        return policy

    return load


def commands_folder_name(cfg: CommandsEvalCfg, run_backend: str, latent: str | None = None,
                         run_latent: str = "phi", run_pipeline: str = ContactCfg().pipeline) -> str:
    """``commands``, with a suffix for every setting off its default (another backend than the run's, another
    contact pipeline than the run's ``run_pipeline``, the latent when ``latent`` is not the run's default
    ``run_latent``, the ground, the EE goal, the seed), so that tables made with other settings never overwrite each
    other."""
    default = CommandsEvalCfg()
    parts = ["commands"]
    if cfg.backend and cfg.backend != run_backend:
        parts.append(cfg.backend)
    if cfg.contact_pipeline and cfg.contact_pipeline != run_pipeline:
        parts.append(f"{cfg.contact_pipeline}contacts")
    if latent is not None and latent != run_latent:
        parts.append(latent)
    if cfg.terrain != default.terrain:
        parts.append(cfg.terrain)
    if cfg.roughness != default.roughness:
        parts.append(f"x{cfg.roughness:g}")
    if cfg.terrain_seed is not None:
        parts.append(f"ground{cfg.terrain_seed}")
    if tuple(cfg.home_sphere) != tuple(default.home_sphere):
        parts.append("ee" + "_".join(f"{v:+.2f}" for v in cfg.home_sphere))
    if cfg.seed != default.seed:
        parts.append(f"seed{cfg.seed}")
    return "_".join(parts)


def output_folder(ns: argparse.Namespace, evaluation: str) -> Path:
    """Where an evaluation's files go: ``--out``, else ``<outputs>/<evaluation>`` of the run directory
    (:func:`legged_manip.runs.outputs_dir`), else ``<logs-dir>/<evaluation>/<time>`` without a run."""
    from legged_manip.runs import outputs_dir

    if ns.out:
        return Path(ns.out)
    if ns.run_dir:
        return outputs_dir(Path(ns.run_dir), ns.logs_dir) / evaluation
    return Path(ns.logs_dir) / evaluation / time.strftime("%Y-%m-%d_%H-%M-%S")


SYSTEM_NAMES = {"policy": "policy", "ik": "legs + IK baseline"}
"""How the console names each system of the pick-up evaluation."""


def interrupted(what: str) -> NoReturn:
    """Ctrl-C in an evaluation: one line on stderr saying what was written, and exit status 130 (no traceback)."""
    print(f"interrupted (Ctrl-C) {what}", file=sys.stderr, flush=True)
    raise SystemExit(INTERRUPTED)


def pickup(ns: argparse.Namespace, cfg: PickupCfg) -> dict[str, Any]:
    """Run the pick-up evaluation; returns ``{"records": [...], "table": str, "out": folder}``."""
    from legged_manip.runs import load_run_args
    from legged_manip.tasks.registry import get_task

    points = read_points(ns.points) if ns.points else DEFAULT_POINTS
    train_args = None
    if ns.run_dir:
        train_args = load_run_args(Path(ns.run_dir))
        env_cfg = train_args.env
        source = f"{ns.run_dir}" + (f" checkpoint {ns.checkpoint}" if ns.checkpoint is not None else "")
    else:
        try:
            env_cfg = get_task(ns.task).env_cfg_factory(num_envs=1, device=cfg.device)
        except KeyError as err:
            raise ConfigError(f"--task: {err.args[0]}") from None
        source = f"task {ns.task}"
    out = output_folder(ns, "pickup")
    systems = (["policy"] if ns.run_dir else []) + (["ik"] if ns.baseline == "ik" else [])
    policy_description: list[str] = []
    make_policy = _policy_loader(ns, cfg.device, train_args, policy_description)
    records: list[dict[str, Any]] = []
    finished: list[str] = []
    stopped_in = ""
    for system in systems:
        try:
            records += evaluate_system(system, env_cfg, points, cfg, load_policy=make_policy)
        except KeyboardInterrupt:
            stopped_in = system
            break
        finished.append(system)
    simulator = "Newton" if env_cfg.sim.backend == "newton" else "MuJoCo C worlds"
    header = (f"Pick-up evaluation (simulation, {simulator}): {source}; {len(points)} points x {cfg.trials} trials, "
              f"seed {cfg.seed}, {cfg.terrain} ground, {_randomization_words(cfg)}, tolerance "
              f"{cfg.gripper.tolerance} m, dwell {cfg.gripper.dwell_s} s, time limit {cfg.gripper.time_limit_s} s, "
              f"device {cfg.device}"
              + (f"; policy: {policy_description[0]}" if policy_description else ""))
    if stopped_in:
        if not records:
            interrupted(f"during the {SYSTEM_NAMES[stopped_in]}: no system had finished, nothing written")
        header += f"; interrupted (Ctrl-C) during the {SYSTEM_NAMES[stopped_in]}: its rows are missing"
    trials_path, table_path = write_results(records, out, cfg, header)
    table = pickup_table(records)
    print(f"\n{header}\n\n{table}\n\ntrials: {trials_path}\ntable: {table_path}\noutput folder: {out}")
    if stopped_in:
        done = " and ".join(SYSTEM_NAMES[s] for s in finished)
        interrupted(f"during the {SYSTEM_NAMES[stopped_in]}: wrote the finished {done}'s trials and table to {out}")
    return {"records": records, "table": table, "out": str(out), "config": dataclasses.asdict(cfg)}


def commands(ns: argparse.Namespace, cfg: CommandsEvalCfg) -> dict[str, Any]:
    """Run the command-following evaluation; returns ``{"results": [...], "table": str, "out": folder}``."""
    from legged_manip.evaluate.commands import CommandsInterrupted, commands_table, write_results
    from legged_manip.runs import load_run_args

    train_args = load_run_args(Path(ns.run_dir))
    described: list[str] = []
    stopped: CommandsInterrupted | None = None
    try:
        results = run_commands(train_args.env, cfg, _policy_loader(ns, cfg.device, train_args, described),
                               video_dir=Path(ns.video) if ns.video else None)
    except CommandsInterrupted as err:  # every command runs at once: the window measured so far, if any
        if not err.results:
            interrupted("before the measurement began (the worlds were settling): nothing written")
        results, stopped = err.results, err
    except KeyboardInterrupt:  # while building the env or loading the policy
        interrupted("before the measurement began: nothing written")
    backend = cfg.backend or train_args.env.sim.backend
    run_latent = "mu" if train_args.agent.algorithm.mode == "expert" else "phi"
    run_pipeline = train_args.env.sim.contact.pipeline
    out = output_folder(ns, commands_folder_name(cfg, train_args.env.sim.backend, ns.latent, run_latent, run_pipeline))
    pipeline = cfg.contact_pipeline or run_pipeline
    simulator = f"Newton, {pipeline}'s contacts" if backend == "newton" else "MuJoCo C worlds"
    ground = (f"{cfg.terrain} ground" + (f" at {cfg.roughness:g} of its amplitude" if cfg.roughness != 1.0 else "")
              + (f", noise seed {cfg.terrain_seed}" if cfg.terrain_seed is not None else ""))
    measured = (f"{cfg.measure_s} s measured" if stopped is None else
                f"interrupted (Ctrl-C) after {stopped.measured_s:.2f} s of the {cfg.measure_s} s measured")
    header = (f"Command following (simulation, {simulator}): {ns.run_dir}; {count(cfg.worlds_per_command, 'world')} "
              f"per command, {cfg.settle_s} s settling, {measured}, {ground}, seed "
              f"{cfg.seed}, randomization {'on' if cfg.randomize_dynamics else 'off'}, device {cfg.device}, EE goal "
              f"(l, p, y) {tuple(cfg.home_sphere)}; policy: {described[0]}")
    path = write_results(results, out, cfg, header, None if stopped is None else stopped.measured_s)
    table = commands_table(results)
    videos = f"\nvideos: {ns.video}" if ns.video else ""
    print(f"\n{header}\n\n{table}\n\ntable: {path}\noutput folder: {out}{videos}")
    if stopped is not None:
        interrupted(f"after {stopped.measured_s:.2f} s of the {cfg.measure_s} s measurement: wrote the table of the "
                    f"steps measured so far to {out}")
    return {"results": results, "table": table, "out": str(out), "videos": ns.video or None}


def latents(ns: argparse.Namespace, cfg: LatentsEvalCfg) -> dict[str, Any]:
    """Run the phi-against-mu evaluation over ``ns.run_dirs``; returns ``{"results": [...], "table": str,
    "out": folder}``."""
    from legged_manip.evaluate.latents import write_results
    from legged_manip.runs import load_run_args

    described: list[str] = []
    results = []
    stopped_in = ""
    for run_dir in ns.run_dirs:
        train_args = load_run_args(Path(run_dir))
        load = _policy_loader(ns, cfg.device, train_args, described, run_dir=run_dir)
        try:
            evaluate_run(run_dir, train_args.env, train_args.agent.algorithm.mode, cfg, load,
                         on_result=results.append)  # each latent's row as it finishes: Ctrl-C keeps them
        except KeyboardInterrupt:
            stopped_in = run_dir
            break
    out = output_folder(ns, "latents")
    length = "the runs' episode length" if cfg.seconds is None else f"{cfg.seconds} s episodes"
    header = (f"phi against mu (simulation, each task as trained): {count(cfg.worlds, 'world')}, one episode each per "
              f"latent, {length}, seed {cfg.seed}, device {cfg.device}; policies: " + "; ".join(described))
    if stopped_in:
        if not results:
            interrupted(f"during {stopped_in}: no latent had finished, nothing written")
        header += f"; interrupted (Ctrl-C) during {stopped_in}: the rows after the last one are missing"
    path = write_results(results, out, cfg, header)
    table = latents_table(results)
    print(f"\n{header}\n\n{table}\n\ntable: {path}\noutput folder: {out}")
    if stopped_in:
        interrupted(f"during {stopped_in}: wrote the {count(len(results), 'finished row')} to {path}")
    return {"results": results, "table": table, "out": str(out)}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        ns, cfg = parse_args(argv)
        if isinstance(cfg, LatentsEvalCfg):
            return latents(ns, cfg)
        if isinstance(cfg, CommandsEvalCfg):
            return commands(ns, cfg)
        return pickup(ns, cfg)
    except (ConfigError, FileNotFoundError) as err:
        raise SystemExit(f"error: {err}") from None


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    run_main(main)
