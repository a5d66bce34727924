"""Console progress: counts that read right, progress lines with an ETA, the training line of an iteration without a
finished episode, and Ctrl-C in an evaluation keeping what finished (no simulator is built)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
import torch

from legged_manip import train
from legged_manip.evaluate import __main__ as evaluate
from legged_manip.evaluate.latents import LatentResult
from legged_manip.progress import Progress, count, duration
from legged_manip.runs import read_metrics


def test_count_and_duration() -> None:
    """Singular for one, plural otherwise; durations rounded for people."""
    assert (count(1, "world"), count(2, "world"), count(0, "episode")) == ("1 world", "2 worlds", "0 episodes")
    assert count(1200, "step") == "1,200 steps" and count(3, "body", "bodies") == "3 bodies"
    assert (duration(44.6), duration(200), duration(7500)) == ("45 s", "3 min 20 s", "2 h 05 min")


def test_progress_prints_every_few_seconds_with_an_eta() -> None:
    """A line when ``every_s`` has passed, the ETA from the rate after the first update, the last unit once."""
    now = [0.0]
    lines: list[str] = []
    p = Progress("pickup", 100, "step", every_s=5.0, out=lines.append, clock=lambda: now[0])
    now[0] = 1.0
    assert not p.update(1)  # the first unit starts the rate (it may pay for compiles): no line yet
    now[0] = 6.0
    assert p.update(11, "3 of 8 trials ended")  # 10 steps in 5 s: 89 steps left -> 44.5 s
    assert lines[-1] == "pickup: 11 of 100 steps (11 %), 6 s so far, ETA 44 s | 3 of 8 trials ended"
    now[0] = 7.0
    assert not p.update(13)  # 1 s after the last line
    now[0] = 8.0
    assert p.update(100) and lines[-1].endswith("done")  # the last unit prints at once
    assert not p.update(100) and p.lines == 2  # and only once
    bounded = Progress("play", 10, "step", every_s=0.0, at_most=True, out=lines.append, clock=lambda: now[0])
    bounded.update(1)
    now[0] = 9.0
    bounded.update(2)
    assert lines[-1] == "play: 2 of at most 10 steps (20 %), 1 s so far, at most 8 s left"
    with pytest.raises(ValueError, match="total is 0"):
        Progress("x", 0, "step")


def test_a_note_function_runs_only_for_a_printed_line() -> None:
    """A callable note (a count read from the GPU, say) is called for the lines that print and for no other update."""
    now = [0.0]
    lines: list[str] = []
    calls: list[int] = []

    def note() -> str:
        calls.append(1)
        return f"call {len(calls)}"

    p = Progress("x", 10, "step", every_s=5.0, out=lines.append, clock=lambda: now[0])
    for step in range(1, 10):
        now[0] = float(step)
        p.update(step, note)
    assert len(calls) == 1 and lines == ["x: 5 of 10 steps (50 %), 5 s so far, ETA 5 s | call 1"]


def _runner(extras: list[dict[str, torch.Tensor]]) -> Any:
    """The parts of rsl-rl's runner that MetricsWriter reads."""
    return SimpleNamespace(logger=SimpleNamespace(ep_extras=extras), env=None)


def test_training_line_says_when_no_episode_ended(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An iteration without a finished episode prints "no episode ended" and leaves its episode columns empty (the
    env's means read 0 then); a resumed run's first line says the envs restarted; counters are 1-based."""
    writer = train.MetricsWriter(tmp_path / "metrics.csv", num_envs=1, steps_per_env=4, max_iterations=3,
                                 first_iteration=1, resumed=True)
    zero = torch.tensor(0.0)
    none_ended = {"Metrics/num_episodes": zero, "Metrics/episode_steps": zero, "Metrics/ee_error_cm": zero,
                  "Termination/height": zero, "Episode_Reward/loco/total": zero}
    writer(_runner([none_ended]), 1, {}, {})
    two_ended = {"Metrics/num_episodes": torch.tensor(2.0), "Metrics/episode_steps": torch.tensor(12.0),
                 "Metrics/episode_vel_error": torch.tensor(6.0), "Metrics/ee_error_cm": torch.tensor(30.0),
                 "Termination/height": torch.tensor(0.5), "Termination/tilt": torch.tensor(0.5),
                 "Termination/time_out": zero}
    writer(_runner([two_ended]), 2, {}, {})
    writer.close()
    first, second = capsys.readouterr().out.splitlines()
    assert first.startswith("[it 2 of 3] ") and "no episode ended (all 1 env still running)" in first
    assert "the envs restarted at the resume" in first and "steps |" not in first
    assert second.startswith("[it 3 of 3] ") and "2 episodes ended, 12.0 steps | vel error/step 0.500" in second
    assert "EE error 30.0 cm | ends: height 50% tilt 50% time_out 0%" in second and "restarted" not in second
    data = read_metrics(tmp_path / "metrics.csv")
    assert data["episodes_ended"] == [0.0, 2.0]
    assert str(data["episode_steps"][0]) == "nan" and data["episode_steps"][1] == 12.0
    summary = train.run_summary(tmp_path, {"iteration": 0.0, "episodes_ended": 0.0})
    assert "after 1 iteration: no episode ended in it" in summary


def _pickup_ns(tmp_path: Path) -> Any:
    ns, cfg = evaluate.parse_args(["pickup", "resources/policies/widow_go1", "--out", str(tmp_path / "out")])
    return ns, cfg


def _record(system: str) -> dict[str, Any]:
    return {"system": system, "point_name": "front", "difficulty": "easy", "point": [0.55, -0.3, 0.0], "trial": 0,
            "world": 0, "seed": 0, "success": True, "ttc_s": 2.0, "self_collision": False, "ik_failure": None}


def test_ctrl_c_in_pickup_keeps_the_finished_policy_table(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C during the baseline, after the policy half: the policy's trials and table are written, one line says
    so on stderr, and the exit status is 130 (no traceback)."""

    def fake_system(system: str, *args: Any, **kwargs: Any) -> list[dict[str, Any]]:
        if system == "ik":
            raise KeyboardInterrupt
        return [_record(system)]

    monkeypatch.setattr(evaluate, "evaluate_system", fake_system)
    ns, cfg = _pickup_ns(tmp_path)
    with pytest.raises(SystemExit) as err:
        evaluate.pickup(ns, cfg)
    assert err.value.code == 130
    stderr = capsys.readouterr().err.strip().splitlines()
    assert stderr == [f"interrupted (Ctrl-C) during the legs + IK baseline: wrote the finished policy's trials and "
                      f"table to {tmp_path / 'out'}"]
    trials = [json.loads(line) for line in (tmp_path / "out" / "trials.jsonl").read_text().splitlines()]
    assert [r["system"] for r in trials] == ["policy"]
    table = (tmp_path / "out" / "table.md").read_text()
    assert "interrupted (Ctrl-C) during the legs + IK baseline" in table

    def interrupted_at_once(system: str, *args: Any, **kwargs: Any) -> list[dict[str, Any]]:
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, "evaluate_system", interrupted_at_once)
    ns, cfg = evaluate.parse_args(["pickup", "resources/policies/widow_go1", "--out", str(tmp_path / "none")])
    with pytest.raises(SystemExit) as err:
        evaluate.pickup(ns, cfg)
    assert err.value.code == 130 and not (tmp_path / "none").exists()
    assert "nothing written" in capsys.readouterr().err


def test_ctrl_c_in_latents_keeps_the_finished_rows(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C during mu's episodes, after phi's: phi's row is written and the exit status is 130."""

    def fake_run(run: str, env_cfg: Any, mode: str, cfg: Any, load: Any, on_result: Any = None) -> list[Any]:
        on_result(LatentResult(run=run, mode=mode, latent="phi", episodes=1, max_steps=10, vel_error_per_step=0.1,
                               ee_error_cm=5.0, episode_steps=10.0, timed_out=1.0))
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, "evaluate_run", fake_run)
    ns, cfg = evaluate.parse_args(["latents", "resources/policies/widow_go1", "--out", str(tmp_path / "lat")])
    with pytest.raises(SystemExit) as err:
        evaluate.latents(ns, cfg)
    assert err.value.code == 130
    assert "wrote the 1 finished row to" in capsys.readouterr().err
    assert "| phi |" in (tmp_path / "lat" / "latents.md").read_text()
