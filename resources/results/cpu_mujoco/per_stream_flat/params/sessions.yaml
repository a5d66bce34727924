- started: '2026-12-20T19:00:35+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --run-dir logs/cpu_mujoco/per_stream_flat
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
