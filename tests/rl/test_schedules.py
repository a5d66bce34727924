"""The beta and lambda schedules at chosen update counts."""

from __future__ import annotations

import pytest

from confcheck import ConfigError
from rsl_rl_ext.schedules import LinearSchedule, beta_ramp, paper_roa_lambda, release_roa_lambda


@pytest.mark.parametrize(
    ("step", "expected"),
    # beta = clip(step / 3000, 0, 1)
    [(0, 0.0), (1500, 0.5), (2999, 2999 / 3000), (3000, 1.0), (6000, 1.0)],
)
def test_beta_ramp(step: int, expected: float) -> None:
    """Advantage-mixing beta ramps 0 -> 1 over the first 3000 updates."""
    assert beta_ramp()(step) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("step", "expected"),
    # lambda = min(max((itr - 5000) / 5000, 0), 1)
    [(0, 0.0), (5000, 0.0), (6000, 0.2), (7500, 0.5), (10_000, 1.0), (20_000, 1.0)],
)
def test_paper_lambda(step: int, expected: float) -> None:
    """The paper's ROA lambda (supplementary section 2)."""
    assert paper_roa_lambda()(step) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("step", "expected"),
    # lambda = 0.1 * clip((itr - 3000) / 7000, 0, 1)
    [(0, 0.0), (3000, 0.0), (6500, 0.05), (8250, 0.075), (10_000, 0.1), (40_000, 0.1)],
)
def test_release_lambda(step: int, expected: float) -> None:
    """The reference code's ROA lambda: 0 until 3000, then linear to 0.1 at 10000."""
    assert release_roa_lambda()(step) == pytest.approx(expected)


def test_zero_duration_is_a_step_and_dict_round_trip() -> None:
    """duration = 0 jumps at begin_step; to_dict / coerce round-trip; bad values raise ConfigError."""
    step = LinearSchedule(start=1.0, end=3.0, begin_step=10, duration=0)
    assert (step(9), step(10), step(11)) == (1.0, 3.0, 3.0)
    assert LinearSchedule.coerce(step.to_dict()) == step
    with pytest.raises(ConfigError, match=r"schedule\.duration"):
        LinearSchedule.coerce(LinearSchedule(duration=-1))
    with pytest.raises(ConfigError, match=r"beta\.begin-step"):
        LinearSchedule.coerce({"begin_step": 1.5}, "beta")
    with pytest.raises(ConfigError, match="unknown keys"):
        LinearSchedule.coerce({"start": 0.0, "stop": 1.0})
