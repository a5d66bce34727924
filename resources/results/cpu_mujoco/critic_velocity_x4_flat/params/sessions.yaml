- started: '2026-12-20T22:23:45+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --env.rewards.terms.tracking-lin-vel-x-l1.weight
    2.0 --env.critic-base-velocity --run-dir logs/cpu_mujoco/critic_velocity_x4_flat
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
- started: '2026-12-20T23:20:19+00:00'
  command: python -m legged_manip.train --resume logs/cpu_mujoco/critic_velocity_x4_flat
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
- started: '2026-12-21T00:30:47+00:00'
  command: python -m legged_manip.train --resume logs/cpu_mujoco/critic_velocity_x4_flat
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
- started: '2026-12-21T03:35:58+00:00'
  command: python -m legged_manip.train --resume logs/cpu_mujoco/critic_velocity_x4_flat
    --agent.max-iterations 3000
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
