- started: '2026-12-20T22:14:28+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --init-from
    logs/cpu_mujoco/tracking_x4_tilt05_flat --env.rewards.terms.tracking-lin-vel-x-l1.weight
    2.0 --env.termination.roll-limit 0.5 --env.termination.pitch-limit 0.5 --env.rewards.terms.feet-air-time.weight
    2.0 --env.rewards.penalty-ramp-steps 0 --run-dir logs/cpu_mujoco/air_time_from_tilt05
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
