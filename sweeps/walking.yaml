# Walking on the paper's terrain: which change makes the default task walk (the comparison behind its defaults).
# Three arms of the paper preset, 300 iterations each, side by side on one GPU (three concurrent runs on cuda:0), 1 seed:
#   sensor           the default task: the reference's foot-sensor penalty, rough ground everywhere
#   per_stream_ramp  + per-stream advantage normalization (the loco advantages are about 6x smaller than the manip
#                    ones under joint normalization, so the leg head mostly follows the EE) + the penalties ramped in
#                    over 80000 policy steps (2000 iterations) instead of 8000: with the full energy weight a crude
#                    trot at 0.6 m/s earns about as much loco reward as standing still at a 0.5 m/s command
#                    (docs/fidelity.md, "Is walking worth it?")
#   all              + the terrain curriculum (10 rows, flat to the paper's amplitude)
# Run it in slices that fit a GPU lease; SIGINT saves every run's checkpoint and a second call resumes them:
#
#     timeout -s INT 480 python -m legged_manip.sweep sweeps/walking.yaml --no-aggregate
#
# Compare metrics.csv of the runs: episode_steps, vel_error_per_step, ee_error_cm, leg_action_change,
# terrain_level, std_leg, term_tilt (docs/fidelity.md).
name: walking
task: widow_go1
base: ["--preset", "paper", "--agent.max-iterations", "300"]
variants:
  sensor: []
  per_stream_ramp: ["--agent.algorithm.advantage-normalization", "per_stream",
                    "--env.rewards.penalty-ramp-steps", "80000"]
  all: ["--agent.algorithm.advantage-normalization", "per_stream", "--env.rewards.penalty-ramp-steps", "80000",
        "--env.curriculum.enabled", "--env.sim.terrain.levels", "10"]
seeds: [1]
devices: ["cuda:0", "cuda:0", "cuda:0"]
