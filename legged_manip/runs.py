"""Run directories: the one place that knows their layout.

A run directory (``logs/<task>/<timestamp>_<run-name>/``) holds::

    params/env.yaml, agent.yaml, train.yaml   the resolved configs (read by resume, play, export, ...)
    params/rsl_rl.yaml                        the dict handed to rsl-rl's runner, for reading
    params/sessions.yaml                      one entry per start or resume: time, command, device, versions
    git/commit.txt, git/diff.patch            the code the run was started from
    metrics.csv                               one row per iteration (METRICS_FILE)
    model_<it>.pt                             checkpoints

Training writes it (:func:`new_run_dir`, :func:`write_configs`, :func:`write_git_state`); every workflow reads it
through :func:`load_run_args`, :func:`latest_checkpoint` / :func:`checkpoint_path`, :func:`read_metrics` and
:func:`last_iteration`. What play and evaluate write about a run goes to :func:`outputs_dir`. Nothing here imports
the simulator or torch at import time.

A path the records name inside the repository is written relative to its root (``logs``,
``resources/robots/widow_go1/widow_go1.urdf``: :func:`portable_path`, :func:`portable_argv`), one outside it as an
absolute path; reading a record resolves the relative ones against the root (:func:`recorded_path`), so a run reads
the same from any working directory and in any checkout.
"""

from __future__ import annotations

import csv
import datetime
import os
import shlex
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import yaml

from confcheck import ConfigError
from legged_manip import LOGS_DIR, REPO_ROOT
from legged_manip.run_args import (
    AGENT_RECORD,
    ENV_RECORD,
    TRAIN_RECORD,
    TrainArgs,
    args_from_record,
    args_to_record,
)

SESSIONS_FILE = "params/sessions.yaml"
"""Where each training session of a run (its start, every resume) is recorded (:func:`record_session`)."""
SESSION_PACKAGES = ("torch", "warp-lang", "newton", "mujoco", "mujoco-warp", "rsl-rl-lib")
"""Packages whose versions a session records."""
ARGS_FILE = "params/train.yaml"
"""The file whose presence makes a folder a run directory (with ``env.yaml`` and ``agent.yaml`` beside it)."""
LEGACY_ARGS_FILE = "params/train_args.pkl"
"""Where runs of older versions kept their configs (pickled); they are no longer read."""
METRICS_FILE = "metrics.csv"
"""The per-iteration metrics of a run."""
CHECKPOINT_GLOB = "model_*.pt"
"""File-name pattern of a run's checkpoints."""
ROBOTS_MARKER = "resources/robots/"
"""Path component below which a run's robot file lives in any checkout."""
EVALUATIONS_DIR = "evaluations"
"""Folder of the logs directory that holds the outputs about read-only runs (:func:`outputs_dir`)."""
RECORD_PATHS = ((ENV_RECORD, ("sim", "urdf_path")), (TRAIN_RECORD, ("logs_dir",)), (TRAIN_RECORD, ("run_dir",)),
                (TRAIN_RECORD, ("init_from",)))
"""The fields of a run's records that name files or folders (record file, keys): written by :func:`portable_path`,
read back by :func:`recorded_path`."""


# ------------------------------------------------------------------------------------------------------------------
# Paths in records
# ------------------------------------------------------------------------------------------------------------------
def portable_path(path: str | Path) -> str:
    """How a record names ``path`` (read back by :func:`recorded_path`): relative to the repository root when it lies
    inside it (``logs``, ``resources/robots/widow_go1/widow_go1.urdf``, ``logs/sweeps/<name>/<run>``), so that the
    record reads the same in every checkout; else its absolute path (``/tmp/x`` stays ``/tmp/x``; a relative one is
    taken from the working directory). An empty path stays empty."""
    if str(path) == "":
        return ""
    absolute = Path(os.path.abspath(path))
    for candidate in (absolute, absolute.resolve()):
        if candidate.is_relative_to(REPO_ROOT):
            return candidate.relative_to(REPO_ROOT).as_posix()
    return str(absolute)


def recorded_path(text: str) -> str:
    """A path read from a record, usable from any working directory: one relative to the repository root (what
    :func:`portable_path` writes) joined to it, an absolute one (the form of older records) as it is; empty stays
    empty."""
    if not text or Path(text).is_absolute():
        return text
    return str(REPO_ROOT / text)


def portable_argv(argv: list[str]) -> list[str]:
    """A command line for a record: every absolute path in it (a token, or the value of ``--flag=PATH``) as
    :func:`portable_path` writes it; the other tokens as given."""
    out = []
    for token in argv:
        flag, sep, value = token.partition("=") if token.startswith("--") else ("", "", token)
        if not sep:
            flag, value = "", token
        out.append(flag + sep + (portable_path(value) if Path(value).is_absolute() else value))
    return out


def _map_record_paths(records: dict[str, dict], convert: Callable[[str], str]) -> None:
    """Apply ``convert`` to every :data:`RECORD_PATHS` field (a string) of ``records`` (record file -> its data)."""
    for name, keys in RECORD_PATHS:
        data = records.get(name)
        for key in keys[:-1]:
            data = data.get(key) if isinstance(data, dict) else None
        if isinstance(data, dict) and isinstance(data.get(keys[-1]), str):
            data[keys[-1]] = convert(data[keys[-1]])


# ------------------------------------------------------------------------------------------------------------------
# Checkpoints
# ------------------------------------------------------------------------------------------------------------------
def checkpoint_file(run_dir: Path, iteration: int) -> Path:
    """``run_dir/model_<iteration>.pt`` (whether or not it exists)."""
    return Path(run_dir) / f"model_{iteration}.pt"


def checkpoint_iteration(path: Path) -> int:
    """The iteration in a checkpoint's name (``model_<it>.pt``)."""
    return int(Path(path).stem.split("_")[1])


def checkpoints(run_dir: Path) -> list[Path]:
    """The checkpoints of ``run_dir``, oldest iteration first."""
    return sorted(Path(run_dir).glob(CHECKPOINT_GLOB), key=checkpoint_iteration)


def has_checkpoint(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds at least one checkpoint."""
    return any(Path(run_dir).glob(CHECKPOINT_GLOB))


def exported_policies(run_dir: Path) -> list[Path]:
    """The exported policy files of ``run_dir`` (``exported/policy.onnx``, ``exported/policy.pt``, or such files in
    the folder itself), ONNX first."""
    run_dir = Path(run_dir)
    found = [p for folder in (run_dir / "exported", run_dir) for suffix in (".onnx", ".pt")
             for p in sorted(folder.glob(f"*{suffix}")) if not p.match(CHECKPOINT_GLOB)]
    return sorted(found, key=lambda p: p.suffix != ".onnx")


def latest_checkpoint(run_dir: Path) -> Path:
    """The checkpoint with the highest iteration in ``run_dir``; raises FileNotFoundError if there is none (naming
    the command that replays an exported policy of the folder, when it holds one)."""
    ckpts = checkpoints(run_dir)
    if not ckpts:
        message = f"no checkpoint (model_<it>.pt) in {run_dir}"
        exported = exported_policies(run_dir)
        if exported:
            message += (f"; it holds the exported policy {exported[0]}: replay it with `python -m legged_manip.play "
                        f"{run_dir} --policy {exported[0]}` (training, resuming, export and evaluate need a "
                        f"checkpoint)")
        raise FileNotFoundError(message)
    return ckpts[-1]


def _load_problem(path: Path) -> str:
    """Why ``path`` does not load as a training checkpoint (empty when it does)."""
    import torch

    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:
        return f"{type(err).__name__}: {err}".splitlines()[0]
    return "" if isinstance(ckpt, dict) and "iter" in ckpt else "not a training checkpoint (no 'iter' entry)"


def readable_checkpoint(path: Path) -> Path:
    """``path`` if it loads as a checkpoint; else a ConfigError that names it and the newest readable one."""
    problem = _load_problem(path)
    if not problem:
        return path
    others = [p for p in reversed(checkpoints(path.parent)) if p != path]
    good = next((p for p in others if not _load_problem(p)), None)
    hint = (f"the newest readable one is {good.name} (play: --checkpoint {checkpoint_iteration(good)}; resume: move "
            f"{path.name} away)" if good else "no other checkpoint there is readable")
    raise ConfigError(f"checkpoint {path} cannot be read ({problem}); {hint}")


def checkpoint_path(run_dir: Path, iteration: int | None) -> Path:
    """The readable ``model_<iteration>.pt`` of ``run_dir`` (the newest when ``None``); the error lists the ones
    there."""
    if iteration is None:
        return readable_checkpoint(latest_checkpoint(run_dir))
    path = checkpoint_file(run_dir, iteration)
    if not path.is_file():
        have = [checkpoint_iteration(p) for p in checkpoints(run_dir)]
        raise FileNotFoundError(f"--checkpoint: no model_{iteration}.pt in {run_dir}; checkpoints there: {have}")
    return readable_checkpoint(path)


# ------------------------------------------------------------------------------------------------------------------
# Writing a run
# ------------------------------------------------------------------------------------------------------------------
def is_run_dir(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a run (its :data:`ARGS_FILE`, with the other records beside it)."""
    return (Path(run_dir) / ARGS_FILE).is_file()


def new_run_dir(logs_dir: str | Path, task: str, run_name: str = "", run_dir: str | Path = "") -> Path:
    """Create ``<logs_dir>/<task>/<timestamp>_<run_name>/`` (or ``run_dir``) with its ``params/`` and ``git/``;
    an existing timestamped directory is never reused."""
    if run_dir:
        path = Path(run_dir)
        (path / "params").mkdir(parents=True, exist_ok=True)
        (path / "git").mkdir(exist_ok=True)
        return path
    stamp = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    name = f"{stamp}_{run_name}" if run_name else stamp
    path = Path(logs_dir) / task / name
    suffix = 1
    while path.exists():
        path = Path(logs_dir) / task / f"{name}_{suffix}"
        suffix += 1
    (path / "params").mkdir(parents=True)
    (path / "git").mkdir()
    return path


def write_configs(run_dir: Path, args: TrainArgs) -> None:
    """A run's resolved configs as its YAML record: ``params/env.yaml``, ``agent.yaml``, ``train.yaml`` (read back by
    :func:`load_run_args`) and ``rsl_rl.yaml`` (:mod:`legged_manip.run_args`). ``env.yaml`` shows what the run does
    (``sim.use_cuda_graph`` reads false off CUDA; ``train.yaml`` keeps the request), and ``train.yaml`` names the
    run's directory as ``run_dir``. Paths name the repository's files relative to it (:func:`portable_path`)."""
    records = args_to_record(args, str(run_dir))
    _map_record_paths(records, portable_path)
    for name, data in records.items():
        with open(Path(run_dir) / "params" / name, "w") as f:
            yaml.safe_dump(data, f, sort_keys=False)


def device_name(device: str) -> str:
    """What ``device`` is: the GPU's name for ``cuda:<k>`` (``torch.cuda.get_device_name``), else ``cpu``."""
    if device.startswith("cuda"):
        import torch

        index = int(device.split(":")[1]) if ":" in device else 0
        return torch.cuda.get_device_name(index)
    return "cpu"


def record_session(run_dir: Path, argv: list[str], device: str) -> dict:
    """Append this training session (UTC start time, the command, the device and its name, the package versions)
    to ``params/sessions.yaml``; returns the entry. Paths in the repository are written relative to it
    (:func:`portable_argv`)."""
    from importlib import metadata

    versions = {}
    for name in SESSION_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    entry = {"started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
             "command": shlex.join(["python", "-m", "legged_manip.train", *portable_argv(argv)]), "device": device,
             "device_name": device_name(device), "versions": versions}
    path = Path(run_dir) / SESSIONS_FILE
    entries = read_sessions(run_dir)
    entries.append(entry)
    path.write_text(yaml.safe_dump(entries, sort_keys=False))
    return entry


def read_sessions(run_dir: Path) -> list[dict]:
    """The entries of ``params/sessions.yaml`` (empty for a run without one, e.g. of an older version)."""
    path = Path(run_dir) / SESSIONS_FILE
    if not path.is_file():
        return []
    data = yaml.safe_load(path.read_text())
    return data if isinstance(data, list) else []


def git(args: list[str]) -> str:
    """The output of ``git <args>`` in the repository (empty when git fails)."""
    try:
        return subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def write_git_state(run_dir: Path) -> None:
    """``git/commit.txt`` (the commit and ``git status``) and, where tracked files differ, ``git/diff.patch``."""
    status, diff = git(["status", "--short"]), git(["diff", "HEAD"])
    note = "changes to tracked files: diff.patch\n" if diff else "no changes to tracked files\n"
    (Path(run_dir) / "git" / "commit.txt").write_text(git(["rev-parse", "HEAD"]) + note + status)
    if diff:  # only where there is something to apply
        (Path(run_dir) / "git" / "diff.patch").write_text(diff)


# ------------------------------------------------------------------------------------------------------------------
# Reading a run
# ------------------------------------------------------------------------------------------------------------------
def load_run_args(run_dir: Path) -> TrainArgs:
    """The resolved configs a run was started with, from its YAML record (``params/*.yaml``): its paths resolved
    against the repository root where relative (:func:`recorded_path`), its robot file found in this checkout
    (:func:`local_robot_file`)."""
    run_dir = Path(run_dir)
    if not run_dir.exists():
        raise FileNotFoundError(f"run directory {run_dir} does not exist")
    params = run_dir / "params"
    if not (run_dir / ARGS_FILE).is_file():
        if (run_dir / LEGACY_ARGS_FILE).is_file():
            raise ConfigError(f"{run_dir} was made by an older version of legged-manip (its configs are in "
                              f"{LEGACY_ARGS_FILE}, which is no longer read); train it again, or replay its exported "
                              f"policy if it has one: python -m legged_manip.play --policy "
                              f"{run_dir / 'exported' / 'policy.onnx'}")
        raise FileNotFoundError(f"{run_dir} is not a run directory (no {ARGS_FILE})")
    records = {}
    for name in (ENV_RECORD, AGENT_RECORD, TRAIN_RECORD):
        path = params / name
        if not path.is_file():
            raise FileNotFoundError(f"{run_dir}: {path.relative_to(run_dir)} is missing (a run records its configs "
                                    f"in params/{ENV_RECORD}, {AGENT_RECORD} and {TRAIN_RECORD})")
        records[name] = yaml.safe_load(path.read_text()) or {}
    _map_record_paths(records, recorded_path)
    if "network_cfg" in records[AGENT_RECORD].get("actor", {}):
        raise ConfigError(f"{run_dir} was made by an older version of legged-manip (params/{AGENT_RECORD} holds the "
                          f"rsl-rl dict, not the agent config); train it again")
    sim = records[ENV_RECORD].get("sim")
    if isinstance(sim, dict):
        pd = sim.get("pd") if isinstance(sim.get("pd"), dict) else {}
        unset = [f"sim.pd.{k}" for k, v in pd.items() if v is None]
        unset += [] if sim.get("urdf_path") else ["sim.urdf_path"]
        if unset:
            print(f"note: {params / ENV_RECORD} leaves {', '.join(unset)} unset (a run recorded before the resolved "
                  f"values were written): they take the robot description's values of this checkout", file=sys.stderr)
        if isinstance(sim.get("urdf_path"), str):
            sim["urdf_path"] = local_robot_file(sim["urdf_path"])
    return args_from_record(records[ENV_RECORD], records[AGENT_RECORD], records[TRAIN_RECORD], str(params))


def local_robot_file(urdf_path: str) -> str:
    """A run made in another checkout names that checkout's robot file: the path of this checkout's copy of it
    (``urdf_path`` itself when that file exists or no copy is here)."""
    urdf = Path(urdf_path)
    if not urdf_path or urdf.is_file() or ROBOTS_MARKER not in urdf.as_posix():
        return urdf_path
    local = REPO_ROOT / (ROBOTS_MARKER + urdf.as_posix().split(ROBOTS_MARKER, 1)[1])
    return str(local) if local.is_file() else urdf_path


# ------------------------------------------------------------------------------------------------------------------
# Outputs about a run
# ------------------------------------------------------------------------------------------------------------------
def _inside(path: Path, root: Path) -> bool:
    """Whether the resolved ``path`` lies in the folder ``root``."""
    return path.is_relative_to(Path(root).resolve())


def outputs_dir(folder: str | Path, logs_dir: str | Path = LOGS_DIR) -> Path:
    """The folder that play's recordings and the evaluations' results about ``folder`` (a run directory, or the
    folder of an exported policy) go into, unless ``--out`` says otherwise.

    ``folder`` itself when it is a run of one's own: under the repository's ``logs/``, under ``logs_dir``, or
    outside the repository. A folder of the repository's tracked tree (the shipped
    ``resources/policies/widow_go1``) is read-only: its outputs go to ``<logs_dir>/evaluations/<its path in the
    repository>`` (``logs/evaluations/resources/policies/widow_go1``). Nothing is created here."""
    path = Path(folder).resolve()
    if _inside(path, LOGS_DIR) or _inside(path, Path(logs_dir)) or not _inside(path, REPO_ROOT):
        return Path(folder)
    return Path(logs_dir) / EVALUATIONS_DIR / path.relative_to(REPO_ROOT.resolve())


def read_metrics(path: Path) -> dict[str, list[float]]:
    """Columns of a ``metrics.csv`` (a file, or a run directory holding one) as float lists (empty cells become
    NaN)."""
    path = Path(path)
    if path.is_dir():
        path = path / METRICS_FILE
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: [float(r[k]) if r.get(k) not in (None, "") else float("nan") for r in rows] for k in rows[0]}


def last_iteration(run_dir: Path) -> int | None:
    """The highest iteration in ``run_dir/metrics.csv`` (None when there is none)."""
    path = Path(run_dir) / METRICS_FILE
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        its = [int(float(r["iteration"])) for r in csv.DictReader(f) if r.get("iteration") not in (None, "")]
    return max(its) if its else None
