"""Simulation core on Warp's CPU device: joint order, kinematics, mass, standing, PD, reset, determinism, errors."""

from __future__ import annotations

import math

import pytest
import torch

from confcheck import ConfigError
from legged_manip.robot import widow_go1
from legged_manip.sim.config import ContactCfg, PDCfg, SimCfg, TerrainCfg
from legged_manip.sim.simulator import WidowGo1Sim

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

ROBOT = widow_go1()
"""The robot of the default task."""

FLAT = TerrainCfg(kind="flat")
ROUGH = TerrainCfg(kind="rough", size=(8.0, 8.0))
STEPS_2S = 100  # 2 s at the 50 Hz policy rate


def _roll_pitch(q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    x, y, z, w = q.unbind(-1)
    roll = torch.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = torch.asin((2 * (w * y - z * x)).clamp(-1, 1))
    return roll, pitch


def _default_joint_state(n: int, sim: WidowGo1Sim) -> tuple[torch.Tensor, torch.Tensor]:
    q = torch.tensor((*ROBOT.default_actuated_pos, ROBOT.finger_open, -ROBOT.finger_open)).repeat(n, 1)
    return q.to(sim.device), torch.zeros(n, ROBOT.num_joints, device=sim.device)


def _place(sim: WidowGo1Sim, xy: torch.Tensor) -> None:
    """Reset every world at ``xy`` (N, 2), 0.42 m above the ground there, identity orientation."""
    n = sim.num_envs
    pose = torch.zeros(n, 7)
    pose[:, :2] = xy
    pose[:, 2] = sim.terrain_height(xy) + ROBOT.init_base_height
    pose[:, 6] = 1.0
    q, qd = _default_joint_state(n, sim)
    sim.reset_worlds(torch.ones(n, dtype=torch.bool), pose, torch.zeros(n, 6), q, qd)


@pytest.fixture(scope="module")
def flat_sim() -> WidowGo1Sim:
    return WidowGo1Sim(SimCfg(num_envs=8, terrain=FLAT))


def test_joint_order_matches_policy_order(flat_sim: WidowGo1Sim) -> None:
    labels = tuple(lbl.split("/")[-1] for lbl in flat_sim.model.joint_label[1 : 1 + ROBOT.num_joints])
    assert labels == flat_sim.robot.all_joints == ROBOT.actuated_joints + ROBOT.finger_joints
    # Every joint has one coordinate after the 7 of the free root, in policy order.
    q_start = flat_sim.model.joint_q_start.numpy()[1 : 1 + ROBOT.num_joints]
    assert list(q_start) == list(range(7, 7 + ROBOT.num_joints))


def test_forward_kinematics_matches_published_numbers(flat_sim: WidowGo1Sim) -> None:
    # At construction every world is at (0, 0, 0.42), identity orientation, default legs, arm at zero.
    root = flat_sim.root_pos[0]
    assert torch.allclose(root, torch.tensor([0.0, 0.0, ROBOT.init_base_height]), atol=1e-6)
    ee_in_trunk = flat_sim.ee_pos()[0] - root
    assert torch.allclose(ee_in_trunk, torch.tensor([0.4883, 0.0, 0.4177]), atol=1e-3)
    feet_in_trunk = flat_sim.foot_pos()[0] - root
    expected = torch.tensor([[0.1725, -0.1574, -0.3018], [0.1725, 0.1574, -0.3018],
                             [-0.2037, -0.1574, -0.3018], [-0.2037, 0.1574, -0.3018]])
    assert torch.allclose(feet_in_trunk, expected, atol=1e-3)


def test_total_mass_equals_published_sum(flat_sim: WidowGo1Sim) -> None:
    # robot_facts B.5: Go1 of the authors' widowGo1.urdf 12.013 kg + arm 2.134879 kg (dummies negligible).
    assert flat_sim.total_mass == pytest.approx(12.013 + 2.134879, abs=1e-3)


@pytest.mark.parametrize("terrain", [FLAT, ROUGH], ids=["flat", "rough"])
def test_stands_for_two_seconds(terrain: TerrainCfg) -> None:
    sim = WidowGo1Sim(SimCfg(num_envs=8, terrain=terrain))
    g = torch.Generator().manual_seed(3)
    xy = (torch.rand(8, 2, generator=g) - 0.5) * 4.0
    _place(sim, xy)
    lo, hi = ROBOT.stand_height_range()
    contact = torch.zeros(8, 4)
    for step in range(STEPS_2S):
        sim.step()
        assert torch.all(sim.torques.abs() <= sim.effort_limit + 1e-5)
        if step >= STEPS_2S - 25:  # the last 0.5 s
            contact += sim.foot_contact().float() / 25
    roll, pitch = _roll_pitch(sim.root_quat)
    assert torch.all(roll.abs() < 0.2) and torch.all(pitch.abs() < 0.2)
    # Height over the ground the feet stand on (on rough terrain the ground under the trunk is not what holds it).
    feet = sim.foot_pos()
    height = sim.root_pos[:, 2] - sim.terrain_height(feet[..., :2]).mean(-1)
    assert torch.all((height > lo) & (height < hi)), height
    # Every foot on the ground in the last 0.5 s (on the heightfield a foot's contact chatters now and then: 80 %)
    assert torch.all(contact >= (0.8 if terrain.kind == "rough" else 1.0)), contact
    # Feet rest on the ground: the sphere bottom sits at the terrain height under it.
    gap = feet[..., 2] - ROBOT.foot_radius - sim.terrain_height(feet[..., :2])
    assert torch.all(gap.abs() < 0.01), gap
    # Standing uses a handful of contacts per world on a plane (one per foot); on the heightfield Newton's pipeline
    # reports every triangle within the detection gap of a foot (measured: 30 a world), well inside the buffer.
    per_world = 12 if terrain.kind == "flat" else 0.75 * sim.cfg.contact.nconmax_per_world
    assert int(sim.contact_count()) <= per_world * sim.num_envs
    # The feet carry the robot's weight.
    assert sim.foot_forces[..., 2].sum(-1).mean() == pytest.approx(sim.total_mass * 9.81, rel=0.1)


def test_emulated_foot_sensor_reads_net_force_not_support(flat_sim: WidowGo1Sim) -> None:
    """Standing at rest, each foot carries about a quarter of the weight (~35 N) while its force sensor, the net force
    on the 0.06 kg foot, reads about zero; dropped from 5 cm, the landing reads a spike.

    The spike's size is set by the contact's softness: the feet land at about 1 m/s and MuJoCo's default contact
    (time constant 0.02 s) stops them over 3-4 substeps, so m a peaks at about 5.4 N within a substep and about 3 N
    at the policy-rate sample read here (measured, 2026-12-17; a rigid contact, as in the reference's simulator,
    stops a foot within one substep and reads about 0.06 x 1 / 0.005 = 12 N). At rest it reads about 1 mN.
    """
    _place(flat_sim, torch.zeros(8, 2))
    for _ in range(STEPS_2S):
        flat_sim.step()
    support = flat_sim.foot_forces.norm(dim=-1)  # (N, 4)
    sensor = flat_sim.foot_sensor_forces.norm(dim=-1)
    assert torch.all((support > 20.0) & (support < 55.0)), support
    assert support.mean() == pytest.approx(flat_sim.total_mass * 9.81 / 4.0, rel=0.1)
    assert torch.all(sensor <= 2.0), sensor
    # A settled stand, lifted 5 cm and released: the feet hit the ground at about 1 m/s.
    pose = torch.cat((flat_sim.root_pos, flat_sim.root_quat), dim=-1).clone()
    pose[:, 2] += 0.05
    q, qd = flat_sim.joint_pos.clone(), torch.zeros_like(flat_sim.joint_vel)
    flat_sim.reset_worlds(torch.ones(8, dtype=torch.bool), pose, torch.zeros(8, 6), q, qd)
    peak = torch.zeros(8, ROBOT.num_legs)
    for _ in range(25):
        flat_sim.step()
        peak = torch.maximum(peak, flat_sim.foot_sensor_forces.norm(dim=-1))
    assert torch.all(peak.amax(-1) > 2.0), peak
    assert torch.all(peak.amax(-1) > 100.0 * sensor.amax(-1)), (peak, sensor)
    assert torch.all(flat_sim.foot_contact())


def test_pd_tracks_commanded_offset_with_expected_sign(flat_sim: WidowGo1Sim) -> None:
    _place(flat_sim, torch.zeros(8, 2))
    waist = ROBOT.actuated_joints.index("widow_waist")
    thigh = ROBOT.actuated_joints.index("FR_thigh_joint")
    target = flat_sim.default_q.repeat(8, 1)
    target[:4, waist] += 0.5
    target[4:, waist] -= 0.5
    target[:, thigh] += 0.2
    flat_sim.q_target.copy_(target)
    for _ in range(50):
        flat_sim.step()
        assert torch.all(flat_sim.torques.abs() <= flat_sim.effort_limit + 1e-5)
    q = flat_sim.joint_pos
    assert torch.all(q[:4, waist] > 0.3) and torch.all(q[4:, waist] < -0.3)
    assert torch.all(q[:, thigh] > ROBOT.default_leg_pos[thigh] + 0.05)
    flat_sim.q_target.copy_(flat_sim.default_q.repeat(8, 1))


def test_reset_of_a_subset_leaves_the_others_untouched(flat_sim: WidowGo1Sim) -> None:
    _place(flat_sim, torch.zeros(8, 2))
    for _ in range(5):
        flat_sim.step()
    before_q = flat_sim._joint_q.clone()
    before_qd = flat_sim._joint_qd.clone()
    before_body = flat_sim._body_q.clone()
    mask = torch.zeros(8, dtype=torch.bool)
    mask[[1, 6]] = True
    pose = torch.zeros(8, 7)
    pose[:, 0] = 2.0
    pose[:, 2] = 0.5
    pose[:, 6] = 1.0
    vel = torch.full((8, 6), 0.05)
    q, qd = _default_joint_state(8, flat_sim)
    flat_sim.reset_worlds(mask, pose, vel, q, qd)
    keep = ~mask
    assert torch.equal(flat_sim._joint_q[keep], before_q[keep])
    assert torch.equal(flat_sim._joint_qd[keep], before_qd[keep])
    assert torch.equal(flat_sim._body_q[keep], before_body[keep])
    assert torch.allclose(flat_sim.root_pos[mask], torch.tensor([2.0, 0.0, 0.5]))
    assert torch.allclose(flat_sim.joint_pos[mask], q[mask])
    # Body poses of the reset worlds follow from the new joint state.
    assert torch.allclose(flat_sim.body_pos[mask, flat_sim.body_idx.base], torch.tensor([2.0, 0.0, 0.5]))


def test_same_seed_gives_the_same_trajectory() -> None:
    def run() -> torch.Tensor:
        sim = WidowGo1Sim(SimCfg(num_envs=2, terrain=FLAT))
        g = torch.Generator().manual_seed(0)
        out = []
        for _ in range(20):
            sim.q_target.copy_(sim.default_q + 0.2 * torch.randn(2, ROBOT.num_actuated, generator=g))
            sim.step()
            out.append(sim._joint_q.clone())
        return torch.stack(out)

    assert torch.equal(run(), run())


def test_friction_and_mass_randomization_reach_the_solver(flat_sim: WidowGo1Sim) -> None:
    friction = torch.linspace(0.25, 2.0, 8)
    flat_sim.set_friction(friction)
    mu = flat_sim.model.shape_material_mu.numpy()[: 8 * flat_sim._shapes_per_world].reshape(8, -1)
    assert mu[3, flat_sim._foot_shapes[0]] == pytest.approx(float(friction[3]))
    base_mass = flat_sim.model.body_mass.numpy().reshape(8, -1)[:, flat_sim.body_idx.base].copy()
    nominal_com_y = flat_sim.model.body_com.numpy().reshape(8, -1, 3)[:, flat_sim.body_idx.base, 1].copy()
    added = torch.linspace(-0.5, 2.5, 8)
    flat_sim.set_body_randomization(added, torch.zeros(8, 3), torch.full((8,), 0.1))
    new_mass = flat_sim.model.body_mass.numpy().reshape(8, -1)
    assert new_mass[:, flat_sim.body_idx.base] == pytest.approx(base_mass + added.numpy(), abs=1e-5)
    total = new_mass.sum(axis=1)
    assert total == pytest.approx(flat_sim.total_mass + added.numpy() + 0.1, abs=1e-4)
    # A COM offset of the arm base link (0.539 kg) moves the merged trunk's COM by m_ab d / M_total.
    offset = torch.zeros(8, 3)
    offset[:, 1] = 0.15
    flat_sim.set_body_randomization(torch.zeros(8), offset, torch.zeros(8))
    com_y = flat_sim.model.body_com.numpy().reshape(8, -1, 3)[:, flat_sim.body_idx.base, 1]
    m_trunk = base_mass[0]
    assert com_y - nominal_com_y == pytest.approx(ROBOT.arm_base_mass * 0.15 / m_trunk, rel=1e-4)
    flat_sim.set_body_randomization(torch.zeros(8), torch.zeros(8, 3), torch.zeros(8))
    flat_sim.set_friction(torch.ones(8))


def test_bad_input_raises_clear_errors(tmp_path) -> None:
    with pytest.raises(ConfigError, match=r"^--env\.sim\.urdf-path"):
        SimCfg(urdf_path=str(tmp_path / "missing.urdf"))
    with pytest.raises(ConfigError, match=r"^--env\.sim\.num-envs.*\[1"):
        SimCfg(num_envs=0)
    with pytest.raises(ConfigError, match=r"^--env\.sim\.device"):
        SimCfg(device="tpu")
    with pytest.raises(ConfigError, match=r"^--env\.sim\.physics-dt"):
        SimCfg(physics_dt=-0.01)
    with pytest.raises(ConfigError, match=r"^--env\.sim\.pd\.finger-opening"):
        SimCfg(pd=PDCfg(finger_opening=1.0))
    with pytest.raises(ConfigError, match=r"^--env\.sim\.contact\.nconmax-per-world"):
        SimCfg(contact=ContactCfg(nconmax_per_world=0))
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match=r"sim\.device"):
            WidowGo1Sim(SimCfg(num_envs=1, device="cuda:7", terrain=FLAT))
    assert math.isfinite(ROBOT.stand_height_range()[0])


def test_no_cuda_driver_line_on_import() -> None:
    """Importing the simulator on a machine without a CUDA driver prints nothing to stderr (Warp's native
    'no CUDA driver' line is dropped), yet Warp is initialized and runs on the CPU."""
    import subprocess
    import sys

    from legged_manip.sim.simulator import NO_CUDA_DRIVER_LINE

    code = "import legged_manip.sim.simulator, warp as wp; print(wp.get_device('cpu'))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert r.stdout.strip() == "cpu"
    assert NO_CUDA_DRIVER_LINE not in r.stderr


def test_a_description_passed_in_builds_the_worlds() -> None:
    """The simulator builds from the description object it is given (not from module constants): a changed start
    height, default pose and leg gain show up in the built worlds."""
    import dataclasses

    legs = list(ROBOT.default_leg_pos)
    legs[1] = 0.9  # FR thigh
    other = dataclasses.replace(ROBOT, init_base_height=0.5, default_leg_pos=tuple(legs))
    sim = WidowGo1Sim(SimCfg(num_envs=1, terrain=FLAT, pd=PDCfg(leg_kp=40.0)), robot=other)
    assert sim.robot is other
    assert float(sim.root_pos[0, 2]) == pytest.approx(0.5, abs=1e-6)
    assert float(sim.default_q[1]) == pytest.approx(0.9) and float(sim.joint_pos[0, 1]) == pytest.approx(0.9)
    assert float(sim.nominal_kp[0]) == 40.0
    with pytest.raises(RuntimeError, match="differs from robot"):
        WidowGo1Sim(SimCfg(num_envs=1, terrain=FLAT),
                    robot=dataclasses.replace(ROBOT, arm_joints=tuple(reversed(ROBOT.arm_joints))))


def test_warm_up_leaves_the_state_as_it_was(flat_sim: WidowGo1Sim) -> None:
    """A warm-up step is undone: positions and velocities after it equal those before; the foot readings restart."""
    _place(flat_sim, torch.zeros(8, 2))
    for _ in range(5):
        flat_sim.step()
    q, qd = flat_sim._joint_q.clone(), flat_sim._joint_qd.clone()
    flat_sim.warm_up()
    torch.testing.assert_close(flat_sim._joint_q, q)
    torch.testing.assert_close(flat_sim._joint_qd, qd)
    assert torch.all(flat_sim.foot_sensor_forces == 0.0)


def test_graph_warm_up_leaves_the_state_as_built() -> None:
    """The CUDA graph's warm-up (``_capture`` without the recording, the CPU's run of that path) puts the state back:
    the first step after it equals a fresh sim's first step (the graph once started a policy step ahead, 6.4e-3 rad
    apart after one step)."""
    cfg = SimCfg(num_envs=2, terrain=FLAT)
    warmed, fresh = WidowGo1Sim(cfg), WidowGo1Sim(cfg)
    q0, qd0 = warmed._joint_q.clone(), warmed._joint_qd.clone()
    warmed._capture(record=False)
    assert warmed._graph is None
    torch.testing.assert_close(warmed._joint_q, q0, rtol=0.0, atol=0.0)
    torch.testing.assert_close(warmed._joint_qd, qd0, rtol=0.0, atol=0.0)
    for sim in (warmed, fresh):
        sim.q_target[:, 2] = -1.2  # a target off the default pose, so that the step moves the joints
        sim.step()
    assert float((warmed._joint_q - fresh._joint_q).abs().max()) < 1e-6
