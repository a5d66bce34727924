# The CPU chain's walking-and-turning recipe at GPU scale (legged_gym's batch, 4096 envs x 24 steps), from scratch on
# the fixed physics, flat ground against the paper's rough ground with the terrain curriculum:
#   the base velocity in the critic, v_x tracking at 4x (0.5 -> 2.0), yaw tracking at 1.2 with a sharper kernel
#   (sigma 0.3), the penalties on from the start, and a quarter of the velocity commands pure turns
#   (--env.commands.velocity.turn-in-place-share 0.25, a deviation from the reference sampling: docs/fidelity.md)
#   turn_flat    flat ground
#   turn_rough   the paper's rough ground, every env starting on the flat row and moving up by its walking
# One slice per GPU lease (SIGINT saves every run's checkpoint; the next slice resumes them):
#
#     bash sweeps/gpu_slice.sh walking_turning 300 $OUT
#
# Compare with the CPU chain (resources/runs/cpu_mujoco/yaw_sigma0p3) at equal samples: metrics.csv and
# `python -m legged_manip.evaluate commands <run> --backend mujoco`.
name: walking_turning
task: widow_go1
base: ["--preset", "paper", "--env.sim.num-envs", "4096", "--agent.num-steps-per-env", "24",
       "--agent.max-iterations", "1500",
       "--agent.algorithm.advantage-normalization", "per_stream",
       "--agent.algorithm.schedule", "adaptive", "--agent.algorithm.desired-kl", "0.01",
       "--agent.algorithm.learning-rate", "1e-3",
       "--env.critic-base-velocity", "--env.rewards.terms.tracking-lin-vel-x-l1.weight", "2.0",
       "--env.rewards.terms.tracking-ang-vel-yaw-exp.weight", "1.2",
       "--env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma", "0.3",
       "--env.rewards.penalty-ramp-steps", "0", "--env.commands.velocity.turn-in-place-share", "0.25"]
variants:
  turn_flat: ["--env.sim.terrain.kind", "flat"]
  turn_rough: ["--env.sim.terrain.kind", "rough", "--env.sim.terrain.levels", "10", "--env.curriculum.enabled"]
seeds: [1]
devices: ["cuda:0", "cuda:0"]
