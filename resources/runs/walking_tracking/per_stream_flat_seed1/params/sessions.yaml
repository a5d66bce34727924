- started: '2026-12-21T18:46:17+00:00'
  command: python -m legged_manip.train widow_go1 --preset paper --env.sim.num-envs
    4096 --agent.num-steps-per-env 24 --agent.max-iterations 1500 --env.sim.terrain.kind
    flat --agent.algorithm.advantage-normalization per_stream --agent.algorithm.schedule
    adaptive --agent.algorithm.desired-kl 0.01 --agent.algorithm.learning-rate 1e-3
    --agent.seed 1 --device cuda:0 --run-dir logs/sweeps/walking_tracking/per_stream_flat_seed1
  device: cuda:0
  device_name: NVIDIA H100 80GB HBM3
  versions:
    torch: 2.11.0
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
- started: '2026-12-21T18:53:40+00:00'
  command: python -m legged_manip.train --resume logs/sweeps/walking_tracking/per_stream_flat_seed1
  device: cuda:0
  device_name: NVIDIA H100 80GB HBM3
  versions:
    torch: 2.11.0
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
