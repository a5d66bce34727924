"""Multi-process training on the CPU (gloo): two ranks end with identical parameters after 2 iterations."""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp

from rsl_rl_ext.runner import ROAOnPolicyRunner

from .dummy_env import DummyEnv
from .helpers import small_agent_cfg

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _worker(rank: int, world_size: int, port: int, out_dir: str) -> None:
    os.environ.update({"MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "WORLD_SIZE": str(world_size),
                       "RANK": str(rank), "LOCAL_RANK": str(rank)})
    torch.manual_seed(100 + rank)  # different initial weights: rank 0's are broadcast at the start of learn()
    env = DummyEnv(seed=rank)  # and different experience on each rank
    runner = ROAOnPolicyRunner(env, small_agent_cfg("roa", adaptation_interval=2).to_rsl_rl_dict(), log_dir=None,
                               device="cpu")
    runner.learn(num_learning_iterations=2)  # iteration 0 adapts phi, iteration 1 updates the policy
    state = {**{f"actor.{k}": v for k, v in runner.alg.actor.state_dict().items()},
             **{f"critic.{k}": v for k, v in runner.alg.critic.state_dict().items()},
             "num_updates": torch.tensor(runner.alg.num_updates)}
    torch.save(state, Path(out_dir) / f"rank{rank}.pt")
    torch.distributed.destroy_process_group()


def test_two_gloo_ranks_keep_identical_parameters(tmp_path: Path) -> None:
    mp.spawn(_worker, args=(2, _free_port(), str(tmp_path)), nprocs=2, join=True)
    a, b = (torch.load(tmp_path / f"rank{r}.pt") for r in (0, 1))
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key
    assert int(a["num_updates"]) == 2
    # Training did something: the parameters moved away from rank 0's initialisation.
    torch.manual_seed(100)
    fresh = ROAOnPolicyRunner(DummyEnv(seed=0), small_agent_cfg("roa", adaptation_interval=2).to_rsl_rl_dict(),
                              log_dir=None, device="cpu")
    moved = [not torch.equal(v, a[f"actor.{k}"]) for k, v in fresh.alg.actor.state_dict().items()]
    assert any(moved)
