# Walking on the paper's terrain: which change makes the default task walk (the comparison behind its defaults).
# Three arms of the paper preset, 300 iterations each, side by side on one GPU (three concurrent runs on cuda:0), 1 seed:
#   sensor                 the default task: the reference's foot-sensor penalty, rough ground everywhere
#   curriculum             + the terrain curriculum (10 rows, flat to the paper's amplitude)
#   curriculum_per_stream  + per-stream advantage normalization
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
  curriculum: ["--env.curriculum.enabled", "--env.sim.terrain.levels", "10"]
  curriculum_per_stream: ["--env.curriculum.enabled", "--env.sim.terrain.levels", "10",
                          "--agent.algorithm.advantage-normalization", "per_stream"]
seeds: [1]
devices: ["cuda:0", "cuda:0", "cuda:0"]
