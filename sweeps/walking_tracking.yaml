# Why the task stands instead of walking: does the critic need to see the base's velocity? Three arms on flat
# ground, side by side on one GPU, the same seed, at legged_gym's batch (4096 envs x 24 steps: more updates per
# GPU-minute than the paper's 5000 x 40):
#   per_stream_flat          the task's reward streams (loco clipped at 0, penalties ramped in over 8000 steps) +
#                            per-stream advantage normalization + rsl-rl's adaptive learning rate (1e-3, desired KL
#                            0.01): arm (b) of sweeps/walking.yaml, the recipe of the CPU run that learned to stand
#   critic_velocity_flat     the same with the base velocity appended to the critic's input
#                            (--env.critic-base-velocity): nothing the critic reads measures the base's velocity
#                            (s_t and e_t, as in the reference code), so the value of tracking a command is noise to
#                            it and the loco advantages cannot credit a gait
#   critic_velocity_x4_flat  critic_velocity_flat with the v_x tracking term at 4x its reference weight (0.5 -> 2.0):
#                            the scripted trot then earns 2.7x what standing earns at a 0.5 m/s command instead of
#                            1.08x (docs/fidelity.md, "Is walking worth it?")
# One slice per GPU lease (SIGINT saves every run's checkpoint; the next slice resumes them):
#
#     bash sweeps/gpu_slice.sh walking_tracking 480 $OUT
#
# Compare metrics.csv (vel_error_per_step against 0.86 for standing still, episode_steps, leg_action_change) and
# `python -m legged_manip.evaluate commands <run> --device cuda:0` of each.
name: walking_tracking
task: widow_go1
base: ["--preset", "paper", "--env.sim.num-envs", "4096", "--agent.num-steps-per-env", "24",
       "--agent.max-iterations", "1500", "--env.sim.terrain.kind", "flat",
       "--agent.algorithm.advantage-normalization", "per_stream",
       "--agent.algorithm.schedule", "adaptive", "--agent.algorithm.desired-kl", "0.01",
       "--agent.algorithm.learning-rate", "1e-3"]
variants:
  per_stream_flat: []
  critic_velocity_flat: ["--env.critic-base-velocity"]
  critic_velocity_x4_flat: ["--env.critic-base-velocity", "--env.rewards.terms.tracking-lin-vel-x-l1.weight", "2.0"]
seeds: [1]
devices: ["cuda:0", "cuda:0", "cuda:0"]
