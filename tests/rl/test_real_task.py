"""The learning extension on the real ``widow_go1`` task (CPU, a few envs): 3 iterations, checkpoint, resume, ONNX."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch

from legged_manip.envs.observations import obs_layouts
from legged_manip.robot import widow_go1
from legged_manip.tasks.registry import get_task, make_env
from rsl_rl_ext.export import PolicyMetadata, export_onnx
from rsl_rl_ext.layout import OBS_GROUPS, STREAMS
from rsl_rl_ext.runner import ROAOnPolicyRunner

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

ROBOT = widow_go1()
"""The robot of the default task."""
POLICY_LAYOUT = obs_layouts(ROBOT).policy



def _runner(log_dir: Path | None) -> ROAOnPolicyRunner:
    spec = get_task("widow_go1")
    env = make_env(spec.env_cfg_factory(num_envs=4, device="cpu"))
    agent = spec.agent_cfg_factory()
    agent = dataclasses.replace(
        agent, num_steps_per_env=8, max_iterations=3, save_interval=1,
        algorithm=dataclasses.replace(agent.algorithm, adaptation_interval=2, num_mini_batches=2),
    )
    return ROAOnPolicyRunner(env, agent.to_rsl_rl_dict(), log_dir=str(log_dir) if log_dir else None, device="cpu")


def test_three_iterations_checkpoint_resume_and_onnx(tmp_path: Path) -> None:
    runner = _runner(tmp_path)
    # The env honours the contract: its observation groups and its reward streams are the learner's.
    assert set(runner.env.get_observations().keys()) == set(OBS_GROUPS)
    _, _, _, extras = runner.env.step(torch.zeros(runner.env.num_envs, runner.env.num_actions))
    assert extras["reward_streams"].shape == (runner.env.num_envs, len(STREAMS))
    records: list[tuple[dict, dict]] = []
    runner.iteration_callbacks.append(lambda r, it, losses, stats: records.append((losses, stats)))
    runner.learn(num_learning_iterations=3)
    assert len(records) == 3
    # H = 2: iterations 0 and 2 are adaptation phases, iteration 1 a policy phase.
    phases = [stats["ROA/is_adaptation_iteration"] for _, stats in records]
    assert phases == [1.0, 0.0, 1.0]
    for losses, _ in records:
        assert losses and all(math.isfinite(v) for v in losses.values())
    ckpt = tmp_path / "model_2.pt"
    assert ckpt.is_file()

    # Round trip: a new runner loads the checkpoint strictly and continues the counters.
    resumed = _runner(None)
    resumed.load(str(ckpt))
    assert resumed.alg.num_updates == runner.alg.num_updates == 3
    for (name, a), (_, b) in zip(runner.alg.actor.state_dict().items(), resumed.alg.actor.state_dict().items(),
                                 strict=True):
        assert torch.equal(a, b), name
    resumed.load(str(ckpt), load_cfg=None, strict=True)
    more: list[dict] = []
    resumed.iteration_callbacks.append(lambda r, it, losses, stats: more.append(stats))
    resumed.learn(num_learning_iterations=1)
    assert more[0]["ROA/num_updates"] == 3.0 and more[0]["ROA/is_adaptation_iteration"] == 0.0

    # The deployable policy (phi + actor) exported to ONNX matches PyTorch on real observations.
    policy = runner.get_inference_policy()
    obs = runner.env.get_observations()
    with torch.no_grad():
        expected = policy(obs).numpy()
    path = tmp_path / "policy.onnx"
    meta = PolicyMetadata(joint_names=ROBOT.actuated_joints, default_joint_pos=ROBOT.default_actuated_pos,
                          action_delta_range=runner.env.cfg.control.action_scale, dt=runner.env.dt,
                          observation_layout=tuple((n, POLICY_LAYOUT.width(n)) for n in POLICY_LAYOUT.names))
    export_onnx(runner.alg.get_policy(), str(path), meta)
    session = ort.InferenceSession(str(path))
    got = session.run(["actions"], {"obs": obs["policy"].numpy(), "history": obs["history"].numpy()})[0]
    np.testing.assert_allclose(got, expected, atol=1e-5)
