"""The raw MuJoCo-Warp bench (the peer of our physics) runs on Warp's CPU device and its robots stand."""

from __future__ import annotations

import mujoco
import pytest

from legged_manip.bench.raw_mjwarp import measure_raw, raw_model
from legged_manip.robot import widow_go1

ROBOT = widow_go1()


def test_raw_model_has_newtons_solver_settings_and_the_pd_actuators() -> None:
    m = raw_model("flat")
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert (m.opt.iterations, m.opt.ls_iterations) == (100, 50)
    assert m.nu == ROBOT.num_actuated + len(ROBOT.finger_joints)
    rough = raw_model("rough")
    assert rough.nhfield == 1 and m.nhfield == 0


@pytest.mark.slow
def test_raw_bench_steps_standing_robots_on_the_cpu() -> None:
    """Two worlds, 0.8 s of warm-up from the start pose, then 5 timed policy steps: a positive throughput, contacts,
    and the bases at the robot's stand height (the model and its PD are the task's)."""
    r = measure_raw(2, "cpu", "flat", steps=5, warmup=40)
    low, high = ROBOT.stand_height_range()
    assert r["env_steps_per_s"] > 0.0 and r["graph"] == 0.0
    assert r["contacts_per_world"] >= 4.0
    assert low <= r["base_height"] <= high, r
