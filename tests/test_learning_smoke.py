"""The direction of learning: on flat ground, a short CPU run makes episodes longer (fixed seeds).

The policy at the start ends its episodes after about 10 steps (tilt under the exploration noise); surviving is
what the clipped loco stream and the ramped penalties pay for first, so a few dozen PPO updates lengthen them. A
regression that makes ending episodes pay again (the failure this project once had) turns this test red.
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import pytest

from legged_manip import runs, train
from legged_manip.tasks.presets import preset_cfgs

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

ITERATIONS = 60


def test_episode_length_rises_on_flat_ground(tmp_path: Path) -> None:
    env, agent = preset_cfgs("widow_go1", "cpu")
    # the cpu preset's sizes on MuJoCo C worlds (the backend CPU runs learn on; the same robot as Newton's)
    env = dataclasses.replace(env, sim=dataclasses.replace(env.sim, backend="mujoco", terrain=dataclasses.replace(
        env.sim.terrain, kind="flat")))
    agent = dataclasses.replace(agent, max_iterations=ITERATIONS, save_interval=ITERATIONS)
    args = train.resolve(train.TrainArgs(task="widow_go1", env=env, agent=agent, run_dir=str(tmp_path / "run"),
                                         plot=False))
    run_dir = runs.new_run_dir(args.logs_dir, args.task, run_dir=args.run_dir)
    runs.write_configs(run_dir, args)
    runs.write_git_state(run_dir)
    train.train(args, run_dir)
    with open(run_dir / "metrics.csv", newline="") as f:
        lengths = [float(r["episode_steps"]) for r in csv.DictReader(f) if r["episode_steps"]]
    assert len(lengths) == ITERATIONS
    first, last = sum(lengths[:5]) / 5, sum(lengths[-10:]) / 10
    # Measured (2 CPU cores, deterministic): 16.8 steps in the first 5 iterations, 19.5 in the last 10 on MuJoCo C
    # worlds (2026-12-21); on Newton 15.2 -> 18.1 with the reference's foot-sensor penalty, 15.3 -> 19.8 with the
    # earlier support-force penalty (both 2026-12-17, before the fused-inertia fix). Under
    # the initial exploration noise both penalties are small beside the energy term (-0.105 per step, flat, 16 envs,
    # ``diagnose --actions gaussian``), so the loco stream is clipped on most steps either way.
    assert last > 1.1 * first, f"episode length {first:.1f} -> {last:.1f} steps (first 5, last 10 iterations)"
