# Does the task walk when walking pays? Three arms on flat ground, side by side on one GPU, the same seed, at
# legged_gym's batch (4096 envs x 24 steps: more updates per GPU-minute than the paper's 5000 x 40):
#   per_stream_flat    the task's reward streams (loco clipped at 0, penalties ramped in over 8000 steps) +
#                      per-stream advantage normalization + rsl-rl's adaptive learning rate (1e-3, desired KL 0.01):
#                      arm (b) of sweeps/walking.yaml, the recipe of the CPU run that learned to stand
#   tracking_x4_flat   the same with the v_x tracking term 4x its reference weight (0.5 -> 2.0): the scripted trot
#                      then earns 2.7x what standing earns at a 0.5 m/s command instead of 1.08x (docs/fidelity.md,
#                      "Is walking worth it?"); every other term as the task has it
#   air_time_flat      tracking_x4_flat + legged_gym's feet_air_time term (weight 2.0, target 0.25 s) and the tilt
#                      terminations at 0.5 rad instead of 0.2: stepping pays while a command is active, and a
#                      stumble while learning to step no longer ends the episode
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
  tracking_x4_flat: ["--env.rewards.terms.tracking-lin-vel-x-l1.weight", "2.0"]
  air_time_flat: ["--env.rewards.terms.tracking-lin-vel-x-l1.weight", "2.0",
                  "--env.rewards.terms.feet-air-time.weight", "2.0",
                  "--env.termination.roll-limit", "0.5", "--env.termination.pitch-limit", "0.5"]
seeds: [1]
devices: ["cuda:0", "cuda:0", "cuda:0"]
