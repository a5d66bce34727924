"""The CUDA-graph path of the physics step gives the results of the eager path.

The GPU test runs only where CUDA is; the bounds it applies are checked on hand-made runs on the CPU."""

from __future__ import annotations

import pytest
import torch

from legged_manip.bench.physics import graph_eager_differences

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

# First step: the same inputs through the same kernels, only the float summation order may differ.
FIRST_STEP_Q_ATOL = 1e-3  # m or rad
FIRST_STEP_TAU_ATOL = 0.05  # N m (efforts up to 23.7)
# Over the rollout: ensemble statistics of a chaotic contact system.
MEAN_HEIGHT_ATOL = 5e-3  # m
MEAN_JOINT_ATOL = 0.02  # rad
FOOT_LOAD_RTOL = 0.05


def _bounds_hold(d: dict[str, float]) -> bool:
    return (d["first_q"] <= FIRST_STEP_Q_ATOL and d["first_tau"] <= FIRST_STEP_TAU_ATOL
            and d["mean_height"] <= MEAN_HEIGHT_ATOL and d["mean_joint"] <= MEAN_JOINT_ATOL
            and d["foot_load"] <= FOOT_LOAD_RTOL)


def _fake_run(steps: int = 3, n: int = 4, joints: int = 2) -> dict:
    q = torch.zeros(steps, n, 7 + joints)
    q[..., 2] = 0.3
    foot = torch.zeros(steps, n, 4, 3)
    foot[..., 2] = 30.0
    return {"q": q, "tau": torch.zeros(steps, n, joints), "foot": foot}


def test_differences_by_hand() -> None:
    a, b = _fake_run(), _fake_run()
    assert graph_eager_differences(a, b) == {"first_q": 0.0, "first_tau": 0.0, "mean_height": 0.0,
                                             "mean_joint": 0.0, "foot_load": 0.0}
    # Late single-world divergence that leaves the ensemble alike: one world up 4 cm, another down 4 cm.
    b["q"][2, 0, 2] += 0.04
    b["q"][2, 1, 2] -= 0.04
    b["tau"][1, 0, 0] = 5.0
    d = graph_eager_differences(a, b)
    assert d["first_q"] == 0.0 and d["first_tau"] == 0.0
    assert d["mean_height"] == pytest.approx(0.0, abs=1e-7)
    assert _bounds_hold(d)
    # A real difference: the first step's torques (e.g. stale targets in the graph) or a sagging ensemble.
    c = _fake_run()
    c["tau"][0, 3, 1] = 1.0
    assert graph_eager_differences(a, c)["first_tau"] == 1.0 and not _bounds_hold(graph_eager_differences(a, c))
    c = _fake_run()
    c["q"][1:, :, 2] = 0.29  # every world 1 cm lower from step 1
    assert graph_eager_differences(a, c)["mean_height"] == pytest.approx(0.01, abs=1e-6)
    c["foot"][..., 2] = 33.0
    assert graph_eager_differences(a, c)["foot_load"] == pytest.approx(3 / 33, abs=1e-6)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device (graph capture)")
def test_graph_and_eager_paths_agree() -> None:
    from legged_manip.bench.physics import graph_and_eager_trajectories

    graph, eager = graph_and_eager_trajectories("cuda:0")
    assert all(torch.isfinite(v).all() for v in graph.values())
    d = graph_eager_differences(graph, eager)
    print("graph vs eager:", d)
    assert _bounds_hold(d), d
