"""The CPU training benchmark: its training figure comes from a real run's metrics, and bad arguments fail first."""

from __future__ import annotations

import pytest

from legged_manip.bench import cpu_training


def test_bad_arguments_fail_before_measuring() -> None:
    with pytest.raises(SystemExit):
        cpu_training.main(["--iterations", "2", "--skip", "2"])
    with pytest.raises(SystemExit):
        cpu_training.main(["--ceiling-steps", "0"])


@pytest.mark.slow
def test_training_figure_is_a_runs_mean_samples_per_s() -> None:
    """A tiny run of the preset (4 envs x 4 steps, 3 iterations): a positive samples/s from its metrics."""
    rate = cpu_training.training_samples_per_s(3, 1, ("--env.sim.num-envs", "4", "--agent.num-steps-per-env", "4"))
    assert rate > 0.0
    assert cpu_training.preset_size() == (256, 40)
