- started: '2026-12-25T16:51:59+00:00'
  command: python -m legged_manip.train widow_go1 --preset cpu-mujoco --init-from
    logs/cpu_mujoco/rough_tip40_1/model_250.pt --env.rewards.terms.tracking-lin-vel-x-l1.weight
    3.0 --env.critic-base-velocity --env.rewards.terms.tracking-ang-vel-yaw-exp.weight
    2.0 --env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma 0.3 --env.rewards.penalty-ramp-steps
    0 --env.commands.velocity.turn-in-place-share 0.4 --env.rewards.terms.feet-air-time.weight
    2.0 --env.rewards.terms.tracking-lin-vel-x-l1.params.zero-command-scale 0.25 --agent.algorithm.mirror-loss-coef
    3.0 --env.rewards.terms.stance-under-command.weight -0.6 --agent.algorithm.beta-schedule.start
    1.0 --env.commands.ee.world-fixed-share 1.0 --env.commands.ee.low-goal-share 0.2
    --env.rewards.terms.standing-drift.weight -1.0 --env.sim.terrain.kind rough --env.sim.terrain.levels
    2 --env.rewards.terms.arm-self-contact.weight -0.5 --env.termination.roll-limit
    0.4 --env.termination.pitch-limit 0.4 --env.rewards.terms.body-ground-contact.weight
    0.0 --env.rewards.terms.feet-clearance.weight 0.3 --no-init-from-std --agent.actor.init-std
    0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.2 0.2 0.2 0.2 0.2 0.2 --agent.actor.min-std
    0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.1 0.2 0.2 0.2 0.2 0.2 0.2 --env.policy-height-scan
    --env.policy-height-scan-scale 20 --env.critic-height-scan --agent.max-iterations
    600 --run-dir logs/cpu_mujoco/rough_tip40_back_1
  device: cpu
  device_name: cpu
  versions:
    torch: 2.13.0+cpu
    warp-lang: 1.20.1
    newton: 1.8.0
    mujoco: 3.17.0
    mujoco-warp: 3.17.0
    rsl-rl-lib: 6.1.0
