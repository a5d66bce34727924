- started: '2026-12-21T04:04:45+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --init-from
    logs/cpu_mujoco/critic_velocity_x4_flat/model_2999.pt --env.rewards.terms.tracking-lin-vel-x-l1.weight
    2.0 --env.critic-base-velocity --env.rewards.terms.tracking-ang-vel-yaw-exp.weight
    1.2 --env.rewards.penalty-ramp-steps 0 --agent.max-iterations 1500 --run-dir logs/cpu_mujoco/yaw_x8_from3000
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
