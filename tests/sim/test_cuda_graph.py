"""The CUDA-graph path of the physics step gives the results of the eager path.

The GPU test runs only where CUDA is; the bounds it applies (``legged_manip.bench.physics.graph_bounds_hold``) are
checked on hand-made runs on the CPU."""

from __future__ import annotations

import pytest
import torch

from legged_manip.bench.physics import ENSEMBLE_ATOL, graph_bounds_hold, graph_eager_differences

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)


def _bounds_hold(d: dict[str, float], floor: dict[str, float] | None = None) -> bool:
    return graph_bounds_hold(d, floor or {k: 0.0 for k in ENSEMBLE_ATOL})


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


def test_the_chaos_floor_widens_only_the_ensemble_bounds() -> None:
    """A floor lets the ensemble statistics differ by 3x what a 1e-6 rad start change moves them, never the first
    step: the graph sim that started a policy step ahead (first step 6.4e-3 rad off) fails whatever the floor."""
    a, b = _fake_run(), _fake_run()
    b["q"][1:, :, 2] = 0.27  # every world 3 cm lower from step 1
    d = graph_eager_differences(a, b)
    assert not _bounds_hold(d)
    assert _bounds_hold(d, {"mean_height": 0.011, "mean_joint": 0.0, "foot_load": 0.0})
    assert not _bounds_hold(d, {"mean_height": 0.009, "mean_joint": 0.0, "foot_load": 0.0})
    b["q"][0, 0, 7] += 6.4e-3
    assert not _bounds_hold(graph_eager_differences(a, b), {k: 1.0 for k in ENSEMBLE_ATOL})


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device (graph capture)")
def test_graph_and_eager_paths_agree() -> None:
    """The CUDA graph's physics is the eager physics: the first step equal to float reordering, the rollout's
    ensemble statistics within the fixed bounds or 3x the chaos floor (two eager runs 1e-6 rad apart at the start)."""
    from legged_manip.bench.physics import eager_chaos_floor, graph_and_eager_trajectories

    graph, eager = graph_and_eager_trajectories("cuda:0")
    assert all(torch.isfinite(v).all() for v in graph.values())
    d = graph_eager_differences(graph, eager)
    floor = eager_chaos_floor("cuda:0")
    print("graph vs eager:", d, "chaos floor:", floor)
    assert _bounds_hold(d, floor), (d, floor)
