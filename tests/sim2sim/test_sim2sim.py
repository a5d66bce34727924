"""Sim-to-sim on the CPU: the simulator as the robot process, the policy in its own process, over loopback UDP.

One env (the shipped run's config, one world) is built for the module. The runs are short (a few tenths of a
second of simulated time) to keep the suite's budget; ``python -m legged_manip.sim2sim
resources/policies/widow_go1 --seconds 10`` is the full 10-s run (``docs/deploy.md`` has its output).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime, default_pose_targets
from legged_manip.sim2sim.run import Sim2SimArgs, build_env, check_fresh_actions, main, read_robot, run_sim2sim

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

RUN_DIR = Path(__file__).resolve().parents[2] / "resources" / "policies" / "widow_go1"
ONNX = RUN_DIR / "exported" / "policy.onnx"
DEADLINE_MS = 300.0
"""Generous for loopback on a loaded machine, so that only injected faults miss it."""


@pytest.fixture(scope="module")
def env():
    """The shipped run's env with one world on the CPU."""
    return build_env(RUN_DIR)


def test_runtime_sees_what_the_env_gives_its_policy(env) -> None:
    """From the robot's raw readings the runtime rebuilds the env's s_t and history, and acts as the export does."""
    import onnxruntime as ort

    env.reset()
    cfg = DeployCfg(action_clip=env.cfg.control.action_clip, finger_opening=env.cfg.sim.resolved_pd.finger_opening)
    runtime = PolicyRuntime.from_file(ONNX, cfg)
    assert runtime.robot.name == env.robot.name == env.sim.robot.name
    session = ort.InferenceSession(str(ONNX), providers=["CPUExecutionProvider"])
    obs = env.get_observations()
    for k in range(4):
        reading = read_robot(env)
        np.testing.assert_allclose(runtime.policy_state(reading), obs["policy"][0].numpy(), atol=1e-5, rtol=0)
        np.testing.assert_allclose(runtime.history[0], obs["history"][0].numpy(), atol=1e-5, rtol=0)
        targets = runtime.step(reading, episode_start=(k == 0))
        (actions,) = session.run(["actions"], {"obs": obs["policy"].numpy(), "history": obs["history"].numpy()})
        expected = runtime.spec.default_joint_pos + actions[0] * runtime.spec.action_delta_range
        np.testing.assert_allclose(targets, expected, atol=1e-4, rtol=0)
        obs, _, dones, _ = env.step(torch.from_numpy(actions))
        assert not bool(dones[0])


def test_zero_action_standing_controller_stays_up_through_the_bridge(env) -> None:
    """The standing controller in its own process: every step answered in time, no fall, base above 0.28 m."""
    result = run_sim2sim(Sim2SimArgs(run_dir=str(RUN_DIR), zero=True, seconds=0.4, deadline_ms=DEADLINE_MS,
                                     quiet=True), env=env)
    assert result["steps"] == 20 and result["survived_steps"] == 20 and result["terminations"] == 0
    assert result["min_base_height"] > env.cfg.termination.base_height
    assert result["robot"]["actions_applied"] == 20 and result["robot"]["safe_stop_events"] == []
    assert result["fresh_actions"] == 20
    check_fresh_actions(result)  # 100 %: passes
    np.testing.assert_array_equal(result["applied"], np.tile(default_pose_targets(env.robot), (20, 1)))


def test_shipped_policy_over_a_faulty_bridge_stays_up_and_applies_only_valid_actions(env) -> None:
    """The shipped ONNX policy for 25 steps with 3 action faults and 1 observation fault.

    Action 5 (observation 5) is corrupted, 11 (obs 11) delayed, 17 (obs 17) duplicated; observation 21 dropped.
    Three steps of safe stop (5, 11, 21), each resumed at the next step; the robot stays up.
    """
    result = run_sim2sim(Sim2SimArgs(run_dir=str(RUN_DIR), seconds=0.5, deadline_ms=DEADLINE_MS, quiet=True,
                                     inject="5:corrupt,11:delay,17:duplicate", inject_obs="21:drop"), env=env)
    robot, policy = result["robot"], result["policy"]
    assert result["steps"] == 25 and result["terminations"] == 0
    assert result["min_base_height"] > env.cfg.termination.base_height
    assert robot["safe_stop_events"] == [(4, 1), (10, 1), (20, 1)] and robot["deadline_missed"] == 3
    rejected = {k: v for k, v in robot["received"].items() if v and k not in ("received", "accepted")}
    assert rejected == {"bad_crc": 1, "stale": 1, "duplicate": 1}
    assert robot["received"]["accepted"] == 22 and robot["injected"]["drop"] == 1
    assert policy["actions_sent"] == 24 and policy["injected"]["corrupt"] == 1
    sent = result["policy_sent"]
    for targets, from_policy, seq in zip(result["applied"], result["from_policy"], result["obs_seq"], strict=True):
        np.testing.assert_array_equal(targets, sent[int(seq)] if from_policy else default_pose_targets(env.robot))


def test_main_exits_non_zero_when_too_few_steps_get_a_fresh_action(env, capsys) -> None:
    """Five of ten actions dropped: the summary counts 5/10 fresh actions, then main exits with an error naming them.

    (The case it guards: with a cold kernel cache the first simulator step took longer than the policy process's
    idle timeout, 1 of 500 actions arrived and the summary still read "survived 500/500".)
    """
    argv = [str(RUN_DIR), "--seconds", "0.2", "--deadline-ms", str(DEADLINE_MS), "--quiet",
            "--inject", "1:drop,3:drop,5:drop,7:drop,9:drop"]
    with pytest.raises(SystemExit, match=r"only 5/10 steps \(50.0 %\) got a fresh action from the policy process, "
                                         r"below 95 %"):
        main(argv, env=env)
    out = capsys.readouterr().out
    assert "fresh actions from the policy: 5/10 steps (50.0 %); the other 5 held the default pose" in out
    assert "safe-stop events: 5 (5 steps)" in out
