- started: '2026-12-25T05:13:11+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --init-from
    logs/cpu_mujoco/world_delta_1/model_100.pt --env.rewards.terms.tracking-lin-vel-x-l1.weight
    2.0 --env.critic-base-velocity --env.rewards.terms.tracking-ang-vel-yaw-exp.weight
    1.2 --env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma 0.3 --env.rewards.penalty-ramp-steps
    0 --env.commands.velocity.turn-in-place-share 0.25 --env.rewards.terms.feet-air-time.weight
    2.0 --env.rewards.terms.tracking-lin-vel-x-l1.params.zero-command-scale 0.25 --agent.algorithm.mirror-loss-coef
    1.0 --env.rewards.terms.stance-under-command.weight -0.6 --agent.algorithm.beta-schedule.start
    1.0 --env.commands.ee.world-fixed-share 1.0 --env.rewards.terms.tracking-ee-cartesian-exp.weight
    0.5 --env.rewards.terms.standing-drift.weight -2.0 --env.commands.ee.low-goal-share
    0.4 --env.control.arm-delta-range 2.1 1.8 1.0 2.1 1.7 2.1 --env.rewards.terms.standing-travel.weight
    -2.0 --agent.max-iterations 400 --run-dir logs/cpu_mujoco/world_travel_1
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
