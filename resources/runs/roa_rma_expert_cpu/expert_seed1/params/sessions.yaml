- started: '2026-12-24T11:42:01+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --agent.max-iterations
    1000 --env.critic-base-velocity --env.rewards.terms.tracking-lin-vel-x-l1.weight
    2.0 --env.rewards.terms.tracking-ang-vel-yaw-exp.weight 1.2 --agent.algorithm.mode
    expert --agent.seed 1 --device cpu --run-dir logs/sweeps/roa_rma_expert_cpu/expert_seed1
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
