"""The MuJoCo C backend (``--env.sim.backend mujoco``): its state conventions, and parity with the Newton simulator.

The tests that build only MuJoCo C worlds are fast (no kernel compiles); those that compare with Newton build a
Newton simulation on Warp's CPU device and are marked slow.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from confcheck import ConfigError
from legged_manip.robot import widow_go1
from legged_manip.sim.config import SimCfg, TerrainCfg
from legged_manip.sim.mujoco_backend import MujocoWorlds

ROBOT = widow_go1()
"""The robot of the default task."""
FLAT = TerrainCfg(kind="flat")
STEPS_2S = 100  # 2 s at the 50 Hz policy rate


def _worlds(n: int = 2, terrain: TerrainCfg = FLAT, **changes: object) -> MujocoWorlds:
    return MujocoWorlds(SimCfg(num_envs=n, backend="mujoco", terrain=terrain, **changes))


def _default_joints(n: int) -> tuple[torch.Tensor, torch.Tensor]:
    q = torch.tensor((*ROBOT.default_actuated_pos, ROBOT.finger_open, -ROBOT.finger_open)).repeat(n, 1)
    return q, torch.zeros(n, ROBOT.num_joints)


def _stand(sim, steps: int = STEPS_2S) -> None:
    for _ in range(steps):
        sim.step()


def _tilted_state(n: int) -> tuple[torch.Tensor, ...]:
    """A moving, tilted state: root 0.45 m up, 0.2 rad about an oblique axis, COM velocity and spin, joints off
    their defaults with velocities."""
    g = torch.Generator().manual_seed(3)
    axis = torch.tensor([0.3, -0.5, 0.8])
    axis = axis / axis.norm()
    half = 0.1
    quat = torch.cat((axis * math.sin(half), torch.tensor([math.cos(half)]))).repeat(n, 1)  # xyzw
    pose = torch.cat((torch.tensor([0.1, -0.2, 0.45]).repeat(n, 1), quat), dim=1)
    vel = torch.tensor([0.4, -0.1, 0.05, 0.3, -0.2, 0.6]).repeat(n, 1)
    q, _ = _default_joints(n)
    q = q + 0.1 * torch.randn(n, ROBOT.num_joints, generator=g) * torch.tensor([1.0] * 18 + [0.0, 0.0])
    qd = torch.randn(n, ROBOT.num_joints, generator=g) * torch.tensor([1.0] * 18 + [0.0, 0.0])
    return pose, vel, q, qd


def test_bad_device_is_refused_by_name() -> None:
    with pytest.raises(ConfigError, match=r"--env\.sim\.device.*'mujoco' backend"):
        SimCfg(backend="mujoco", device="cuda:0")


def test_reset_reads_back_the_state_it_was_given() -> None:
    """The views after a reset hold exactly the state given, in Newton's conventions: quaternion xyzw, the root's
    linear velocity that of its COM (world frame), so the trunk origin moves at v_com - w x (R c)."""
    sim = _worlds(2)
    pose, vel, q, qd = _tilted_state(2)
    sim.reset_worlds(torch.tensor([True, False]), pose, vel, q, qd)
    assert torch.allclose(sim.root_pos[0], pose[0, :3], atol=1e-6)
    assert torch.allclose(sim.root_quat[0], pose[0, 3:], atol=1e-6)
    assert torch.allclose(sim.root_ang_vel_w[0], vel[0, 3:], atol=1e-5)
    assert torch.allclose(sim._joint_qd[0, :3], vel[0, :3], atol=1e-5)
    assert torch.allclose(sim.joint_pos[0], q[0], atol=1e-6) and torch.allclose(sim.joint_vel[0], qd[0], atol=1e-5)
    # the origin's velocity, from the COM's by hand
    from legged_manip.math_utils import quat_rotate

    com_w = quat_rotate(pose[:1, 3:], sim._body_com[:1, sim.body_idx.base])
    expected = vel[:1, :3] - torch.cross(vel[:1, 3:], com_w, dim=-1)
    assert torch.allclose(sim.root_lin_vel_w[:1], expected, atol=1e-5)
    # world 1 kept its start: at rest, level
    assert torch.allclose(sim.root_quat[1], torch.tensor([0.0, 0.0, 0.0, 1.0]))
    assert float(sim._joint_qd[1].abs().max()) == 0.0


def test_stands_and_carries_its_weight() -> None:
    """Zero actions on flat ground: the base settles in the robot's stand range, the four feet carry its weight
    (the contact sensors' net force, world frame) and the emulated foot sensor reads about zero at rest."""
    sim = _worlds(2)
    _stand(sim)
    low, high = ROBOT.stand_height_range()
    assert low <= float(sim.root_pos[0, 2]) <= high
    weight = sim.total_mass * 9.81
    assert float(sim.foot_forces[0, :, 2].sum()) == pytest.approx(weight, rel=0.02)
    assert bool(sim.foot_contact().all())
    assert float(sim.foot_sensor_forces.norm(dim=-1).max()) < 0.5
    assert float(sim.root_lin_vel_w.norm(dim=-1).max()) < 0.01


def test_foot_sensor_spikes_on_landing() -> None:
    """A settled stand lifted 5 cm and released: at the policy-rate sample each foot's emulated sensor reads a spike
    of a few newtons at touchdown (the Newton simulator's test reads about 3 N with the same contact softness), more
    than 100 times what it reads at rest (``python -m legged_manip.bench.parity`` prints both)."""
    from legged_manip.bench.parity import landing

    r = landing("mujoco")
    assert r["resting"] < 0.01
    assert float(r["peak"].max()) > 2.0
    assert float(r["peak"].max()) > 100.0 * r["resting"]
    assert r["contact"]


def test_workers_do_not_change_the_result() -> None:
    """In this process or in two worker processes: the same worlds step to the same state, bit for bit (each world
    is its own MjData)."""
    states = []
    for workers in (1, 2):
        sim = _worlds(3, num_workers=workers)
        pose, vel, q, qd = _tilted_state(3)
        sim.reset_worlds(torch.ones(3, dtype=torch.bool), pose, vel, q, qd)
        g = torch.Generator().manual_seed(0)
        for _ in range(20):
            sim.q_target.copy_(sim.default_q + 0.2 * torch.randn(3, 18, generator=g))
            sim.step()
        states.append(torch.cat((sim._joint_q, sim._joint_qd, sim.foot_sensor_forces.flatten(1)), dim=1))
    assert torch.equal(states[0], states[1])


def test_randomization_changes_mass_friction_and_com() -> None:
    """The added base mass and the payload add to the robot's mass; a COM offset moves the trunk's COM by
    (m_arm_base + dm) d / m_trunk; friction is written to every robot geom of that world only."""
    sim = _worlds(2)
    base = sim.body_idx.base
    com_before = sim._body_com[:, base].clone()
    sim.set_body_randomization(torch.tensor([1.0, 0.0]), torch.tensor([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]),
                               torch.tensor([0.05, 0.0]))
    masses = [float(m.body_mass.sum()) for m in sim._models]
    assert masses[0] == pytest.approx(sim.total_mass + 1.05, abs=1e-9)
    assert masses[1] == pytest.approx(sim.total_mass, abs=1e-9)
    trunk_mass = float(sim._models[1].body_mass[sim.body_idx.base + 1])
    shift = float(sim._body_com[1, base, 0] - com_before[1, 0])
    assert shift == pytest.approx(ROBOT.arm_base_mass * 0.1 / trunk_mass, rel=1e-5)
    sim.set_friction(torch.tensor([0.3, 2.0]))
    assert sim._models[0].geom_friction[sim._robot_geoms, 0] == pytest.approx(0.3)
    assert sim._models[1].geom_friction[sim._robot_geoms, 0] == pytest.approx(2.0)
    _stand(sim, 25)  # the changed models still step
    assert bool(torch.isfinite(sim._joint_q).all())


def test_push_sets_the_com_velocity() -> None:
    """``set_root_velocity_xy`` sets the horizontal COM velocity of the masked worlds; the next step starts from it."""
    sim = _worlds(2)
    _stand(sim, 25)
    sim.set_root_velocity_xy(torch.tensor([[0.5, -0.5], [0.5, -0.5]]), torch.tensor([True, False]))
    assert torch.allclose(sim._joint_qd[0, :2], torch.tensor([0.5, -0.5]))
    assert float(sim._joint_qd[1, :2].abs().max()) < 0.01
    sim.step()
    assert float(sim._joint_qd[0, 0]) > 0.3 and float(sim._joint_qd[0, 1]) < -0.3


def test_rough_ground_is_the_terrain_samplers() -> None:
    """On rough ground a settled robot's feet rest on the heightfield where the terrain sampler puts it: within 1 cm
    (a loaded foot sinks about 4 mm into MuJoCo's soft contact, also on flat ground, and MuJoCo's triangles differ
    from the sampler's bilinear surface by millimetres), so both describe one ground."""
    sim = _worlds(2, terrain=TerrainCfg(kind="rough", size=(8.0, 8.0)))
    pose = torch.tensor([[0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0], [1.5, -1.0, 0.5, 0.0, 0.0, 0.0, 1.0]])
    q, qd = _default_joints(2)
    sim.reset_worlds(torch.ones(2, dtype=torch.bool), pose, torch.zeros(2, 6), q, qd)
    _stand(sim, 50)
    feet = sim.foot_pos()
    ground = sim.terrain_height(feet[..., :2])
    touching = sim.foot_contact()
    assert bool(touching.any())
    gap = (feet[..., 2] - ROBOT.foot_radius - ground)[touching]
    assert float(gap.abs().max()) < 0.01


def test_unstable_world_reads_nan_and_is_counted(tmp_path, monkeypatch) -> None:
    """A world whose physics blows up is reset by MuJoCo itself; the backend reports it as non-finite for that step
    (the env's non-finite check resets and counts it) and leaves the other worlds alone."""
    monkeypatch.chdir(tmp_path)  # MuJoCo's default handler would write MUJOCO_LOG.TXT here
    sim = _worlds(2)
    _stand(sim, 5)
    q, qd = _default_joints(2)
    pose = torch.cat((sim.root_pos, sim.root_quat), dim=-1).clone()
    sim.reset_worlds(torch.tensor([True, False]), pose, torch.zeros(2, 6), q, torch.full_like(qd, 1e12))
    sim.step()  # joint velocities far beyond anything the integrator can take
    assert int(sim.unstable_count) == 1
    assert bool(torch.isnan(sim.root_pos[0]).all())
    assert bool(torch.isfinite(sim.root_pos[1]).all())
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()  # the warning went to stderr only


def test_a_fresh_worlds_first_step_blow_up_is_reported(tmp_path, monkeypatch) -> None:
    """A world that blows up in its very first step (its clock still at 0, as after a reset) is reported, and so is
    a second blow-up of the same world (MuJoCo's reset clears its warning counters before it counts again)."""
    monkeypatch.chdir(tmp_path)
    sim = _worlds(2, num_workers=1)
    q, qd = _default_joints(2)
    pose = torch.cat((sim.root_pos, sim.root_quat), dim=-1).clone()
    for expected in (1, 2):
        sim.reset_worlds(torch.tensor([True, False]), pose, torch.zeros(2, 6), q, torch.full_like(qd, 1e12))
        sim.step()
        assert int(sim.unstable_count) == expected
        assert bool(torch.isnan(sim.root_pos[0]).all()) and bool(torch.isfinite(sim.root_pos[1]).all())
    sim.step()  # the world MuJoCo reset steps on as a healthy one
    assert int(sim.unstable_count) == 2
    sim.close()


# ------------------------------------------------------------------------------------------------------------------
# Parity with Newton (slow: builds the Newton simulation on Warp's CPU device)
# ------------------------------------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(("terrain", "pipeline", "height_tol"),
                         [("flat", "newton", 0.002), ("rough", "newton", 0.0015), ("rough", "mujoco", 0.006)])
def test_stand_matches_newton(terrain: str, pipeline: str, height_tol: float) -> None:
    """Zero actions for 2 s from 0.45 m above the ground at three places (``legged_manip.bench.parity.stand``), Newton
    with its own collision pipeline (the default) or MuJoCo-Warp's detection (``pipeline``): the base height over the
    ground within 2 mm of Newton's on flat ground (measured: 0.2991 m in all three) and on the rough heightfield
    within 1.5 mm with Newton's pipeline (measured: 0.6 mm), 6 mm with MuJoCo-Warp's (measured: 3.2 mm); every foot's
    load within 5 % on flat ground (measured: the same to 0.01 N) and within 2 N on rough ground with Newton's
    pipeline (measured: 0.5 N), where no total load of the last 0.5 s passes 1.05x the weight (MuJoCo-Warp's
    contacts chatter there: 180 N at the second place); the feet's total within 2 % with MuJoCo-Warp's."""
    from legged_manip.bench.parity import stand

    out = {"newton": stand("newton", terrain, pipeline), "mujoco": stand("mujoco", terrain)}
    assert torch.allclose(out["mujoco"]["height"], out["newton"]["height"], atol=height_tol)
    loads = {backend: r["loads"] for backend, r in out.items()}
    if terrain == "flat":
        assert torch.allclose(loads["mujoco"], loads["newton"], rtol=0.05)
    elif pipeline == "newton":
        assert torch.allclose(loads["mujoco"], loads["newton"], atol=2.0)
        weight = float(loads["mujoco"].sum(-1).mean())
        assert float(out["newton"]["peak"].max()) < 1.05 * weight
    else:  # four feet on uneven ground share the load in a way small differences change (measured: up to 4 N)
        assert torch.allclose(loads["mujoco"].sum(-1), loads["newton"].sum(-1), rtol=0.02)


@pytest.mark.slow
def test_observation_matches_newton_for_the_same_state() -> None:
    """The task env on either backend, the same seed and one set state: the same policy observation vector."""
    from legged_manip.envs.widow_go1_env import WidowGo1Env
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=2)
    obs = {}
    for backend in ("newton", "mujoco"):
        cfg = dataclasses.replace(base, sim=dataclasses.replace(base.sim, terrain=FLAT, backend=backend))
        env = WidowGo1Env(cfg)
        pose, vel, q, qd = _tilted_state(2)
        env.sim.reset_worlds(torch.ones(2, dtype=torch.bool), pose, vel, q, qd)
        obs[backend] = env._observations()["policy"]
    assert torch.allclose(obs["mujoco"], obs["newton"], atol=1e-4)


def test_the_rollout_ceiling_steps_the_backends_physics() -> None:
    """The bench's ceiling (MuJoCo's threaded rollout from the backend's states, ``bench.physics
    --rollout-threads``) steps the same physics as the backend: one policy step of each from the same state lands
    on the same joint positions."""
    import mujoco
    import numpy as np
    from mujoco import rollout

    from legged_manip.bench.physics import measure_rollout

    sim = MujocoWorlds(SimCfg(num_envs=3, device="cpu", terrain=TerrainCfg(kind="flat"), num_workers=1))
    sim.q_target.add_(0.1)
    sim.step()
    chunk = sim._chunks._local
    models = [chunk.models[w] for w in chunk.worlds]
    datas = [chunk.datas[w] for w in chunk.worlds]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.stack([np.empty(mujoco.mj_stateSize(models[0], spec)) for _ in datas])
    for k, (m, d) in enumerate(zip(models, datas, strict=True)):
        mujoco.mj_getState(m, d, state[k], spec)
    ctrl = np.stack([d.ctrl.copy() for d in datas])[:, None, :].repeat(sim.cfg.substeps, axis=1)
    with rollout.Rollout(nthread=2) as pool:
        out, _ = pool.rollout(models, [mujoco.MjData(models[0]) for _ in range(2)], state, ctrl)
    sim.step()
    qpos = np.stack([d.qpos.copy() for d in datas])
    assert np.abs(out[:, -1, 1:1 + models[0].nq] - qpos).max() < 1e-6  # FULLPHYSICS: time, then qpos
    sim.close()
    assert measure_rollout(2, "flat", 2, steps=3, warmup=1)["env_steps_per_s"] > 0.0
