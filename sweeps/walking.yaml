# Walking with the reference foot sensor: which recipe makes the default task walk (the comparison behind its
# defaults). Three arms of the paper preset, 300 iterations each, side by side on one GPU (three concurrent runs on
# cuda:0), the same seed:
#   reference_flat     flat ground, the reference code's reward streams as released: no stream clipped at 0
#                      (--env.rewards.positive-streams with no value) and the penalties at full weight from the
#                      first step (--env.rewards.penalty-ramp-steps 0): what the authors trained (their field is
#                      flat ahead of a 5 m rough strip, reference_impl.md section 6.1)
#   per_stream_flat    flat ground, the task's streams (loco clipped at 0, penalties ramped in over 8000 steps) +
#                      per-stream advantage normalization (under joint normalization the loco advantages are about
#                      6x smaller than the manip ones, so the leg head mostly follows the EE) + rsl-rl's adaptive
#                      learning rate (1e-3, desired KL 0.01): the fastest way to a gait. (With the reference streams
#                      instead, the CPU preset of this recipe learned to end its episodes within 33 iterations: a
#                      negative per-step loco reward pays falling; docs/results.md.)
#   rough_curriculum   the paper's rough ground with the terrain curriculum (10 rows, flat to the paper's
#                      amplitude), per-stream normalization and the penalties ramped in over 80000 policy steps
#                      (2000 iterations) instead of 8000 (docs/fidelity.md, "Is walking worth it?")
# Run it in slices that fit a GPU lease; SIGINT saves every run's checkpoint and a second call resumes them:
#
#     timeout -s INT 480 python -m legged_manip.sweep sweeps/walking.yaml --no-aggregate
#
# Compare metrics.csv of the runs: episode_steps, vel_error_per_step, ee_error_cm, leg_action_change,
# terrain_level, std_leg, term_tilt, and `python -m legged_manip.evaluate commands` of each (docs/fidelity.md).
name: walking
task: widow_go1
base: ["--preset", "paper", "--agent.max-iterations", "300"]
variants:
  reference_flat: ["--env.sim.terrain.kind", "flat", "--env.rewards.positive-streams",
                   "--env.rewards.penalty-ramp-steps", "0"]
  per_stream_flat: ["--env.sim.terrain.kind", "flat",
                    "--agent.algorithm.advantage-normalization", "per_stream",
                    "--agent.algorithm.schedule", "adaptive", "--agent.algorithm.desired-kl", "0.01",
                    "--agent.algorithm.learning-rate", "1e-3"]
  rough_curriculum: ["--agent.algorithm.advantage-normalization", "per_stream",
                     "--env.rewards.penalty-ramp-steps", "80000",
                     "--env.curriculum.enabled", "--env.sim.terrain.levels", "10"]
seeds: [1]
devices: ["cuda:0", "cuda:0", "cuda:0"]
