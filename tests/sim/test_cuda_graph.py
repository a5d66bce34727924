"""The CUDA-graph path of the physics step gives the results of the eager path (runs only where CUDA is)."""

from __future__ import annotations

import pytest
import torch

from legged_manip.sim.config import SimCfg, TerrainCfg

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device (graph capture)")


def test_graph_and_eager_paths_agree() -> None:
    from legged_manip.sim.simulator import WidowGo1Sim

    def run(graph: bool) -> torch.Tensor:
        sim = WidowGo1Sim(SimCfg(num_envs=64, device="cuda:0", terrain=TerrainCfg(kind="rough"),
                                 use_cuda_graph=graph))
        assert (sim._graph is not None) == graph
        g = torch.Generator(device="cuda:0").manual_seed(0)
        states = []
        for _ in range(25):
            sim.q_target.copy_(sim.default_q + 0.2 * torch.randn(sim.q_target.shape, generator=g, device="cuda:0"))
            sim.step()
            states.append(torch.cat((sim._joint_q, sim.torques, sim.foot_forces.flatten(1)), dim=-1).clone())
        return torch.stack(states)

    graph, eager = run(True), run(False)
    assert torch.isfinite(graph).all()
    torch.testing.assert_close(graph, eager, atol=1e-3, rtol=1e-3)
