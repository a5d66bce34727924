"""One robot in both simulators: the fused mass properties by hand, the two backends' MuJoCo models parameter by
parameter, and the same states stepped in both (``python -m legged_manip.bench.parity`` prints the same figures).

The tests of the URDF's fused bodies against MuJoCo C's compile are fast; those that build the Newton simulation on
Warp's CPU device share one sim of each backend and are marked slow.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch

from legged_manip.robot import widow_go1
from legged_manip.sim.inertia import MassProperties, fused_mass_properties, link_mass_properties, merge
from legged_manip.sim.mj_params import body_parameters, collision_pairs
from legged_manip.sim.mjcf import MujocoSimCfg, build_model

ROBOT = widow_go1()

TWO_LINKS = """<robot name="two">
  <link name="parent"><inertial><origin xyz="0 0 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="child"><inertial><origin xyz="0 0 0"/><mass value="1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <joint name="weld" type="fixed"><origin xyz="0 0 -0.3" rpy="0 0 1.5707963267948966"/>
    <parent link="parent"/><child link="child"/></joint>
</robot>"""


def test_fused_mass_properties_by_hand(tmp_path) -> None:
    """2 kg at the origin welded to 1 kg 0.3 m below, turned 90 degrees about z: 3 kg with its COM at z = -0.1; the
    parent's 0.01 + 2 x 0.1^2 about x and y, the child's turned (0.002, 0.001, 0.003) + 1 x 0.2^2 about x and y."""
    path = tmp_path / "two.urdf"
    path.write_text(TWO_LINKS)
    bodies = fused_mass_properties(path)
    assert set(bodies) == {"parent"}
    body = bodies["parent"]
    assert body.mass == pytest.approx(3.0)
    np.testing.assert_allclose(body.com, [0.0, 0.0, -0.1], atol=1e-12)
    np.testing.assert_allclose(body.inertia, np.diag([0.03 + 0.042, 0.03 + 0.041, 0.01 + 0.003]), atol=1e-12)


def test_fused_calf_by_hand() -> None:
    """A calf with its foot, from the URDF's numbers by hand: the foot's 0.06 kg sits 0.213 m below the knee, so
    about the merged COM the calf's Ixx is 0.0029392 + m_c d_c^2 + 9.6e-6 + m_f d_f^2 (0.00329 kg m^2, MuJoCo C's),
    not Newton 1.8.0's 0.00567 (the foot's inertia about the knee added to the calf's about its own COM)."""
    calf = fused_mass_properties(ROBOT.urdf_path)["FR_calf"]
    own = link_mass_properties(ROBOT.urdf_path)["FR_calf"]
    foot = link_mass_properties(ROBOT.urdf_path)["FR_foot"]
    m_c, z_c, m_f, z_f = own.mass, own.com, foot.mass, -0.213
    total = m_c + m_f
    com = (m_c * z_c + m_f * np.array([0.0, 0.0, z_f])) / total
    d_c, d_f = z_c - com, np.array([0.0, 0.0, z_f]) - com
    ixx = own.inertia[0, 0] + m_c * (d_c[1] ** 2 + d_c[2] ** 2) + foot.inertia[0, 0] + m_f * (d_f[1] ** 2 + d_f[2] ** 2)
    assert calf.mass == pytest.approx(total) and total == pytest.approx(0.191, abs=1e-6)
    assert calf.inertia[0, 0] == pytest.approx(ixx, rel=1e-9)
    assert calf.inertia[0, 0] == pytest.approx(0.00329, rel=0.01)
    naive = own.inertia[0, 0] + foot.inertia[0, 0] + m_f * z_f**2  # what the unfixed merge gives
    assert naive / calf.inertia[0, 0] > 1.6


def test_fused_bodies_match_mujoco_c() -> None:
    """Every body of the robot file fused here equals MuJoCo C's ``fusestatic`` compile of the same file: mass,
    COM and the full inertia tensor (MuJoCo stores principal moments and axes) to 1e-6."""
    ours = fused_mass_properties(ROBOT.urdf_path)
    theirs = body_parameters(build_model(ROBOT, MujocoSimCfg()))
    assert set(ours) == set(theirs)
    for name, p in ours.items():
        t = theirs[name]
        assert float(t["mass"]) == pytest.approx(p.mass, rel=1e-6), name
        np.testing.assert_allclose(t["com"], p.com, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(t["inertia"], p.inertia, atol=1e-6 * np.abs(p.inertia).max(), err_msg=name)


def test_merge_keeps_a_massless_child_out() -> None:
    """A frame-only child of zero mass changes nothing."""
    parent = MassProperties(1.0, np.array([0.1, 0.0, 0.0]), np.eye(3) * 1e-3)
    child = MassProperties(0.0, np.zeros(3), np.zeros((3, 3)))
    merged = merge(parent, child, np.eye(3), np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(merged.inertia, parent.inertia)
    np.testing.assert_allclose(merged.com, parent.com)


# ------------------------------------------------------------------------------------------------------------------
# Both backends (slow: builds the Newton simulation on Warp's CPU device)
# ------------------------------------------------------------------------------------------------------------------
KNOWN_DIFFERENCES = {
    ("joint widow_left_finger", "damping"): "the MuJoCo C backend's finger servo damps through the joint (implicit "
                                            "under Euler), Newton's through the servo (implicit under implicitfast)",
    ("joint widow_right_finger", "damping"): "the same, right finger",
}
"""The differences the parameter comparison finds, each with its reason; any other is a parity break."""


@pytest.fixture(scope="module")
def sims():
    from legged_manip.bench.parity import one_flat_world

    out = {backend: one_flat_world(backend) for backend in ("newton", "mujoco")}
    yield out
    out["mujoco"].close()


@pytest.mark.slow
def test_models_agree_body_by_body_and_joint_by_joint(sims) -> None:
    """Mass, COM, inertia, armature, damping, ranges, limit softness, contact softness and friction, the solver's
    options and the collision pairs: no difference beyond 2 % but the known ones; every Newton body's principal
    moments within 2 % of the URDF's fused ones."""
    from legged_manip.bench.parity import parameter_differences

    diffs = parameter_differences(sims["newton"], sims["mujoco"])
    assert {(d.item, d.field) for d in diffs} == set(KNOWN_DIFFERENCES), [(d.item, d.field, d.a, d.b) for d in diffs]
    fused = fused_mass_properties(ROBOT.urdf_path)
    newton = sims["newton"].mujoco_model
    for b in range(1, newton.nbody):
        name = mujoco.mj_id2name(newton, mujoco.mjtObj.mjOBJ_BODY, b).removeprefix(f"{ROBOT.name}_")
        np.testing.assert_allclose(np.sort(newton.body_inertia[b]), fused[name].principal_moments, rtol=0.02,
                                   err_msg=name)
    limits = newton.jnt_solref[newton.jnt_type != mujoco.mjtJoint.mjJNT_FREE]
    np.testing.assert_allclose(limits, np.tile([0.02, 1.0], (len(limits), 1)), rtol=1e-6)


@pytest.mark.slow
def test_newton_pipeline_tests_the_pairs_mujoco_c_does(sims) -> None:
    """Newton's collision pipeline (the Newton backend's default) tests exactly the body pairs MuJoCo C's filter lets
    touch, the ground's included: none of the jointed parent-child pairs Newton's fixed-joint collapse loses the
    filters of (measured before the fix: 12 extra, 35 N between the gripper and each finger at a stand), and the four
    pairs MuJoCo-Warp's own detection drops."""
    from legged_manip.bench.parity import one_flat_world, parameter_differences

    assert sims["newton"].newton_contacts
    theirs = collision_pairs(build_model(ROBOT, MujocoSimCfg()))
    assert sims["newton"].collision_body_pairs() == theirs
    assert ("FL_calf", "RR_hip") in theirs and ("FL_calf", "FL_thigh") not in theirs
    # MuJoCo-Warp's detection (contact.pipeline mujoco) reads Newton 1.8.0's contype / conaffinity encoding of the
    # filter instead, which drops those four pairs and nothing else
    mjw = one_flat_world("newton", "mujoco")
    pairs = [d for d in parameter_differences(mjw, sims["mujoco"]) if d.item == "collision pairs"]
    assert len(pairs) == 1 and pairs[0].a == [] and len(pairs[0].b) == 4 and ("FL_calf", "RR_hip") in pairs[0].b


@pytest.mark.slow
def test_same_state_same_step_in_the_air(sims) -> None:
    """One policy step in the air from the same moving state: every joint within 0.01 rad (measured: 1e-4)."""
    from legged_manip.bench.parity import in_air

    q = {b: in_air(s) for b, s in sims.items()}
    assert float((q["newton"] - q["mujoco"]).abs().max()) < 0.01


@pytest.mark.slow
def test_same_state_same_steps_into_the_joint_limits(sims) -> None:
    """Five policy steps driving every joint into a limit: within 0.01 rad (measured: 2.4e-3; 0.43 rad before the
    limits were one model); the limits hold in both (at most 0.15 rad past, MuJoCo's soft constraint)."""
    from legged_manip.bench.parity import LIMIT_INSET, into_limits

    q = {b: into_limits(s) for b, s in sims.items()}
    assert float((q["newton"] - q["mujoco"]).abs().max()) < 0.01
    model = build_model(ROBOT, MujocoSimCfg())
    upper = np.array([model.joint(j).range[1] for j in ROBOT.leg_joints])
    legs = q["newton"][:, : ROBOT.num_leg_joints].numpy()
    assert (legs.max(axis=0) > upper - LIMIT_INSET).all()  # they reached the limits
    assert (legs.max(axis=0) < upper + 0.15).all()


@pytest.mark.slow
def test_landing_peaks_agree_per_foot(sims) -> None:
    """A settled stand dropped 5 cm: each foot's emulated sensor peak within 10 % across the backends (measured:
    the same to 1e-4 N; FL 2.95 against 1.53 N while Newton's calves were 72 % too heavy in roll and pitch)."""
    from legged_manip.bench.parity import landing

    r = {b: landing(s) for b, s in sims.items()}
    assert all(v["contact"] for v in r.values())
    peak_n, peak_m = r["newton"]["peak"], r["mujoco"]["peak"]
    assert float(peak_m.min()) > 0.5
    assert float(((peak_n - peak_m).abs() / peak_m).max()) < 0.10


@pytest.mark.slow
def test_ground_touches_agree(sims) -> None:
    """A settled stand touches the ground with its feet only; the robot dropped on its right side comes to rest on
    its right hips and the gripper, the same bodies in both backends (measured: FR_hip, RR_hip, gripper_link)."""
    from legged_manip.bench.parity import STAND_STEPS, _reset_to_default

    touching = {}
    for backend, sim in sims.items():
        _reset_to_default(sim, torch.tensor([[0.0, 0.0, sim.robot.init_base_height, 0.0, 0.0, 0.0, 1.0]]),
                          torch.zeros(1, 6))
        for _ in range(STAND_STEPS):
            sim.step()
        assert not bool(sim.ground_touches(1.0).any()), backend
        side = math.sin(math.pi / 4)
        _reset_to_default(sim, torch.tensor([[0.0, 0.0, 0.25, side, 0.0, 0.0, side]]), torch.zeros(1, 6))
        for _ in range(STAND_STEPS):
            sim.step()
        touches = sim.ground_touches(1.0)[0]
        touching[backend] = {name for name, t in zip(sim.body_names, touches.tolist(), strict=True) if t}
    assert {"FR_hip", "RR_hip"} <= touching["mujoco"], touching
    assert touching["newton"] == touching["mujoco"]


@pytest.mark.slow
def test_contact_pairs_agree(sims) -> None:
    """The robot on its feet, the arm folded back onto the trunk (shoulder -1.88, elbow 1.6 rad): both backends
    report the upper arm on the trunk among the (arm link, body) pairs, the same pairs, and bodies_touching is their
    any()."""
    from legged_manip.bench.parity import _default_joints, _reset_to_default
    from legged_manip.robot import arm_and_body_indices

    pairs = {}
    for backend, sim in sims.items():
        robot = sim.robot
        arm, body = arm_and_body_indices(sim.body_names, robot)
        q = _default_joints(sim, 1)[0][0].clone()
        q[robot.arm_slice] = torch.tensor([0.0, -1.88, 1.6, 0.0, 0.0, 0.0])
        _reset_to_default(sim, torch.tensor([[0.0, 0.0, 0.33, 0.0, 0.0, 0.0, 1.0]]), torch.zeros(1, 6), q)
        sim.q_target[0] = q[: robot.num_actuated]
        for _ in range(3):
            sim.step()
        touching = sim.contact_pairs(arm, body)
        assert touching.shape == (1, len(arm), len(body))
        assert sim.bodies_touching(arm, body).tolist() == touching.flatten(1).any(dim=-1).tolist()
        pairs[backend] = {(sim.body_names[arm[i]], sim.body_names[body[j]]) for i, j in touching[0].nonzero().tolist()}
    assert ("upper_arm_link", "trunk") in pairs["mujoco"], pairs
    assert pairs["newton"] == pairs["mujoco"]
