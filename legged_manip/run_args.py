"""The arguments of a training run (:class:`TrainArgs`) and their YAML record in the run directory.

A run's ``params/`` folder is the one record of how it was made, read back by ``--resume``, play, evaluate and
export::

    params/env.yaml     the env config (``--env.*``), as the run used it
    params/agent.yaml   the agent config (``--agent.*``)
    params/train.yaml   the rest of the command line (task, preset, device, ...), the run directory
    params/rsl_rl.yaml  the dict handed to rsl-rl's runner (for reading; derived from agent.yaml)

:func:`args_to_record` writes the first three as plain data and :func:`args_from_record` rebuilds the typed configs
from them, so that ``args_from_record(args_to_record(args)) == args``. A field an older record lacks takes its
default; a field the configs do not have is an error that names it.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Literal

from confcheck import ConfigError
from legged_manip import LOGS_DIR
from legged_manip.envs.config import EnvCfg
from legged_manip.funcref import func_ref
from rsl_rl_ext.config import RunnerCfg

ENV_RECORD, AGENT_RECORD, TRAIN_RECORD, RSL_RL_RECORD = "env.yaml", "agent.yaml", "train.yaml", "rsl_rl.yaml"
"""The files of a run's ``params/`` folder."""
REQUESTED_GRAPH_KEY = "requested_use_cuda_graph"
"""``train.yaml`` key of what ``--env.sim.use-cuda-graph`` asked for (``env.yaml`` shows whether the run used it:
false off CUDA), so that a CPU run resumed on a GPU still captures the graph."""


@dataclass(kw_only=True)
class TrainArgs:
    """Everything a training run is made of."""

    task: str = "widow_go1"
    """Registered task (positional on the command line)."""
    preset: Literal["cpu", "paper", "cpu-mujoco"] = "cpu"
    """cpu: Newton on Warp's CPU device, 16 envs x 24 steps x 80 iterations (the pipeline, not learning).
    cpu-mujoco: MuJoCo C worlds, 256 envs x 40 steps x 3000 iterations, flat ground (learns without a GPU).
    paper: 5000 envs x 40 steps x 10000 iterations (a GPU). The sizes live in legged_manip/tasks/presets.py."""
    device: str = "cpu"
    """Simulation and learning device (``cpu`` or ``cuda:<k>``); overrides ``env.sim.device``."""
    run_name: str = ""
    """Suffix of the run directory name."""
    run_dir: str = ""
    """Explicit run directory, used instead of ``<logs-dir>/<task>/<timestamp>_<run-name>`` (must not hold a run)."""
    logs_dir: str = str(LOGS_DIR)
    """Root of the run directories."""
    init_from: str = ""
    """Start the networks of this new run from a checkpoint: a ``model_<it>.pt`` file or a run directory (its newest
    checkpoint). The actor (leg and arm heads, mu, phi, the action std, the observation normalizer) and the critic
    take the checkpoint's weights; the optimizer, the iteration count, the beta / lambda schedules and the env's step
    count (the penalty ramp) start from zero, as in any new run. The networks' shapes must match this run's config.
    Empty: random initial weights."""
    init_from_critic: bool = True
    """With ``init_from``, also take the checkpoint's critic; ``--no-init-from-critic`` starts a fresh critic (e.g.
    when ``--env.critic-base-velocity`` changes its input)."""
    init_from_std: bool = True
    """With ``init_from``, also take the checkpoint's action std; ``--no-init-from-std`` starts it at this run's
    ``agent.actor.init_std`` instead (e.g. a lower ``agent.actor.min_std`` for the arm with a matching init: a std
    pressed against its old floor falls only slowly by itself)."""
    init_from_env_state: bool = True
    """With ``init_from``, also restore the env state the checkpoint saved: the terrain curriculum's levels, when
    both runs have a curriculum with the same number of envs and rows (otherwise nothing changes), so a fine-tune of a
    curriculum run starts on the rows its source reached; ``--no-init-from-env-state`` starts at the initial levels."""
    torch_threads: int = 0
    """Intra-op threads of the training process's torch. 0: chosen for the cores there are: with the MuJoCo C backend
    the cores the worker processes leave (at least 1; they take all by default), else torch's own default. torch's
    threads spin while they wait, so on a busy machine (another job, an evaluation beside the run) more threads than
    free cores cut training 2-10x (``docs/performance.md``)."""
    plot: bool = True
    """Draw ``curves.png`` from ``metrics.csv`` at the end."""
    rsl_rl_console: bool = False
    """Also print rsl-rl's per-iteration block (about 46 lines) and the model printout; by default the console gets
    one line per iteration and the model goes to ``model.txt`` in the run directory."""
    env: EnvCfg = field(default_factory=EnvCfg)
    """Environment config."""
    agent: RunnerCfg = field(default_factory=RunnerCfg)
    """Learning config (rsl-rl runner)."""


def plain(obj: Any) -> Any:
    """Dataclasses to dicts, tuples to lists, keys to strings and functions to ``"module:name"``, recursively, for
    YAML."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [plain(v) for v in obj]
    if callable(obj):
        return func_ref(obj)
    return obj


def args_to_record(args: TrainArgs, run_dir: str) -> dict[str, dict[str, Any]]:
    """The contents of ``env.yaml``, ``agent.yaml``, ``train.yaml`` and ``rsl_rl.yaml`` for ``args`` (a run in
    ``run_dir``)."""
    # The robot's physics as resolved now (gains, armatures, finger opening, the robot file), not "the description's
    # value at load time": a later change of the description leaves the record as it ran
    sim = args.env.sim
    env = plain(dataclasses.replace(args.env, sim=dataclasses.replace(sim, pd=sim.resolved_pd,
                                                                      urdf_path=sim.resolved_urdf_path)))
    requested = bool(env["sim"]["use_cuda_graph"])
    env["sim"]["use_cuda_graph"] = requested and str(env["sim"]["device"]).startswith("cuda")
    top = {f.name: plain(getattr(args, f.name)) for f in dataclasses.fields(args) if f.name not in ("env", "agent")}
    top["run_dir"] = str(run_dir)
    top[REQUESTED_GRAPH_KEY] = requested
    return {ENV_RECORD: env, AGENT_RECORD: plain(args.agent), TRAIN_RECORD: top,
            RSL_RL_RECORD: plain(args.agent.to_rsl_rl_dict())}


def args_from_record(env: dict[str, Any], agent: dict[str, Any], top: dict[str, Any], source: str = "") -> TrainArgs:
    """The :class:`TrainArgs` that ``args_to_record`` wrote as these three dicts; ``source`` names the folder in
    messages. Raises ConfigError for a field the configs do not have or a value of the wrong kind."""
    top = dict(top)
    requested = top.pop(REQUESTED_GRAPH_KEY, None)
    where = f"{source}/" if source else ""
    env_cfg = from_plain(EnvCfg, env, f"{where}{ENV_RECORD}")
    if requested is not None:
        sim = dataclasses.replace(env_cfg.sim, use_cuda_graph=bool(requested))
        env_cfg = dataclasses.replace(env_cfg, sim=sim)
    agent_cfg = from_plain(RunnerCfg, agent, f"{where}{AGENT_RECORD}")
    hints = _hints(TrainArgs)
    values: dict[str, Any] = {}
    for key, value in top.items():
        if key not in hints or key in ("env", "agent"):
            raise ConfigError(f"{where}{TRAIN_RECORD}: no field {key!r} in TrainArgs")
        values[key] = _convert(hints[key], value, _child(f"{where}{TRAIN_RECORD}", key))
    return TrainArgs(**values, env=env_cfg, agent=agent_cfg)


def from_plain(cls: type, data: Any, path: str) -> Any:
    """The dataclass ``cls`` built from the plain ``data`` (a dict from YAML), recursively, by the field types;
    missing fields take their defaults."""
    return _convert(cls, data, path)


def _hints(cls: type) -> dict[str, Any]:
    """Field name -> type of a dataclass, annotations stripped."""
    return typing.get_type_hints(cls)


def _child(path: str, key: str) -> str:
    """The path of field ``key`` below ``path`` in messages (``params/env.yaml: sim.terrain``)."""
    return f"{path}: {key}" if path.endswith(".yaml") else f"{path}.{key}"


def _convert(hint: Any, value: Any, path: str) -> Any:
    """``value`` as the type ``hint`` describes (dataclasses, tuples, dicts, unions, scalars)."""
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping for {hint.__name__}, got {value!r}")
        hints = _hints(hint)
        names = {f.name for f in dataclasses.fields(hint) if f.init}
        unknown = sorted(set(value) - names)
        if unknown:
            raise ConfigError(f"{path}: {hint.__name__} has no field {unknown[0]!r} (fields: {sorted(names)})")
        return hint(**{k: _convert(hints[k], v, _child(path, k)) for k, v in value.items()})
    origin, params = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Annotated:
        return _convert(params[0], value, path)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in params:
            return None
        options = [p for p in params if p is not type(None)]
        if isinstance(value, list):
            options = [p for p in options if typing.get_origin(p) is tuple] or options
        else:
            options = [p for p in options if typing.get_origin(p) is not tuple] or options
        errors = []
        for option in options:
            try:
                return _convert(option, value, path)
            except ConfigError as err:
                errors.append(str(err))
        raise ConfigError(errors[0])
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        if len(params) == 2 and params[1] is Ellipsis:
            return tuple(_convert(params[0], v, f"{path}[{i}]") for i, v in enumerate(value))
        if len(params) != len(value):
            raise ConfigError(f"{path}: expected {len(params)} values, got {value!r}")
        return tuple(_convert(p, v, f"{path}[{i}]") for i, (p, v) in enumerate(zip(params, value, strict=True)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {value!r}")
        return {k: _convert(params[1], v, _child(path, k)) for k, v in value.items()}
    if origin is Literal:
        if value not in params:
            raise ConfigError(f"{path}: {value!r} is not one of {list(params)}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        return float(value)
    if hint in (int, bool, str):
        if not isinstance(value, hint) or (hint is int and isinstance(value, bool)):
            raise ConfigError(f"{path}: expected {hint.__name__}, got {value!r}")
        return value
    return _frozen(value)  # Any, callables given by reference, ...


def _frozen(value: Any) -> Any:
    """Lists to tuples, recursively (configs hold no mutable sequences)."""
    if isinstance(value, list):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, dict):
        return {k: _frozen(v) for k, v in value.items()}
    return value
