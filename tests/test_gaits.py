"""The scripted trot's joint offsets, by hand."""

from __future__ import annotations

import math

import pytest
import torch

from legged_manip.gaits import TrotCfg, trot_offsets, trot_phases
from legged_manip.robot import widow_go1

ROBOT = widow_go1()


def test_diagonal_legs_share_a_phase() -> None:
    phases = dict(zip(ROBOT.legs, trot_phases(ROBOT).tolist(), strict=True))
    assert phases == {"FR": 0.0, "RL": 0.0, "FL": pytest.approx(math.pi), "RR": pytest.approx(math.pi)}


def test_offsets_by_hand() -> None:
    """Nothing at t = 0 (the ramp); at t = 1 s (2 strides at 2 Hz) the first diagonal's calves are flexed by the
    full lift and the thighs are at the middle of their swing; a quarter period later the thighs are at -A / +A."""
    assert torch.equal(trot_offsets(0.0, ROBOT), torch.zeros(12))
    legs = trot_offsets(1.0, ROBOT).reshape(4, 3)  # FR, FL, RR, RL x hip, thigh, calf
    assert torch.allclose(legs[:, 0], torch.zeros(4))
    assert torch.allclose(legs[:, 1], torch.zeros(4), atol=1e-6)
    assert torch.allclose(legs[:, 2], torch.tensor([-0.6, 0.0, 0.0, -0.6]), atol=1e-6)
    legs = trot_offsets(1.125, ROBOT).reshape(4, 3)
    assert torch.allclose(legs[:, 1], torch.tensor([-0.3, 0.3, 0.3, -0.3]), atol=1e-6)
    assert torch.allclose(legs[:, 2], torch.zeros(4), atol=1e-6)  # cos = 0 at the swing's end
    half = trot_offsets(0.5, ROBOT, TrotCfg(ramp_s=1.0)).reshape(4, 3)  # half the ramp: half the amplitudes
    assert torch.allclose(half[:, 2], torch.tensor([-0.3, 0.0, 0.0, -0.3]), atol=1e-6)


def test_cli_mujoco_table_and_a_bad_gait(capsys: pytest.CaptureFixture[str]) -> None:
    """``python -m legged_manip.gaits --sim mujoco``: one row per gait, the trot walking forward; an out-of-range
    gait is refused by name before anything runs."""
    from legged_manip.gaits import main

    (row,) = main(["--sim", "mujoco", "--gait", "2", "0.3", "0.6"])
    assert row["gait"] == (2.0, 0.3, 0.6) and row["v_x"] > 0.3 and row["yaw_rate"] > 0.0
    assert "| trot 2 Hz, thigh 0.3, calf 0.6 |" in capsys.readouterr().out
    with pytest.raises(SystemExit, match=r"--gait\.frequency-hz"):
        main(["--gait", "0", "0.3", "0.6"])
