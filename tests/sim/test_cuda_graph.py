"""The CUDA-graph path of the physics step gives the results of the eager path (runs only where CUDA is)."""

from __future__ import annotations

import pytest
import torch

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device (graph capture)")


def test_graph_and_eager_paths_agree() -> None:
    from legged_manip.bench.physics import graph_and_eager_trajectories

    graph, eager = graph_and_eager_trajectories("cuda:0")
    assert torch.isfinite(graph).all()
    torch.testing.assert_close(graph, eager, atol=1e-3, rtol=1e-3)
