# Regularized Online Adaptation against RMA and the expert at CPU scale, on the recipe that walks on two cores (the
# cpu-mujoco preset, the base velocity in the critic, v_x tracking at 4x and yaw tracking at 1.2: the weights of
# sweeps/advantage_mixing_cpu.yaml), 1000 iterations a run (1.02e7 samples), 1 seed, one after the other:
#   roa     the default algorithm; the paper's lambda schedule (0 until 5000 of 10000 iterations, then a ramp to 1
#           by 10000) compressed in proportion: 0 until 500, 1 by 1000
#   rma     lambda = 0 throughout; afterwards phi is fitted again on the frozen policy, RMA's second phase:
#               python -m legged_manip.train --resume logs/sweeps/roa_rma_expert_cpu/rma_seed1 \
#                   --agent.algorithm.adaptation-interval 1 --agent.max-iterations 1100
#   expert  no phi: every update a PPO update on mu's latent (privileged e_t), the upper bound
#
#     OMP_NUM_THREADS=1 nice -n 10 python -m legged_manip.sweep sweeps/roa_rma_expert_cpu.yaml --no-aggregate
#
# beta (advantage mixing) keeps the task's ramp over 3000 updates in all three runs (0.33 at iteration 999), unlike
# sweeps/advantage_mixing_cpu.yaml's 300: the three modes share it, so their phi - mu gaps compare.
#
# Two runs train at once (devices: cpu twice, each a train subprocess logging to <run>.log): a run leaves its
# two cores half idle (the PPO update, one thread, about as long as the rollout, while the MuJoCo workers wait), so
# two together train about 1.6-2x the samples per second of one (2,550 alone; 2,260 + 1,880 side by side,
# measured on two vCPUs). With one device the runs train one after the other in the sweep's process.
#
# Then the gap between deployment with phi and with mu of each run, and the command following with each latent:
#     python -m legged_manip.evaluate latents logs/sweeps/roa_rma_expert_cpu/*_seed1 --worlds 512   # each run's backend
# (512 worlds, about 3 min a run on two cores: at 32 the gap's noise, +-0.03 per step, hides every gap measured)
#     python -m legged_manip.evaluate commands logs/sweeps/roa_rma_expert_cpu/roa_seed1 --backend mujoco --latent mu
name: roa_rma_expert_cpu
task: widow_go1
base: ["--preset", "cpu-mujoco", "--agent.max-iterations", "1000",
       "--env.critic-base-velocity", "--env.rewards.terms.tracking-lin-vel-x-l1.weight", "2.0",
       "--env.rewards.terms.tracking-ang-vel-yaw-exp.weight", "1.2"]
variants:
  roa: ["--agent.algorithm.roa-lambda-schedule.begin-step", "500",
        "--agent.algorithm.roa-lambda-schedule.duration", "500"]
  rma: ["--agent.algorithm.mode", "rma"]
  expert: ["--agent.algorithm.mode", "expert"]
seeds: [1]
devices: ["cpu", "cpu"]
