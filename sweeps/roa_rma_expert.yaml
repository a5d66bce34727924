# Regularized Online Adaptation against RMA and the expert (the main paper's adaptation claim), the same sample
# budget per run: the paper preset, 1000 iterations of 5000 envs x 40 steps (2e8 samples), 1 seed, side by side on
# one GPU.
#   roa     the default algorithm; the paper's lambda schedule (0 until 5000 of 10000 iterations, then a ramp to 1
#           by 10000) compressed in proportion to the budget: 0 until 500, 1 by 1000. With the paper's own
#           schedule lambda would stay 0 within 1000 iterations and ROA would be RMA.
#   rma     lambda = 0 throughout (phi fitted online, never pulling mu); afterwards phi is fitted again on the frozen
#           policy, RMA's second phase:
#               python -m legged_manip.train --resume logs/sweeps/roa_rma_expert/rma_seed1 \
#                   --agent.algorithm.adaptation-interval 1 --agent.max-iterations 1100
#   expert  no phi: every update a PPO update on mu's latent (privileged e_t), the upper bound
#
#     timeout -s INT 540 python -m legged_manip.sweep sweeps/roa_rma_expert.yaml --no-aggregate
#
# Then the gap between deployment with phi and with mu of each run:
#     python -m legged_manip.evaluate latents logs/sweeps/roa_rma_expert/*_seed1 --worlds 256 --device cuda:0
name: roa_rma_expert
task: widow_go1
base: ["--preset", "paper", "--agent.max-iterations", "1000"]
variants:
  roa: ["--agent.algorithm.roa-lambda-schedule.begin-step", "500",
        "--agent.algorithm.roa-lambda-schedule.duration", "500"]
  rma: ["--agent.algorithm.mode", "rma"]
  expert: ["--agent.algorithm.mode", "expert"]
seeds: [1]
devices: ["cuda:0", "cuda:0", "cuda:0"]
