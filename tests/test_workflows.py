"""The command-line workflows on CPU: train (parsing, run directory, resume), play (replay, recording) and sweep."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import shutil
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from confcheck import ConfigError
from legged_manip import play, runs, sweep, train
from legged_manip.run_args import plain

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

TINY = ["--preset", "cpu", "--env.sim.num-envs", "4", "--agent.num-steps-per-env", "8"]
"""The smallest useful training sizes (of the Newton preset, which a machine without CUDA does not default to)."""


def _no_env(*args: Any, **kwargs: Any) -> None:
    raise AssertionError("the simulation was built")


@pytest.fixture
def no_sim(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if any env is built."""
    import legged_manip.tasks.registry as registry

    for module in (registry, train, play):
        monkeypatch.setattr(module, "make_env", _no_env)


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ------------------------------------------------------------------------------------------------------------------
# train: parsing and errors (nothing is built)
# ------------------------------------------------------------------------------------------------------------------
def test_train_overrides_and_presets(monkeypatch: pytest.MonkeyPatch) -> None:
    """Presets set their sizes; flags override them; --device reaches the env config."""
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)  # as on a machine with two GPUs
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 2)
    args = train.parse_args(["widow_go1", "--agent.seed", "5", "--env.sim.num-envs", "7",
                             "--agent.algorithm.no-mixing"])
    assert not isinstance(args, tuple)
    assert (args.agent.seed, args.env.sim.num_envs, args.agent.algorithm.mixing) == (5, 7, False)
    assert args.preset == "cpu" and args.env.sim.device == "cpu"  # with CUDA, no --preset: the cpu preset
    paper = train.parse_args(["widow_go1", "--preset", "paper", "--device", "cuda:1"])
    assert not isinstance(paper, tuple)
    assert (paper.env.sim.num_envs, paper.agent.num_steps_per_env, paper.agent.max_iterations) == (5000, 40, 10_000)
    assert paper.env.sim.device == "cuda:1"
    assert train.parse_args(["--resume", "logs/x"]) == ("resume", Path("logs/x"))


def test_train_without_preset_or_cuda_learns_on_mujoco(monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """Without CUDA and without --preset, train uses cpu-mujoco and says so in one line; an explicit --preset, or a
    --device / --env.sim.backend flag, keeps the cpu preset."""
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    args = train.parse_args(["widow_go1", "--agent.max-iterations", "3"])
    assert not isinstance(args, tuple)
    assert (args.preset, args.env.sim.backend, args.env.sim.num_envs, args.agent.max_iterations) == \
        ("cpu-mujoco", "mujoco", 256, 3)
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 1 and "no --preset and no CUDA here: --preset cpu-mujoco" in out[0]
    for flags in (["--preset", "cpu"], ["--device", "cpu"], ["--env.sim.backend", "newton"], ["--env.sim.device=cpu"]):
        args = train.parse_args(["widow_go1", *flags])
        assert not isinstance(args, tuple)
        assert (args.preset, args.env.sim.backend) == ("cpu", "newton"), flags
    assert capsys.readouterr().out == ""
    assert train.default_preset([], cuda=True)[0] == "cpu"
    assert train.default_preset(["--device", "cuda:0"], cuda=False) == ("cpu", "")


def test_train_help_lists_choices_without_markup(capsys: pytest.CaptureFixture[str]) -> None:
    """--help shows the backend's choices instead of STR and no Sphinx markup."""
    with pytest.raises(SystemExit) as err:
        train.parse_args(["widow_go1", "--preset", "cpu", "--help"])
    assert err.value.code == 0
    text = capsys.readouterr().out
    assert "--env.sim.backend {newton,mujoco}" in text and "--preset {cpu,paper,cpu-mujoco}" in text
    assert "16 envs x 24 steps" in text and "256 envs x 40 steps" in text and "5000 envs x 40 steps" in text
    for markup in ("``", ":mod:`", ":class:`", ":attr:`", ":func:`", ":data:`"):
        assert markup not in text, markup


def test_train_unknown_task_lists_registered(no_sim: None) -> None:
    """An unknown task fails and names the registered ones."""
    with pytest.raises(SystemExit) as err:
        train.main(["no_such_task"])
    assert "no_such_task" in str(err.value.code)
    assert "widow_go1" in str(err.value.code) and "widow_go1_release" in str(err.value.code)


def test_train_unknown_field_fails(no_sim: None, capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """An unknown flag fails on the command line."""
    with pytest.raises(SystemExit) as err:
        train.main(["widow_go1", "--agent.no-such-field", "3", "--logs-dir", str(tmp_path)])
    assert err.value.code == 2
    assert "--agent.no-such-field" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(("flag", "value", "field"), [("--agent.max-iterations", "0", "max_iterations"),
                                                      ("--env.sim.num-envs", "0", "num_envs"),
                                                      ("--env.termination.base-height", "-1", "base_height")])
def test_train_out_of_range_fails_fast(no_sim: None, capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                       flag: str, value: str, field: str) -> None:
    """An out-of-range value fails with the field's name before any simulation is built."""
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as err:
        train.main(["widow_go1", flag, value, "--logs-dir", str(tmp_path)])
    assert time.perf_counter() - t0 < 10.0
    message = capsys.readouterr().err + str(err.value.code)
    assert (flag in message or field in message) and value in message  # the flag as typed, or the field's name
    assert not any(tmp_path.iterdir())


# ------------------------------------------------------------------------------------------------------------------
# train: a run, resume
# ------------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def trained_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2-iteration run of tiny size."""
    logs = tmp_path_factory.mktemp("logs")
    return train.main(["widow_go1", *TINY, "--agent.max-iterations", "2", "--run-name", "tiny",
                       "--logs-dir", str(logs)])


def test_train_run_directory(trained_run: Path) -> None:
    """The run directory holds the configs, git state, tensorboard events, metrics, checkpoints and curves."""
    assert trained_run.parent.name == "widow_go1" and trained_run.name.endswith("_tiny")
    for rel in ("params/env.yaml", "params/agent.yaml", "params/train.yaml", "params/rsl_rl.yaml", "git/commit.txt",
                "curves.png", "model_0.pt", "model_1.pt"):
        assert (trained_run / rel).is_file(), rel
    assert not (trained_run / "params" / "train_args.pkl").exists()  # the YAML record is the only one
    # One record of the code: the commit, and a patch only where tracked files differ from it (no empty file,
    # no second diff by rsl-rl's logger).
    dirty = bool(runs.git(["diff", "HEAD"]))
    assert (trained_run / "git/diff.patch").is_file() == dirty
    assert ("changes to tracked files: diff.patch" in (trained_run / "git/commit.txt").read_text()) == dirty
    assert sorted(p.name for p in (trained_run / "git").iterdir()) == ["commit.txt", "diff.patch"][: 1 + dirty]
    assert list(trained_run.glob("events.out.tfevents.*"))
    env_yaml = yaml.safe_load((trained_run / "params/env.yaml").read_text())
    assert env_yaml["sim"]["num_envs"] == 4
    assert env_yaml["sim"]["device"] == "cpu" and env_yaml["sim"]["use_cuda_graph"] is False  # what the run did
    assert yaml.safe_load((trained_run / "params/train.yaml").read_text())["run_dir"] == str(trained_run)
    assert env_yaml["sim"]["urdf_path"] == "resources/robots/widow_go1/widow_go1.urdf"  # the repository's file
    assert runs.load_run_args(trained_run).env.sim.use_cuda_graph  # the request survives for a CUDA resume
    assert yaml.safe_load((trained_run / "params/agent.yaml").read_text())["num_steps_per_env"] == 8
    rows = _rows(trained_run / "metrics.csv")
    assert [int(r["iteration"]) for r in rows] == [0, 1]
    assert tuple(rows[0]) == train.MetricsWriter.COLUMNS
    assert [int(r["env_steps"]) for r in rows] == [32, 64]
    assert runs.latest_checkpoint(trained_run).name == "model_1.pt"
    assert runs.load_run_args(trained_run).agent.max_iterations == 2
    (session,) = runs.read_sessions(trained_run)  # where and how it ran
    assert session["command"].startswith("python -m legged_manip.train widow_go1 ") and "--run-name tiny" in session[
        "command"]
    assert (session["device"], session["device_name"]) == ("cpu", "cpu") and session["versions"]["torch"]


def test_train_run_dir_refuses_an_existing_run(no_sim: None, trained_run: Path) -> None:
    """--run-dir never overwrites a run; the message points at --resume."""
    with pytest.raises(SystemExit) as err:
        train.main(["widow_go1", "--run-dir", str(trained_run)])
    assert "already holds a run" in str(err.value.code) and "--resume" in str(err.value.code)


def test_train_resume_continues(trained_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Resuming with a raised max_iterations trains iteration 2 and continues the ROA update counter; the
    checkpoint is mapped onto the run's device (a GPU run resumes on a CPU-only machine); the restarted envs start
    at random steps of their episodes, as at a run's start, so that their time-outs stay spread."""
    import torch

    from rsl_rl_ext.runner import ROAOnPolicyRunner

    loads: list[object] = []
    real_load = torch.load

    def recording_load(*a, **kw):
        loads.append(kw.get("map_location"))
        return real_load(*a, **kw)

    monkeypatch.setattr(torch, "load", recording_load)
    learn_kwargs: list[dict] = []
    real_learn = ROAOnPolicyRunner.learn

    def recording_learn(self, *a, **kw):
        learn_kwargs.append(kw)
        return real_learn(self, *a, **kw)

    monkeypatch.setattr(ROAOnPolicyRunner, "learn", recording_learn)

    run = tmp_path / trained_run.name
    shutil.copytree(trained_run, run)
    args = runs.load_run_args(run)
    runs.write_configs(run, dataclasses.replace(args, agent=dataclasses.replace(args.agent, max_iterations=3)))
    monkeypatch.chdir(tmp_path)  # the record's robot file is relative to the repository, not to here
    assert train.main(["--resume", str(run)]) == run
    assert "cpu" in loads and None not in loads
    assert [int(r["iteration"]) for r in _rows(run / "metrics.csv")] == [0, 1, 2]
    newest = runs.latest_checkpoint(run)
    assert newest.name == "model_2.pt"
    ckpt = torch.load(newest, weights_only=False, map_location="cpu")
    assert ckpt["iter"] == 2 and ckpt["num_updates"] == 3
    assert [kw.get("init_at_random_ep_len") for kw in learn_kwargs] == [True]


# ------------------------------------------------------------------------------------------------------------------
# play
# ------------------------------------------------------------------------------------------------------------------
def _entities(path: Path) -> set[str]:
    from rerun.chunk import RrdReader

    return {chunk.entity_path for chunk in RrdReader(path).stream()}


def test_play_records_and_reports(trained_run: Path, tmp_path: Path) -> None:
    """A replay of the newest checkpoint writes a recording and returns one result per finished episode."""
    out = tmp_path / "replay.rrd"
    result = play.main([str(trained_run), "--episodes", "1", "--num-envs", "2", "--episode-length-s", "0.2",
                        "--max-steps", "50", "--out", str(out)])
    assert "model_1.pt" in result["policy"] and "phi" in result["policy"]
    (ep,) = result["episodes"]
    assert set(ep) >= {"episode", "env", "vel_error", "ee_error_cm", "steps", "max_steps", "survival", "timed_out"}
    assert ep["max_steps"] == 10 and 1 <= ep["steps"] <= 10 and 0.0 < ep["survival"] <= 1.0
    assert ep["timed_out"] == (ep["steps"] == 10)
    assert ep["vel_error"] >= 0.0 and ep["ee_error_cm"] > 0.0
    assert result["steps"] <= 10 and result["recording"] == str(out)
    assert out.is_file() and out.stat().st_size > 0
    entities = _entities(out)
    for name in ("/world/env_0/bodies", "/world/env_0/ee_goal", "/world/env_0/ee_trajectory", "/world/env_1/trunk",
                 "/plots/env_0/lin_vel_x/command", "/plots/env_0/error/vel_error", "/plots/env_0/error/ee_error_cm"):
        assert name in entities, name


def test_ctrl_c_in_play_keeps_the_recording(trained_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C at the fifth step: the recording is closed with the steps run, the summary is printed, exit 130."""
    from legged_manip.recorder import Recorder

    real_log_step = Recorder.log_step

    def log_step_until_ctrl_c(self: Recorder, step: int, *args: object, **kwargs: object) -> None:
        if step == 5:
            raise KeyboardInterrupt
        real_log_step(self, step, *args, **kwargs)

    monkeypatch.setattr(Recorder, "log_step", log_step_until_ctrl_c)
    out = tmp_path / "replay.rrd"
    with pytest.raises(SystemExit) as err:
        play.main([str(trained_run), "--episodes", "3", "--num-envs", "1", "--episode-length-s", "2",
                   "--out", str(out)])
    assert err.value.code == 130
    printed = capsys.readouterr().out
    assert "interrupted (Ctrl-C) after 5 steps: 0 of 3 episodes finished" in printed
    assert f"recording: {out}" in printed
    assert "/world/env_0/bodies" in _entities(out)


def test_play_exported_policy_without_run(trained_run: Path, tmp_path: Path) -> None:
    """An exported ONNX policy replays on the registered task's defaults, with no run directory."""
    from legged_manip.tasks.registry import make_env
    from rsl_rl_ext.runner import ROAOnPolicyRunner

    args = runs.load_run_args(trained_run)
    env = make_env(dataclasses.replace(args.env, sim=dataclasses.replace(args.env.sim, num_envs=1)))
    runner = ROAOnPolicyRunner(env, args.agent.to_rsl_rl_dict(), log_dir=None, device="cpu")
    runner.load(str(trained_run / "model_1.pt"))
    runner.export_policy_to_onnx(str(tmp_path), "policy.onnx")
    result = play.main(["--policy", str(tmp_path / "policy.onnx"), "--task", "widow_go1", "--episodes", "1",
                        "--episode-length-s", "0.1", "--record-envs", "1"])
    assert result["policy"].startswith("onnx policy") and len(result["episodes"]) == 1
    assert Path(result["recording"]) == tmp_path / "play_policy_onnx.rrd"
    assert Path(result["recording"]).stat().st_size > 0


def test_play_errors_fail_before_the_sim(no_sim: None, trained_run: Path, tmp_path: Path) -> None:
    """Bad play options fail with a message naming them, before anything is built."""
    cases = [
        ([], "run directory"),
        ([str(trained_run), "--checkpoint", "7"], "model_7.pt"),
        ([str(trained_run), "--episodes", "0"], "--episodes"),
        ([str(trained_run), "--out", str(tmp_path / "x.txt")], "--out"),
        ([str(tmp_path)], "not a run directory"),
        (["--policy", str(tmp_path / "missing.onnx")], "--policy"),
        (["--policy", str(trained_run / "curves.png")], "--policy"),
        ([str(trained_run), "--task", "widow_go1_release"], "--task"),
    ]
    for argv, needle in cases:
        with pytest.raises(SystemExit) as err:
            play.main(argv)
        assert needle in str(err.value.code), (argv, err.value.code)


# ------------------------------------------------------------------------------------------------------------------
# sweep
# ------------------------------------------------------------------------------------------------------------------
def _sweep_file(tmp_path: Path, **changes: Any) -> Path:
    spec: dict[str, Any] = {
        "name": "mix", "task": "widow_go1",
        # MuJoCo C worlds stepped in-process: what a sweep does is the same on either backend, and these build fast
        "base": [*TINY, "--agent.max-iterations", 1, "--env.sim.backend", "mujoco", "--env.sim.num-workers", 1],
        "variants": {"mixing": ["--agent.algorithm.mixing"], "no_mixing": ["--agent.algorithm.no-mixing"]},
        "seeds": [3], "logs_dir": str(tmp_path / "logs"),
    }
    spec.update(changes)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_sweep_runs_resumes_and_aggregates(tmp_path: Path) -> None:
    """2 variants x 1 seed: run directories, done markers, curves (PNG, SVG), the table; a rerun skips them."""
    result = sweep.main([str(_sweep_file(tmp_path))])
    sweep_dir = tmp_path / "logs" / "sweeps" / "mix"
    assert result["sweep_dir"] == sweep_dir
    assert result["runs"] == {"mixing_seed3": "done", "no_mixing_seed3": "done"}
    assert yaml.safe_load((sweep_dir / sweep.SWEEP_COPY).read_text())["logs_dir"] == str(tmp_path / "logs")
    for name in ("mixing_seed3", "no_mixing_seed3"):
        run = sweep_dir / name
        assert (run / sweep.DONE_FILE).is_file() and (run / "model_0.pt").is_file()
        assert json.loads((run / sweep.DONE_FILE).read_text())["argv"][-2:] == ["--run-dir", str(run)]
        assert runs.load_run_args(run).agent.seed == 3
        assert [int(r["iteration"]) for r in _rows(run / "metrics.csv")] == [0]
    assert runs.load_run_args(sweep_dir / "mixing_seed3").agent.algorithm.mixing is True
    assert runs.load_run_args(sweep_dir / "no_mixing_seed3").agent.algorithm.mixing is False
    for name in ("curves.png", "curves.svg", "summary.md"):
        assert (sweep_dir / name).is_file() and (sweep_dir / name).stat().st_size > 0, name
    table = (sweep_dir / "summary.md").read_text()
    assert "| mixing | 1 |" in table and "| no_mixing | 1 |" in table and "Episode Vel Error" in table
    assert "| mixing seed 3 | yes | 0 |" in table and "| cpu |" in table  # the run's row names its device
    assert "- mixing seed 3: `python -m legged_manip.train widow_go1 " in table  # and its command
    assert set(result["variants"]) == {"mixing", "no_mixing"}

    # Deployment mode: every run evaluated with phi and mu, then shown in the summary
    evaluated = sweep.main(["evaluate", str(sweep_dir), "--worlds", "1", "--seconds", "0.1"])
    assert [(Path(r.run).name, r.latent) for r in evaluated["results"]] == [
        ("mixing_seed3", "phi"), ("mixing_seed3", "mu"), ("no_mixing_seed3", "phi"), ("no_mixing_seed3", "mu")]
    sweep.main(["aggregate", str(sweep_dir)])
    table = (sweep_dir / "summary.md").read_text()
    assert "## Deployment mode" in table and "| mixing_seed3 | phi |" in table and "| no_mixing_seed3 | phi |" in table
    assert sorted(sweep.find_runs(sweep_dir)) == ["mixing", "no_mixing"]  # the latents folder is not a run

    mtime = (sweep_dir / "mixing_seed3" / "metrics.csv").stat().st_mtime
    again = sweep.main([str(_sweep_file(tmp_path))])
    assert again["runs"] == {"mixing_seed3": "skipped", "no_mixing_seed3": "skipped"}
    assert (sweep_dir / "mixing_seed3" / "metrics.csv").stat().st_mtime == mtime


def test_sweep_parallel_devices(tmp_path: Path) -> None:
    """Several devices: one train subprocess per device at a time, each logging to <run>.log."""
    path = _sweep_file(tmp_path, name="par", devices=["cpu", "cpu"],
                       variants={"a": [], "b": ["--agent.algorithm.no-mixing"]})
    result = sweep.main([str(path), "--no-aggregate"])
    assert result["runs"] == {"a_seed3": "done", "b_seed3": "done"}
    sweep_dir = tmp_path / "logs" / "sweeps" / "par"
    for name in ("a_seed3", "b_seed3"):
        assert (sweep_dir / name / sweep.DONE_FILE).is_file()
        assert runs.load_run_args(sweep_dir / name).device == "cpu"
        assert "--device cpu" in (sweep_dir / f"{name}.log").read_text()
    assert not (sweep_dir / "summary.md").exists()


def test_sweep_file_errors(tmp_path: Path, no_sim: None) -> None:
    """Bad sweep files fail with a message naming the entry, before any run starts."""
    cases = [
        ({"colour": "red"}, "colour"),
        ({"task": "nope"}, "registered tasks"),
        ({"seeds": []}, "seeds"),
        ({"seeds": [1, 1]}, "repeats"),
        ({"variants": {"a": ["--agent.seed", "4"]}}, "--agent.seed"),
        ({"variants": {"a_seed1": []}}, "a_seed1"),
        ({"variants": {"bad": ["--agent.no-such-field", "1"]}}, "run bad_seed3"),
        ({"variants": {"bad": ["--agent.max-iterations", "0"]}}, "do not parse"),
        ({"devices": ["cpu", "cpu"], "base": ["--device", "cpu"]}, "--device"),
    ]
    for changes, needle in cases:
        with pytest.raises(SystemExit) as err:
            sweep.main([str(_sweep_file(tmp_path, **changes))])
        assert needle in str(err.value.code), (changes, err.value.code)
    assert not (tmp_path / "logs").exists()
    with pytest.raises(SystemExit, match="does not exist"):
        sweep.main([str(tmp_path / "missing.yaml")])
    with pytest.raises(SystemExit, match="does not exist"):
        sweep.main(["aggregate", str(tmp_path / "missing")])


def test_sweep_dry_run_changes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--dry-run prints the train command of every run and creates no directory."""
    result = sweep.main([str(_sweep_file(tmp_path, seeds=[1, 2])), "--dry-run"])
    assert result["runs"] == dict.fromkeys(("mixing_seed1", "mixing_seed2", "no_mixing_seed1", "no_mixing_seed2"),
                                           "dry run")
    out = capsys.readouterr().out
    assert "--agent.algorithm.no-mixing --agent.seed 2 --run-dir" in out
    assert not (tmp_path / "logs").exists()


def test_sweep_console_paths_relative_to_working_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The console names paths under the working directory relative to it; others and flags as given."""
    monkeypatch.chdir(tmp_path)
    assert sweep.shown(tmp_path / "logs" / "sweeps" / "s" / "a_seed1") == "logs/sweeps/s/a_seed1"
    assert sweep.shown(str(tmp_path)) == str(tmp_path)  # the working directory itself stays absolute
    assert sweep.shown("/elsewhere/run") == "/elsewhere/run"
    assert sweep.shown("--agent.seed") == "--agent.seed"


def test_training_time_by_hand() -> None:
    """Iterations of 100 env steps at 50 and 200 samples/s take 2 s and 0.5 s; a missing rate counts nothing."""
    from legged_manip.sweep_report import training_wall_s

    series = {"iteration": [0.0, 1.0, 2.0], "env_steps": [100.0, 200.0, 300.0],
              "samples_per_s": [50.0, 200.0, float("nan")]}
    assert training_wall_s(series) == pytest.approx(2.5)
    assert math.isnan(training_wall_s({}))  # no data


def test_aggregate_statistics(tmp_path: Path) -> None:
    """Mean and sample std over seeds of the last iteration; a resumed run's repeated iterations count once."""
    columns = train.MetricsWriter.COLUMNS
    sweep_dir = tmp_path / "s"
    values = {("a", 1): [3.0, 2.0], ("a", 2): [5.0, 4.0], ("b", 1): [7.0, 6.0]}
    for (variant, seed), series in values.items():
        run = sweep_dir / f"{variant}_seed{seed}"
        run.mkdir(parents=True)
        rows = [{"iteration": it, "env_steps": 10 * (it + 1), "episode_vel_error": v, "episode_ee_error": v / 10}
                for it, v in enumerate(series)]
        if (variant, seed) == ("a", 2):  # a resume repeated iteration 1: the last row wins
            rows.insert(1, {"iteration": 1, "env_steps": 20, "episode_vel_error": 100.0, "episode_ee_error": 100.0})
        rows[-1]["ee_error_cm"] = ""
        with open(run / "metrics.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            writer.writerows(rows)
    (sweep_dir / "notes").mkdir()  # not a run directory: ignored
    result = sweep.main(["aggregate", str(sweep_dir), "--spread", "std"])
    a = result["variants"]["a"]["episode_vel_error"]
    assert a["mean"] == pytest.approx(3.0) and a["std"] == pytest.approx(2.0 ** 0.5) and a["n"] == 2
    b = result["variants"]["b"]["episode_vel_error"]
    assert b == {"mean": pytest.approx(6.0), "std": 0.0, "n": 1}
    assert list(result["variants"]) == ["a", "b"]
    table = (sweep_dir / "summary.md").read_text()
    assert "| a | 2 | 1 | 20 | 3.00 ± 1.41 |" in table and "| b | 1 | 1 | 20 | 6.00 |" in table
    assert result["png"].is_file() and result["svg"].is_file()


def test_aggregate_publish_copies_the_report_and_the_runs_metrics_without_checkpoints(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "s"
    run = sweep_dir / "a_seed1"
    (run / "params").mkdir(parents=True)
    with open(run / "metrics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=train.MetricsWriter.COLUMNS)
        writer.writeheader()
        writer.writerow({"iteration": 0, "env_steps": 10, "episode_vel_error": 1.0, "episode_ee_error": 0.1})
    (run / "params" / "env.yaml").write_text("sim: {}\n")
    (run / "model_0.pt").write_bytes(b"checkpoint")
    target = tmp_path / "resources" / "results" / "s"
    (target / "a_seed1").mkdir(parents=True)
    (target / "a_seed1" / "stale.csv").write_text("from an earlier publish")
    result = sweep.main(["aggregate", str(sweep_dir), "--publish", str(target)])
    assert sorted(str(p.relative_to(target)) for p in target.rglob("*") if p.is_file()) == [
        "a_seed1/metrics.csv", "a_seed1/params/env.yaml", "curves.png", "curves.svg", "summary.md"]
    assert len(result["published"]) == 5
    assert (target / "a_seed1" / "metrics.csv").read_text() == (run / "metrics.csv").read_text()


def test_train_resume_takes_allowed_overrides_and_refuses_the_rest(trained_run: Path, tmp_path: Path) -> None:
    """``--resume RUN --agent.max-iterations N`` extends the run and records it; other fields are refused by name."""
    run = tmp_path / trained_run.name
    shutil.copytree(trained_run, run)
    with pytest.raises(SystemExit) as err:
        train.main(["--resume", str(run), "--env.rewards.terms.survive.weight", "0.5"])
    assert "--env.rewards.terms" in str(err.value.code) and "--agent.max-iterations" in str(err.value.code)
    assert not (run / "params" / "resumes.yaml").exists()  # nothing was written

    assert train.main(["--resume", str(run), "--agent.max-iterations", "3"]) == run
    assert [int(r["iteration"]) for r in _rows(run / "metrics.csv")] == [0, 1, 2]
    assert runs.load_run_args(run).agent.max_iterations == 3  # a later resume keeps it
    entries = yaml.safe_load((run / "params" / "resumes.yaml").read_text())
    assert entries[-1]["changes"] == {"agent.max_iterations": [2, 3]}
    assert runs.read_sessions(run)[-1]["command"] == \
        f"python -m legged_manip.train --resume {run} --agent.max-iterations 3"  # the resume is a session of its own


def test_resume_with_adaptation_interval_1_fits_phi_alone(trained_run: Path, tmp_path: Path) -> None:
    """RMA's second phase: resumed with H = 1 every iteration fits phi; the policy, mu and the critic stay as
    they were, the observation normalisers included."""
    import torch

    run = tmp_path / trained_run.name
    shutil.copytree(trained_run, run)
    assert train.main(["--resume", str(run), "--agent.algorithm.adaptation-interval", "1",
                       "--agent.max-iterations", "4"]) == run
    before = torch.load(run / "model_1.pt", map_location="cpu", weights_only=False)
    after = torch.load(run / "model_3.pt", map_location="cpu", weights_only=False)
    actor0, actor1 = before["actor_state_dict"], after["actor_state_dict"]
    phi = [k for k in actor0 if k.startswith("adaptation_module.")]
    assert phi and len(phi) < len(actor0)
    assert any(not torch.equal(actor0[k], actor1[k]) for k in phi)  # phi was fitted
    for k in actor0:
        if k not in phi:
            assert torch.equal(actor0[k], actor1[k]), k  # the policy, its std, mu and the normaliser did not move
    for k, v in before["critic_state_dict"].items():
        assert torch.equal(v, after["critic_state_dict"][k]), k
    rows = _rows(run / "metrics.csv")
    assert [float(r["adaptation_phase"]) for r in rows[2:]] == [1.0, 1.0]
    entries = yaml.safe_load((run / "params" / "resumes.yaml").read_text())
    assert entries[-1]["changes"]["agent.algorithm.adaptation_interval"][1] == 1


def test_unavailable_device_fails_before_a_run_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``--device cuda:0`` without CUDA is a one-line error, and no run directory is left behind."""
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(SystemExit) as err:
        train.main(["widow_go1", "--device", "cuda:0", "--logs-dir", str(tmp_path)])
    assert "--device" in str(err.value.code) and "CUDA is not available" in str(err.value.code)
    assert not any(tmp_path.rglob("*"))


def test_truncated_checkpoint_is_named_with_the_newest_readable(trained_run: Path, tmp_path: Path) -> None:
    """A broken newest checkpoint gives an error naming it and the newest readable one, before any env is built."""
    run = tmp_path / trained_run.name
    shutil.copytree(trained_run, run)
    newest = runs.latest_checkpoint(run)
    newest.write_bytes(newest.read_bytes()[:1000])
    with pytest.raises(SystemExit) as err:
        train.main(["--resume", str(run)])
    assert newest.name in str(err.value.code) and "model_0.pt" in str(err.value.code)


def test_run_from_another_checkout_uses_this_robot_file(trained_run: Path, tmp_path: Path) -> None:
    """A run directory copied from another checkout (e.g. a shipped policy) finds this checkout's robot file."""
    run = tmp_path / trained_run.name
    shutil.copytree(trained_run, run)
    args = runs.load_run_args(run)
    # The record names a file that is not on this machine
    env_yaml = run / "params" / "env.yaml"
    record = yaml.safe_load(env_yaml.read_text())
    record["sim"]["urdf_path"] = "/elsewhere/repo/resources/robots/widow_go1/widow_go1.urdf"
    env_yaml.write_text(yaml.safe_dump(record, sort_keys=False))
    assert runs.load_run_args(run).env.sim.urdf_path == args.env.sim.resolved_urdf_path  # this checkout's file


def test_train_console_is_one_line_per_iteration(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """By default: no rsl-rl block and no model printout (it goes to model.txt), one line per iteration counted
    like metrics.csv and the checkpoints, and a closing summary with the play and resume commands."""
    run = train.main(["widow_go1", *TINY, "--agent.max-iterations", "2", "--logs-dir", str(tmp_path), "--no-plot"])
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if line.startswith("[it ")]
    assert [line.split("]")[0] for line in lines] == ["[it 1 of 2", "[it 2 of 2"]
    # The first iteration's time includes first-use compiles: no ETA from it, one from the second on
    assert lines[0].endswith("ETA from the next iteration") and lines[1].endswith("ETA 0 s")
    assert "Learning iteration" not in out and "Actor Model" not in out
    assert "Actor Model" in (run / "model.txt").read_text()
    assert f"play:   python -m legged_manip.play {run}" in out and f"--resume {run}" in out
    assert len(out.splitlines()) < 20


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_play_renders_a_video_offscreen(trained_run: Path, tmp_path: Path, suffix: str) -> None:
    """``--video`` renders world 0 without a display: a GIF always, an MP4 with the ffmpeg of imageio-ffmpeg."""
    video = tmp_path / f"replay{suffix}"
    result = play.main([str(trained_run), "--episodes", "1", "--episode-length-s", "0.2", "--max-steps", "12",
                        "--out", str(tmp_path / "replay.rrd"), "--video", str(video), "--video-every", "2"])
    assert result["video"] == str(video)
    head = video.read_bytes()[:12]
    assert head.startswith(b"GIF8") if suffix == ".gif" else head[4:8] == b"ftyp"


def test_play_video_errors_before_the_sim(no_sim: None, trained_run: Path, tmp_path: Path) -> None:
    """A video file type that cannot be written is refused by name before anything is built."""
    with pytest.raises(SystemExit) as err:
        play.main([str(trained_run), "--video", str(tmp_path / "replay.avi")])
    assert "--video" in str(err.value.code) and ".mp4" in str(err.value.code)


def test_sweep_on_missing_devices(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A GPU sweep on a machine without CUDA: --dry-run warns and prints the plan; a real run stops at once."""
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    path = _sweep_file(tmp_path, devices=["cuda:0", "cuda:1"], base=[*TINY, "--agent.max-iterations", 1])  # Newton
    result = sweep.main([str(path), "--dry-run"])
    assert set(result["runs"].values()) == {"dry run"}
    out = capsys.readouterr().out
    assert "warning: --device: 'cuda:0'" in out and "warning: --device: 'cuda:1'" in out
    with pytest.raises(SystemExit) as err:
        sweep.main([str(path)])
    assert "CUDA is not available" in str(err.value.code)
    assert not (tmp_path / "logs").exists()


def test_play_summary_table_names_the_time_out_share() -> None:
    """The mean row's last column is the share of episodes that timed out, named, not a bare percentage."""
    from legged_manip.play import summary_table

    def result(episode: int, timed_out: bool) -> dict:
        return {"episode": episode, "env": 0, "vel_error": 1.0, "ee_error_cm": 10.0, "ee_error_sum": 5.0,
                "steps": 1000 if timed_out else 500, "max_steps": 1000, "survival": 1.0 if timed_out else 0.5,
                "timed_out": timed_out}

    lines = summary_table([result(0, True), result(1, False)]).splitlines()
    assert lines[2].rstrip().endswith("time-out") and lines[3].rstrip().endswith("terminated")
    assert lines[-1].rstrip().endswith("50% t-out") and " 750 " in lines[-1] and "75%" in lines[-1]


# ------------------------------------------------------------------------------------------------------------------
# one owner of the run-directory format, play on tyro, presets with the tasks
# ------------------------------------------------------------------------------------------------------------------
def test_run_directory_module_is_the_one_reader(trained_run: Path, tmp_path: Path) -> None:
    """``legged_manip.runs`` finds checkpoints (newest, by iteration, readable), reads metrics and the args; the
    workflows use its functions rather than copies of them."""
    assert [p.name for p in runs.checkpoints(trained_run)] == ["model_0.pt", "model_1.pt"]
    assert runs.checkpoint_path(trained_run, None).name == "model_1.pt"
    assert runs.checkpoint_path(trained_run, 0).name == "model_0.pt"
    with pytest.raises(FileNotFoundError, match=r"no model_7.pt .*checkpoints there: \[0, 1\]"):
        runs.checkpoint_path(trained_run, 7)
    assert runs.last_iteration(trained_run) == 1 and runs.last_iteration(tmp_path) is None
    metrics = runs.read_metrics(trained_run)
    assert metrics["iteration"] == [0.0, 1.0] and tuple(metrics) == train.MetricsWriter.COLUMNS
    assert metrics["env_steps"] == runs.read_metrics(trained_run / runs.METRICS_FILE)["env_steps"] == [32.0, 64.0]
    assert runs.is_run_dir(trained_run) and not runs.is_run_dir(tmp_path)
    assert runs.has_checkpoint(trained_run) and not runs.has_checkpoint(tmp_path)
    for module in (train, play, sweep):
        for name in ("latest_checkpoint", "load_run_args", "readable_checkpoint", "checkpoint_path", "last_iteration"):
            if hasattr(module, name):
                assert getattr(module, name) is getattr(runs, name), (module.__name__, name)
    made = runs.new_run_dir(tmp_path / "logs", "widow_go1", "x")
    again = runs.new_run_dir(tmp_path / "logs", "widow_go1", "x")
    assert made != again and made.name.endswith("_x") and (made / "params").is_dir() and (made / "git").is_dir()


def test_the_shipped_policy_loads_from_its_yaml_record() -> None:
    """The shipped folder's configs are its ``params/*.yaml``; no pickle is left in ``resources/``."""
    from legged_manip import RESOURCES_DIR

    shipped = runs.load_run_args(RESOURCES_DIR / "policies" / "widow_go1")
    assert isinstance(shipped, train.TrainArgs) and Path(shipped.env.sim.urdf_path).is_file()
    assert (shipped.task, shipped.preset, shipped.env.sim.num_envs) == ("widow_go1", "cpu-mujoco", 256)
    assert not list(RESOURCES_DIR.rglob("*.pkl"))


@pytest.mark.parametrize("task", ["widow_go1", "widow_go1_release"])
@pytest.mark.parametrize("preset", ["cpu", "paper"])
def test_the_yaml_record_gives_back_the_same_args(tmp_path: Path, task: str, preset: str) -> None:
    """Written and read back, a run's record is the same ``TrainArgs``, every field; the CUDA-graph request survives
    a CPU run's record (whose ``env.yaml`` shows the graph off)."""
    from legged_manip.tasks.presets import preset_cfgs

    env, agent = preset_cfgs(task, preset)
    env = env.replace(sim=dataclasses.replace(env.sim, device="cpu", use_cuda_graph=True))
    args = train.TrainArgs(task=task, preset=preset, device="cpu", env=env, agent=agent, run_dir=str(tmp_path))
    (tmp_path / "params").mkdir()
    runs.write_configs(tmp_path, args)
    recorded = yaml.safe_load((tmp_path / "params" / "env.yaml").read_text())["sim"]
    assert recorded["use_cuda_graph"] is False
    # the robot's physics as it ran: no null gain, armature or opening, the robot file named
    assert all(v is not None for v in recorded["pd"].values())
    assert recorded["urdf_path"] == "resources/robots/widow_go1/widow_go1.urdf"  # relative to the repository
    assert recorded["pd"]["leg_kp"] == env.sim.resolved_pd.leg_kp
    sim = dataclasses.replace(env.sim, pd=env.sim.resolved_pd, urdf_path=env.sim.resolved_urdf_path)
    assert runs.load_run_args(tmp_path) == dataclasses.replace(args, env=env.replace(sim=sim))
    assert yaml.safe_load((tmp_path / "params" / "rsl_rl.yaml").read_text()) == yaml.safe_load(
        yaml.safe_dump(plain(agent.to_rsl_rl_dict())))


def test_a_record_with_null_robot_values_still_loads_and_says_so(capsys: pytest.CaptureFixture[str]) -> None:
    """The shipped CPU policy was recorded with null gains and no robot file: it loads with the robot description's
    values of this checkout, and one line says which fields those are."""
    from legged_manip import RESOURCES_DIR

    folder = RESOURCES_DIR / "policies" / "widow_go1_cpu"
    assert yaml.safe_load((folder / "params" / "env.yaml").read_text())["sim"]["pd"]["leg_kp"] is None
    args = runs.load_run_args(folder)
    err = capsys.readouterr().err
    assert "sim.pd.leg_kp" in err and "sim.urdf_path" in err and "robot description's values" in err
    assert args.env.sim.resolved_pd.leg_kp == args.env.sim.description.leg_kp


def test_run_records_name_repository_paths_relative_to_it(tmp_path: Path) -> None:
    """A path inside the repository is recorded relative to its root, one outside it (a tmp_path) as it is; the
    command of a session likewise; a record reads back the same from any working directory."""
    from legged_manip import LOGS_DIR, REPO_ROOT
    from legged_manip.tasks.presets import preset_cfgs

    env, agent = preset_cfgs("widow_go1", "cpu")
    outside = tmp_path / "elsewhere" / "model_1.pt"
    args = train.TrainArgs(env=env, agent=agent, run_dir=str(tmp_path), logs_dir=str(LOGS_DIR),
                           init_from=str(outside))
    (tmp_path / "params").mkdir()
    runs.write_configs(tmp_path, args)
    top = yaml.safe_load((tmp_path / "params" / "train.yaml").read_text())
    assert (top["logs_dir"], top["run_dir"], top["init_from"]) == ("logs", str(tmp_path), str(outside))
    sim = yaml.safe_load((tmp_path / "params" / "env.yaml").read_text())["sim"]
    assert sim["urdf_path"] == "resources/robots/widow_go1/widow_go1.urdf"
    assert not any(str(REPO_ROOT) in f.read_text() for f in (tmp_path / "params").glob("*.yaml"))

    run = str(LOGS_DIR / "sweeps" / "x" / "a_seed1")
    entry = runs.record_session(tmp_path, ["--resume", run, f"--run-dir={run}", "--logs-dir", str(tmp_path)], "cpu")
    assert entry["command"] == ("python -m legged_manip.train --resume logs/sweeps/x/a_seed1 "
                                f"--run-dir=logs/sweeps/x/a_seed1 --logs-dir {tmp_path}")
    assert runs.read_sessions(tmp_path)[-1]["command"] == entry["command"]

    sweep.write_done(tmp_path, ["--resume", run], 10, 1.0)
    assert json.loads((tmp_path / sweep.DONE_FILE).read_text())["argv"] == ["--resume", "logs/sweeps/x/a_seed1"]


def test_old_absolute_and_new_relative_records_read_back_the_same(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A record of the old form (absolute paths into the repository) and one of the new (relative to it) give the same
    resolved paths, from any working directory."""
    from legged_manip import LOGS_DIR, REPO_ROOT
    from legged_manip.tasks.presets import preset_cfgs

    env, agent = preset_cfgs("widow_go1", "cpu")
    init = LOGS_DIR / "widow_go1" / "run" / "model_3.pt"
    new, old = tmp_path / "new", tmp_path / "old"
    for folder in (new, old):
        (folder / "params").mkdir(parents=True)
        runs.write_configs(folder, train.TrainArgs(env=env, agent=agent, run_dir=str(folder), init_from=str(init)))
    train_yaml, env_yaml = old / "params" / "train.yaml", old / "params" / "env.yaml"
    top, record = yaml.safe_load(train_yaml.read_text()), yaml.safe_load(env_yaml.read_text())
    assert (top["logs_dir"], top["init_from"]) == ("logs", "logs/widow_go1/run/model_3.pt")
    top.update(logs_dir=str(LOGS_DIR), init_from=str(init))
    record["sim"]["urdf_path"] = str(REPO_ROOT / record["sim"]["urdf_path"])
    train_yaml.write_text(yaml.safe_dump(top, sort_keys=False))
    env_yaml.write_text(yaml.safe_dump(record, sort_keys=False))

    monkeypatch.chdir(tmp_path)  # not the repository root
    read_new, read_old = runs.load_run_args(new), runs.load_run_args(old)
    for args in (read_new, read_old):
        assert args.logs_dir == str(LOGS_DIR) and args.init_from == str(init)
        assert Path(args.env.sim.urdf_path).is_absolute() and Path(args.env.sim.urdf_path).is_file()
    assert read_new == dataclasses.replace(read_old, run_dir=str(new))
    assert runs.recorded_path("logs") == runs.recorded_path(str(LOGS_DIR)) == str(LOGS_DIR)
    assert runs.recorded_path(str(tmp_path)) == str(tmp_path) and runs.recorded_path("") == ""
    assert runs.portable_path(LOGS_DIR) == "logs" and runs.portable_path(tmp_path) == str(tmp_path)


def test_a_record_with_an_unknown_field_or_an_old_pickle_is_refused(tmp_path: Path) -> None:
    """A field the configs do not have is named; a run of an older version (a pickle only) gets a clear message."""
    from legged_manip.tasks.presets import preset_cfgs

    env, agent = preset_cfgs("widow_go1", "cpu")
    (tmp_path / "params").mkdir()
    runs.write_configs(tmp_path, train.TrainArgs(env=env, agent=agent))
    env_yaml = tmp_path / "params" / "env.yaml"
    record = yaml.safe_load(env_yaml.read_text())
    record["sim"]["terrain"]["roughness"] = 1.0
    env_yaml.write_text(yaml.safe_dump(record))
    with pytest.raises(ConfigError, match=r"env\.yaml: sim\.terrain: TerrainCfg has no field 'roughness'"):
        runs.load_run_args(tmp_path)
    old = tmp_path / "old"
    (old / "params").mkdir(parents=True)
    (old / "params" / "train_args.pkl").write_bytes(b"")
    with pytest.raises(ConfigError, match=r"older version.*train_args\.pkl"):
        runs.load_run_args(old)


def test_play_flags_parse_with_tyro(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Play's command line is tyro over ``PlayArgs``: the run directory is positional, the flags keep their
    spelling, and an unknown flag fails with status 2 naming it."""
    from legged_manip import RESOURCES_DIR

    shipped = str(RESOURCES_DIR / "policies" / "widow_go1")
    args = play.parse_args([shipped, "--checkpoint", "400", "--episodes", "3", "--num-envs", "2", "--out",
                            str(tmp_path / "r.rrd"), "--device", "cpu", "--episode-length-s", "5", "--max-steps", "9",
                            "--record-envs", "1", "--trail", "7", "--seed", "4", "--video", str(tmp_path / "v.gif"),
                            "--video-every", "3", "--mode", "tags", "--tag-noise", "0.01", "--tag-latency", "0.1",
                            "--two-tags", "--spawn"])
    assert args == play.PlayArgs(run_dir=shipped, checkpoint=400, episodes=3, num_envs=2, out=str(tmp_path / "r.rrd"),
                                 device="cpu", episode_length_s=5.0, max_steps=9, record_envs=1, trail=7, seed=4,
                                 video=str(tmp_path / "v.gif"), video_every=3, mode="tags", tag_noise=0.01,
                                 tag_latency=0.1, two_tags=True, spawn=True)
    onnx = str(RESOURCES_DIR / "policies" / "widow_go1" / "exported" / "policy.onnx")
    exported = play.parse_args(["--policy", onnx, "--task", "widow_go1"])
    assert (exported.run_dir, exported.policy, exported.task, exported.checkpoint) == ("", onnx, "widow_go1", None)
    with pytest.raises(SystemExit) as err:
        play.main([shipped, "--no-such-flag", "1"])
    assert err.value.code == 2 and "--no-such-flag" in capsys.readouterr().err


def test_presets_live_with_the_tasks() -> None:
    """``--preset`` sizes come from ``legged_manip.tasks.presets``; train re-exports its function."""
    from legged_manip.tasks import presets

    assert train.preset_cfgs is presets.preset_cfgs and presets.PRESETS == ("cpu", "paper", "cpu-mujoco")
    env, agent = presets.preset_cfgs("widow_go1", "cpu")
    assert (env.sim.num_envs, agent.num_steps_per_env, agent.max_iterations, agent.save_interval) == (16, 24, 80, 20)
    assert (agent.algorithm.adaptation_interval, agent.algorithm.num_mini_batches) == (5, 2)
    env, agent = presets.preset_cfgs("widow_go1_release", "paper")
    assert (env.sim.num_envs, env.sim.device, agent.num_steps_per_env, agent.max_iterations) == (5000, "cuda:0", 40,
                                                                                                 10_000)
    env, agent = presets.preset_cfgs("widow_go1", "cpu-mujoco")
    assert (env.sim.backend, env.sim.device, env.sim.terrain.kind, env.sim.num_envs) == ("mujoco", "cpu", "flat", 256)
    assert (agent.num_steps_per_env, agent.max_iterations, agent.algorithm.advantage_normalization) == (
        40, 3000, "per_stream")
    assert (agent.algorithm.schedule, agent.algorithm.desired_kl, agent.algorithm.learning_rate) == (
        "adaptive", 0.01, 1e-3)
    assert env.rewards.positive_streams == ("loco",)  # the reference streams made this preset's policy fall
    with pytest.raises(ConfigError, match="preset: 'gpu'"):
        presets.preset_cfgs("widow_go1", "gpu")


def test_diagnose_set_reaches_fields_and_reward_entries() -> None:
    """``diagnose --set`` sets a nested field and a reward term's weight inside the ``terms`` dict; a typo is named."""
    from confcheck import ConfigError
    from legged_manip.diagnose import _apply_override
    from legged_manip.tasks.registry import get_task

    cfg = get_task("widow_go1").env_cfg_factory(num_envs=2, device="cpu")
    out = _apply_override(cfg, "termination.base_height", "0.25")
    assert out.termination.base_height == 0.25 and cfg.termination.base_height != 0.25
    out = _apply_override(cfg, "rewards.terms.survive.weight", "0.5")
    assert out.rewards.terms["survive"].weight == 0.5 and cfg.rewards.terms["survive"].weight == 0.2
    assert list(out.rewards.terms) == list(cfg.rewards.terms)  # order (of evaluation and logging) kept
    with pytest.raises(ConfigError, match="no entry 'surviv'"):
        _apply_override(cfg, "rewards.terms.surviv.weight", "0.5")


@pytest.mark.parametrize("name", ["advantage_mixing", "walking", "walking_tracking", "advantage_mixing_cpu",
                                  "roa_rma_expert_cpu"])
def test_shipped_sweep_files_parse(name: str, no_sim: None) -> None:
    """The sweep files in ``sweeps/`` load and every run's train command line parses (nothing is built); the CPU
    sweeps train two runs at once on the CPU."""
    cfg = sweep.load_sweep(Path(__file__).resolve().parents[1] / "sweeps" / f"{name}.yaml")
    iterations = sweep.check_runs(cfg, dry_run=True)
    assert set(iterations) == {run.name for run in cfg.runs()}
    # the walking comparisons' arms and the CPU sweeps; else the paper preset's
    expected = {"walking": 300, "walking_tracking": 1500}.get(name, 1000 if name.endswith("_cpu") else 10_000)
    assert all(n == expected for n in iterations.values())
    if name.endswith("_cpu"):
        assert cfg.devices == ["cpu", "cpu"]


# ------------------------------------------------------------------------------------------------------------------
# play and export: outputs of the shipped policy, quiet consoles
# ------------------------------------------------------------------------------------------------------------------
MODEL_PRINTOUT = ("Actor Model", "Critic Model", "MLP", "Resolved observation sets")
"""Lines of rsl-rl's printout of the networks (the runner's constructor prints them)."""


def test_play_of_the_shipped_policy_writes_under_logs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A few steps of the shipped policy: its folder stays as committed, the recording goes under
    ``<logs-dir>/evaluations/`` (an explicit ``--video`` path is kept), the console has no model printout."""
    from legged_manip import RESOURCES_DIR

    before = runs.git(["status", "--porcelain", "resources/"])
    video = tmp_path / "clip.gif"
    result = play.main([str(RESOURCES_DIR / "policies" / "widow_go1"), "--episode-length-s", "0.1", "--max-steps",
                        "3", "--record-envs", "1", "--logs-dir", str(tmp_path / "logs"), "--video", str(video)])
    expected = tmp_path / "logs" / "evaluations" / "resources" / "policies" / "widow_go1" / "play_model_599.rrd"
    assert Path(result["recording"]) == expected and expected.stat().st_size > 0
    assert result["video"] == str(video) and video.is_file()
    assert runs.git(["status", "--porcelain", "resources/"]) == before  # empty in a clean checkout
    console = capsys.readouterr().out
    assert f"recording: {expected}" in console
    for needle in MODEL_PRINTOUT:
        assert needle not in console, needle


def test_export_console_is_quiet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Export prints the files it wrote and no model printout; ``--verbose`` shows it."""
    from legged_manip import RESOURCES_DIR, export

    shipped = str(RESOURCES_DIR / "policies" / "widow_go1")
    (written,) = export.main([shipped, "--out", str(tmp_path)])
    assert written == tmp_path / "policy.onnx" and written.is_file()
    console = capsys.readouterr().out
    assert f"wrote {written}" in console
    for needle in MODEL_PRINTOUT:
        assert needle not in console, needle
    export.main([shipped, "--out", str(tmp_path / "verbose"), "--verbose"])
    assert "Actor Model" in capsys.readouterr().out


def test_train_task_flag_and_device_messages(no_sim: None) -> None:
    """``--task NAME`` works as the positional task (``--help`` lists it); a bad ``--device`` is named as typed."""
    args = train.parse_args(["--task", "widow_go1", "--agent.max-iterations", "3"], devices=False)
    assert isinstance(args, train.TrainArgs) and (args.task, args.agent.max_iterations) == ("widow_go1", 3)
    with pytest.raises(ConfigError, match=r"^--device: 'banana' is not a Warp device"):
        train.parse_args(["widow_go1", "--device", "banana"])


@pytest.mark.parametrize("argv, message", [
    (["legged_manip.train", "widow_go1", "--agent.max-iterations", "-5"], "--agent.max-iterations"),
    (["legged_manip.train", "no_such_task"], "no_such_task"),
    (["legged_manip.sweep", "no/such/sweep.yaml"], "does not exist"),
    (["legged_manip.play", "no/such/run"], "does not exist"),
    (["legged_manip.evaluate", "commands", "no/such/run"], "does not exist"),
    (["legged_manip.export", "no/such/run"], "does not exist"),
])
def test_usage_errors_exit_2_with_the_message_on_stderr(argv: list[str], message: str, tmp_path: Path) -> None:
    """The exit-status rule of ``legged_manip.cli``: a usage or config error exits 2, its message on stderr."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", *argv], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    assert message in done.stderr


def test_run_main_statuses() -> None:
    """run_main: a failed run exits 1, a usage error 2, an integer status passes through, an unhandled Ctrl-C 130;
    messages go to stderr."""
    from legged_manip.cli import RunFailed, run_main

    def failing(kind: str) -> None:
        if kind == "run":
            raise RunFailed("only 1/10 steps got a fresh action")
        if kind == "usage":
            raise SystemExit("error: --seconds: -1 is outside (0, 3600]")
        if kind == "ctrl-c":
            raise KeyboardInterrupt
        raise SystemExit(143)

    for kind, status in (("run", 1), ("usage", 2), ("signal", 143), ("ctrl-c", 130)):
        with pytest.raises(SystemExit) as err:
            run_main(failing, kind)
        assert err.value.code == status


def test_bad_train_flag_in_a_sweep_points_to_train_help(tmp_path: Path) -> None:
    """tyro's message for a bad override names the train command, not the sweep's."""
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text('name: bad\ntask: widow_go1\nvariants:\n  a: ["--agent.no-such-flag", "1"]\n')
    done = subprocess.run([sys.executable, "-m", "legged_manip.sweep", str(bad), "--dry-run"], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2
    assert "python -m legged_manip.train widow_go1 --help" in done.stdout + done.stderr
    assert "do not parse" in done.stderr


def test_export_of_a_checkout_folder_leaves_it_alone() -> None:
    """Exporting the shipped policy without --out writes under logs/evaluations/, not over its committed ONNX."""
    import shutil

    from legged_manip import LOGS_DIR, RESOURCES_DIR, export
    from legged_manip.runs import EVALUATIONS_DIR

    shipped = RESOURCES_DIR / "policies" / "widow_go1"
    committed = (shipped / "exported" / "policy.onnx").read_bytes()
    expected = LOGS_DIR / EVALUATIONS_DIR / "resources" / "policies" / "widow_go1" / "exported"
    try:
        (written,) = export.export_run(shipped)
        assert written == expected / "policy.onnx" and written.is_file()
        assert (shipped / "exported" / "policy.onnx").read_bytes() == committed
    finally:
        shutil.rmtree(expected, ignore_errors=True)


def test_resumed_metrics_drop_the_rows_the_checkpoint_did_not_keep(tmp_path: Path) -> None:
    """A run resumed from an older checkpoint (iteration 4 of rows 0-7) trains iterations 5 on again: their rows are
    dropped when the writer opens the file, so every iteration appears once; a fresh file is left as it is."""
    path = tmp_path / "metrics.csv"
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=train.MetricsWriter.COLUMNS)
        writer.writeheader()
        for it in range(8):
            writer.writerow({"iteration": it, "env_steps": 10 * it})
    metrics = train.MetricsWriter(path, num_envs=2, steps_per_env=5, max_iterations=20, first_iteration=5)
    metrics.close()
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == [0, 1, 2, 3, 4]
    assert tuple(rows[0]) == train.MetricsWriter.COLUMNS


def test_init_from_starts_a_new_run_from_the_checkpoints_networks(trained_run: Path, tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """--init-from loads the actor and critic of a checkpoint (a file or a run directory's newest) into a new run
    whose counters start at 0; missing checkpoints and networks of other shapes fail with the field's name."""
    import torch

    source = torch.load(runs.latest_checkpoint(trained_run), weights_only=False, map_location="cpu")
    seen: dict[str, dict] = {}
    real_init = train.init_networks

    def recording_init(runner, path, device, critic=True, **kwargs):
        added = real_init(runner, path, device, critic=critic, **kwargs)
        seen["actor"] = {k: v.clone() for k, v in runner.alg._raw_actor.state_dict().items()}
        seen["critic"] = {k: v.clone() for k, v in runner.alg._raw_critic.state_dict().items()}
        seen["updates"] = {"num_updates": runner.alg.num_updates, "iteration": runner.current_learning_iteration}
        return added

    monkeypatch.setattr(train, "init_networks", recording_init)
    run = train.main(["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
                      "--run-dir", str(tmp_path / "fine_tune")])
    for key, value in source["actor_state_dict"].items():
        assert torch.equal(seen["actor"][key], value), key
    for key, value in source["critic_state_dict"].items():
        assert torch.equal(seen["critic"][key], value), key
    assert seen["updates"]["num_updates"] == 0 and not seen["updates"]["iteration"]
    assert [int(r["iteration"]) for r in _rows(run / "metrics.csv")] == [0]
    assert runs.load_run_args(run).init_from == str(trained_run)

    with pytest.raises(SystemExit) as err:  # nothing there: refused before a run directory is made
        train.main(["widow_go1", *TINY, "--init-from", str(tmp_path / "nothing"), "--run-dir", str(tmp_path / "a")])
    assert "init_from" in str(err.value.code) and not (tmp_path / "a").exists()
    with pytest.raises(SystemExit) as err:  # a wider actor than the checkpoint's
        train.main(["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
                    "--agent.actor.trunk-dims", "64", "--run-dir", str(tmp_path / "b")])
    assert "init_from" in str(err.value.code) and "does not fit" in str(err.value.code)


def test_init_from_a_run_without_a_curriculum_keeps_the_initial_levels(trained_run: Path, tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """A curriculum fine-tune of a run without a curriculum does not take that checkpoint's levels (all row 0) and
    says so."""
    train.main(["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
                "--env.sim.terrain.kind", "rough", "--env.sim.terrain.levels", "4", "--env.curriculum.enabled",
                "--env.curriculum.initial-max-level", "3", "--run-dir", str(tmp_path / "curriculum")])
    out = capsys.readouterr().out
    assert "holds none of a curriculum of this run's envs and rows; the envs start at the initial levels" in out
    assert "terrain levels from" not in out


def test_init_from_with_a_fresh_critic_of_another_input(trained_run: Path, tmp_path: Path) -> None:
    """A critic that also sees the base velocity (``--env.critic-base-velocity``) has another input width: the
    checkpoint's critic does not fit it, and ``--no-init-from-critic`` takes the actor alone."""
    import torch

    flags = ["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
             "--env.critic-base-velocity"]
    with pytest.raises(SystemExit) as err:
        train.main([*flags, "--run-dir", str(tmp_path / "a")])
    assert "init_from" in str(err.value.code) and "does not fit" in str(err.value.code)
    run = train.main([*flags, "--no-init-from-critic", "--run-dir", str(tmp_path / "b")])
    first = torch.load(runs.checkpoint_file(run, 0), weights_only=False, map_location="cpu")
    source = torch.load(runs.latest_checkpoint(trained_run), weights_only=False, map_location="cpu")
    widths = [v.shape[-1] for k, v in first["critic_state_dict"].items() if k.endswith("weight") and v.dim() == 2]
    source_widths = [v.shape[-1] for k, v in source["critic_state_dict"].items()
                     if k.endswith("weight") and v.dim() == 2]
    assert widths[0] == source_widths[0] + 3  # the critic's first layer reads 3 more inputs


def test_init_from_widens_the_critic_for_the_height_scan(trained_run: Path, tmp_path: Path) -> None:
    """``--env.critic-height-scan`` appends 35 inputs to the critic's: ``--init-from`` takes the checkpoint's critic
    with its first layer widened, the old columns kept and the new ones zero, so the widened critic values a state
    as the checkpoint's did; after the run's first update (its checkpoint 0) both are still within the few
    optimizer steps of where they started, far from a fresh layer's random weights."""
    import torch

    from legged_manip.envs.observations import HEIGHT_SCAN_DIM

    source = torch.load(runs.latest_checkpoint(trained_run), weights_only=False, map_location="cpu")
    old = source["critic_state_dict"][train.CRITIC_INPUT_WEIGHT]
    widened = {"critic_state_dict": {train.CRITIC_INPUT_WEIGHT: old.clone()}}
    current = {train.CRITIC_INPUT_WEIGHT: torch.ones(old.shape[0], old.shape[1] + HEIGHT_SCAN_DIM)}
    assert train.widen_critic_input(widened, current, HEIGHT_SCAN_DIM) == HEIGHT_SCAN_DIM
    weight = widened["critic_state_dict"][train.CRITIC_INPUT_WEIGHT]
    torch.testing.assert_close(weight[:, : old.shape[1]], old)
    assert torch.all(weight[:, old.shape[1]:] == 0.0)
    mismatched = {"critic_state_dict": {train.CRITIC_INPUT_WEIGHT: old.clone()}}
    assert train.widen_critic_input(mismatched, current, HEIGHT_SCAN_DIM - 3) == 0  # not a pure append: left as is
    assert mismatched["critic_state_dict"][train.CRITIC_INPUT_WEIGHT].shape == old.shape

    run = train.main(["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
                      "--env.critic-height-scan", "--run-dir", str(tmp_path / "scan")])
    first = torch.load(runs.checkpoint_file(run, 0), weights_only=False, map_location="cpu")
    assert first["critic_state_dict"][train.CRITIC_INPUT_WEIGHT].shape[1] == old.shape[1] + HEIGHT_SCAN_DIM
    weight = first["critic_state_dict"][train.CRITIC_INPUT_WEIGHT]
    fresh_bound = old.shape[1] ** -0.5  # a fresh layer's weights are uniform in [-bound, bound]
    assert float((weight[:, : old.shape[1]] - old).abs().max()) < 0.1 * fresh_bound
    assert float(weight[:, old.shape[1]:].abs().max()) < 0.1 * fresh_bound


def test_init_from_widens_the_actor_for_the_ee_error(trained_run: Path, tmp_path: Path) -> None:
    """``--env.policy-ee-error`` gives the actor 3 inputs more, after s_t and before the latent: ``--init-from``
    inserts zero columns there (the columns on both sides kept), the run's actor reads ``policy`` then ``ee_error``,
    and the exported policy takes the 78 values and acts in the env it was trained in; the actor's groups may not
    name the group without the env flag."""
    import torch

    from legged_manip import export
    from legged_manip.policies import load_policy

    old = torch.arange(12.0).reshape(2, 6)
    loaded = {"actor_state_dict": {train.ACTOR_INPUT_WEIGHT: old.clone()}}
    current = {train.ACTOR_INPUT_WEIGHT: torch.ones(2, 9)}
    assert train.widen_actor_input(loaded, current, ((4, 3),)) == 3
    torch.testing.assert_close(loaded["actor_state_dict"][train.ACTOR_INPUT_WEIGHT],
                               torch.tensor([[0.0, 1, 2, 3, 0, 0, 0, 4, 5], [6, 7, 8, 9, 0, 0, 0, 10, 11]]))
    assert train.widen_actor_input({"actor_state_dict": {train.ACTOR_INPUT_WEIGHT: old}}, current, ((4, 2),)) == 0

    source = torch.load(runs.latest_checkpoint(trained_run), weights_only=False, map_location="cpu")
    before = source["actor_state_dict"][train.ACTOR_INPUT_WEIGHT]
    run = train.main(["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
                      "--env.policy-ee-error", "--run-dir", str(tmp_path / "ee")])
    agent = yaml.safe_load((run / "params" / "agent.yaml").read_text())
    assert agent["obs_groups"]["actor"] == ["policy", "ee_error"]
    after = torch.load(runs.checkpoint_file(run, 0), weights_only=False, map_location="cpu")
    weight = after["actor_state_dict"][train.ACTOR_INPUT_WEIGHT]
    from legged_manip.envs.observations import obs_layouts
    from legged_manip.robot import widow_go1

    s_t = obs_layouts(widow_go1()).policy.dim
    assert weight.shape[1] == before.shape[1] + 3
    fresh_bound = before.shape[1] ** -0.5  # a fresh layer's weights are uniform in [-bound, bound]
    assert float((weight[:, :s_t] - before[:, :s_t]).abs().max()) < 0.1 * fresh_bound
    assert float((weight[:, s_t + 3:] - before[:, s_t:]).abs().max()) < 0.1 * fresh_bound
    assert float(weight[:, s_t:s_t + 3].abs().max()) < 0.1 * fresh_bound

    (onnx,) = export.export_run(run, out=tmp_path / "exported")
    args = runs.load_run_args(run)
    from legged_manip.tasks.registry import make_env

    env = make_env(dataclasses.replace(args.env, sim=dataclasses.replace(args.env.sim, num_envs=2)), task=args.task)
    policy, _ = load_policy(env, policy_file=str(onnx))
    checkpoint, _ = load_policy(env, run_dir=run, train_args=args)
    obs = env.get_observations()
    torch.testing.assert_close(policy(obs), checkpoint(obs), atol=1e-4, rtol=1e-4)
    env.close()

    plain = train.parse_args(["widow_go1", "--preset", "cpu"], devices=False)
    named = dataclasses.replace(plain.agent, obs_groups={**plain.agent.obs_groups, "actor": ("policy", "ee_error")})
    with pytest.raises(ConfigError, match="policy-ee-error"):
        train.with_actor_groups(named, plain.env)


def test_widen_actor_input_finds_the_groups_the_checkpoint_lacks() -> None:
    """Two optional groups after s_t (4 columns): 3 at column 4 and 2 at column 7 of this run's 11 (then 2 latent
    columns). A checkpoint of 6 columns lacks both; one of 8 (s_t, the 2-wide group, the latent) lacks the first,
    one of 9 the second: each gets zero columns where its missing groups sit. A difference no combination makes
    (a checkpoint of 10) or two combinations make (equal widths) leaves it as it is."""
    import torch

    current = {train.ACTOR_INPUT_WEIGHT: torch.ones(1, 11)}
    spans = ((4, 3), (7, 2))

    def widened(width: int) -> tuple[int, list[float]]:
        loaded = {"actor_state_dict": {train.ACTOR_INPUT_WEIGHT: torch.arange(1.0, width + 1).unsqueeze(0)}}
        added = train.widen_actor_input(loaded, current, spans)
        return added, loaded["actor_state_dict"][train.ACTOR_INPUT_WEIGHT][0].tolist()

    assert widened(6) == (5, [1, 2, 3, 4, 0, 0, 0, 0, 0, 5, 6])
    assert widened(8) == (3, [1, 2, 3, 4, 0, 0, 0, 5, 6, 7, 8])
    assert widened(9) == (2, [1, 2, 3, 4, 5, 6, 7, 0, 0, 8, 9])
    assert widened(10) == (0, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10])
    same = {"actor_state_dict": {train.ACTOR_INPUT_WEIGHT: torch.ones(1, 9)}}  # either 2-wide group could be missing
    assert train.widen_actor_input(same, {train.ACTOR_INPUT_WEIGHT: torch.ones(1, 11)}, ((4, 2), (6, 2))) == 0


def test_actor_groups_follow_the_env_flags() -> None:
    """The actor reads ``ee_error`` then ``height_scan`` after its groups when the env gives them, in that order
    whichever flag is on; naming ``height_scan`` without ``--env.policy-height-scan`` is refused by name."""
    plain = train.parse_args(["widow_go1", "--preset", "cpu"], devices=False)
    both = dataclasses.replace(plain.env, policy_ee_error=True, policy_height_scan=True)
    assert train.with_actor_groups(plain.agent, both).obs_groups["actor"] == ("policy", "ee_error", "height_scan")
    heights = dataclasses.replace(plain.env, policy_height_scan=True)
    assert train.with_actor_groups(plain.agent, heights).obs_groups["actor"] == ("policy", "height_scan")
    assert train.with_actor_groups(plain.agent, plain.env) is plain.agent
    named = dataclasses.replace(plain.agent, obs_groups={**plain.agent.obs_groups, "actor": ("policy", "height_scan")})
    with pytest.raises(ConfigError, match="policy-height-scan"):
        train.with_actor_groups(named, plain.env)


def test_torch_threads_leave_the_workers_their_cores(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the MuJoCo C backend the training process takes the cores its workers leave (at least one): 1 on two
    cores with two workers, 6 on eight with two; in-process stepping leaves them all; a number is kept; Newton keeps
    torch's default."""
    import torch

    from legged_manip.tasks.presets import preset_cfgs

    env, agent = preset_cfgs("widow_go1", "cpu-mujoco")
    args = train.TrainArgs(preset="cpu-mujoco", env=env, agent=agent)
    monkeypatch.setattr(train.os, "sched_getaffinity", lambda pid: {0, 1})
    assert train.torch_threads(args) == 1
    one = dataclasses.replace(args, env=env.replace(sim=dataclasses.replace(env.sim, num_workers=1)))
    assert train.torch_threads(one) == 2
    monkeypatch.setattr(train.os, "sched_getaffinity", lambda pid: set(range(8)))
    two = dataclasses.replace(args, env=env.replace(sim=dataclasses.replace(env.sim, num_workers=2)))
    assert train.torch_threads(two) == 6
    assert train.torch_threads(dataclasses.replace(args, torch_threads=3)) == 3
    newton_env, newton_agent = preset_cfgs("widow_go1", "cpu")
    assert train.torch_threads(train.TrainArgs(env=newton_env, agent=newton_agent)) == torch.get_num_threads()


def test_resume_with_a_task_name_says_to_drop_it(no_sim: None, tmp_path: Path) -> None:
    """``train widow_go1 --resume RUN`` (a task name the record already holds) fails with what to type instead."""
    with pytest.raises(SystemExit, match=r"drop 'widow_go1' \(python -m legged_manip.train --resume"):
        train.main(["widow_go1", "--resume", str(tmp_path)])


def test_timed_checkpoints_keep_the_newest_one_off_the_grid(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every 2 minutes a checkpoint; the previous timed one goes unless it is on the save_interval grid, which
    rsl-rl's own saves keep; a grid iteration restarts the clock."""
    clock = [0.0]
    monkeypatch.setattr(train.time, "monotonic", lambda: clock[0])

    class Runner:
        def save(self, path: str) -> None:
            Path(path).write_bytes(b"x")

    timed, runner = train.TimedCheckpoints(tmp_path, 2.0, 50), Runner()
    for it, t in ((1, 60.0), (2, 121.0), (3, 200.0), (4, 250.0), (50, 260.0), (51, 300.0), (52, 390.0)):
        clock[0] = t
        timed(runner, it, {}, {})
    # model_2 went when model_4 came, model_4 when model_52 came (model_50 is rsl-rl's own save, not made here)
    assert sorted(p.name for p in tmp_path.glob("model_*.pt")) == ["model_52.pt"]


def test_an_interrupted_run_stops_the_sweep(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C in a sweep's run (train saves its checkpoint and exits 130) stops the sweep instead of starting the
    next run; a failure of another kind (exit status 1) goes on to the next run."""
    from legged_manip import train

    calls: list[list[str]] = []

    def fake_train(argv: list[str]) -> None:
        calls.append(argv)
        raise SystemExit(130 if len(calls) == 1 else 1)

    monkeypatch.setattr(train, "main", fake_train)
    path = _sweep_file(tmp_path, name="stop", variants={"a": [], "b": []})
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(sweep.load_sweep(path))
    assert len(calls) == 1
    assert "a_seed3: interrupted (exit status 130)" in capsys.readouterr().out
    calls.clear()
    calls.append([])  # the next first call exits 1: a failed run, and the sweep goes on to the next one
    outcome = sweep.run_sweep(sweep.load_sweep(path))
    assert len(calls) == 3 and all(v.startswith("failed") for v in outcome.values())


def test_init_from_can_start_the_action_std_at_the_runs_init_std(trained_run: Path, tmp_path: Path) -> None:
    """``--no-init-from-std`` takes the checkpoint's networks but this run's ``agent.actor.init_std``: a state dict's
    std parameter is replaced and nothing else; a one-iteration run from the trained run with the arm's std started
    at 0.1 (floor 0.05) saves a checkpoint 0 whose arm std is within an update of 0.1 while the trunk's weights are
    the source's within the update's few optimizer steps."""
    import torch

    loaded = {"actor_state_dict": {"distribution.std_param": torch.full((3,), 0.2), "mlp.0.weight": torch.ones(2)}}
    current = {"distribution.std_param": torch.full((3,), 0.1), "mlp.0.weight": torch.zeros(2)}
    assert train.keep_current_std(loaded, current) == ["distribution.std_param"]
    assert loaded["actor_state_dict"]["distribution.std_param"].tolist() == pytest.approx([0.1] * 3)
    assert loaded["actor_state_dict"]["mlp.0.weight"].tolist() == [1.0, 1.0]

    source = torch.load(runs.latest_checkpoint(trained_run), weights_only=False, map_location="cpu")
    source_std = source["actor_state_dict"]["distribution.std_param"]
    legs = [f"{float(v):.4f}" for v in source_std[:12]]
    run = train.main(["widow_go1", *TINY, "--agent.max-iterations", "1", "--init-from", str(trained_run),
                      "--no-init-from-std", "--agent.actor.init-std", *legs, *["0.1"] * 6,
                      "--agent.actor.min-std", *["0.05"] * 18, "--run-dir", str(tmp_path / "std")])
    first = torch.load(runs.checkpoint_file(run, 0), weights_only=False, map_location="cpu")["actor_state_dict"]
    assert float((first["distribution.std_param"][12:] - 0.1).abs().max()) < 0.01
    assert float((source_std[12:] - 0.1).abs().min()) > 0.05  # the source's arm std was elsewhere
    key = next(k for k, v in first.items() if k.endswith("weight") and v.dim() == 2)
    assert float((first[key] - source["actor_state_dict"][key]).abs().max()) < 0.05


def test_init_from_warns_when_beta_restarts_below_the_checkpoints(tmp_path: Path) -> None:
    """The beta note reads the source run's metrics.csv at the checkpoint's iteration: a new run from model_2.pt
    of a run whose beta was 0.4 there warns at a start of 0 and names the flag, is silent at 0.4 or above, and is
    silent when the source has no metrics (an exported checkpoint)."""
    source = tmp_path / "source"
    source.mkdir()
    with open(source / runs.METRICS_FILE, "w", newline="") as f:
        csv.writer(f).writerows([["iteration", "beta"], [1, 0.2], [2, 0.4], [3, 0.6]])
    checkpoint = source / "model_2.pt"
    checkpoint.write_bytes(b"")
    assert train.source_beta(checkpoint) == 0.4
    note = train.beta_restart_note(checkpoint, 0.0)
    assert note is not None and "0.4" in note and "--agent.algorithm.beta-schedule.start 0.4" in note
    assert train.beta_restart_note(checkpoint, 0.4) is None
    assert train.beta_restart_note(checkpoint, 1.0) is None
    lone = tmp_path / "model_7.pt"
    lone.write_bytes(b"")
    assert train.source_beta(lone) is None and train.beta_restart_note(lone, 0.0) is None


def test_init_from_hands_the_checkpoints_env_state_to_the_env(tmp_path: Path) -> None:
    """``init_env_state`` gives the env the curriculum levels a checkpoint saved (``infos["env_state"]``), and the
    task env takes them only when its curriculum has the same envs and rows; a checkpoint without env state, or an
    env that keeps none, changes nothing."""
    import dataclasses

    import torch

    from legged_manip.envs.widow_go1_env import WidowGo1Env
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    saved = tmp_path / "model_5.pt"
    torch.save({"infos": {"env_state": {"terrain_levels": torch.tensor([3, 1])}}}, saved)
    bare = tmp_path / "model_6.pt"
    torch.save({"infos": None}, bare)
    cfg = widow_go1_env_cfg(num_envs=2)
    terrain = dataclasses.replace(cfg.sim.terrain, kind="rough", levels=4)
    cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, backend="mujoco", num_workers=1, terrain=terrain),
                              curriculum=dataclasses.replace(cfg.curriculum, enabled=True))
    env = WidowGo1Env(cfg)
    try:
        assert env.terrain_levels.tolist() == [0, 0]
        assert not train.init_env_state(env, bare) and env.terrain_levels.tolist() == [0, 0]
        assert train.init_env_state(env, saved) and env.terrain_levels.tolist() == [3, 1]
        # the levels of a run without a curriculum are not taken: the env keeps its own
        flat = tmp_path / "model_8.pt"
        state = {"terrain_levels": torch.tensor([0, 0]), "curriculum": torch.tensor(False)}
        torch.save({"infos": {"env_state": state}}, flat)
        assert not train.init_env_state(env, flat) and env.terrain_levels.tolist() == [3, 1]
    finally:
        env.close()
    assert not train.init_env_state(object(), saved)  # an env without state
