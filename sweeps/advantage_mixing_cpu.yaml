# Supplementary Figure 2 at CPU scale: the unified policy trained with and without advantage mixing, 3 seeds each,
# from scratch, on the recipe that walks on two cores (the cpu-mujoco preset: MuJoCo C worlds, 256 envs x 40 steps,
# flat ground; the base velocity in the critic; v_x tracking at 4x its reference weight and yaw tracking at 1.2,
# the weights of the shipped CPU policy). 1000 iterations a run (1.02e7 samples); the mixing weight beta's ramp
# (0 -> 1 over 3000 updates in the reference code) compressed to the budget: 300 updates, as at the paper's scale
# 3000 of 10000. Runs train seed by seed:
#
#     OMP_NUM_THREADS=1 nice -n 10 python -m legged_manip.sweep sweeps/advantage_mixing_cpu.yaml
#
# Two runs train at once (devices: cpu twice, each a train subprocess logging to <run>.log): a run leaves its
# two cores half idle (the PPO update, one thread, about as long as the rollout, while the MuJoCo workers wait), so
# two together train about 1.6-2x the samples per second of one (2,550 alone; 2,260 + 1,880 side by side,
# measured on two vCPUs). With one device the runs train one after the other in the sweep's process.
#
# The sweep resumes unfinished runs; unfinished runs are kept under resources/runs/advantage_mixing_cpu/ between
# machines (copy them to logs/sweeps/advantage_mixing_cpu/ first), finished ones' metrics under
# resources/results/advantage_mixing/. `python -m legged_manip.sweep aggregate ... --publish` draws the figure.
name: advantage_mixing_cpu
task: widow_go1
base: ["--preset", "cpu-mujoco", "--agent.max-iterations", "1000",
       "--agent.algorithm.beta-schedule.duration", "300",
       "--env.critic-base-velocity", "--env.rewards.terms.tracking-lin-vel-x-l1.weight", "2.0",
       "--env.rewards.terms.tracking-ang-vel-yaw-exp.weight", "1.2"]
variants:
  mixing: ["--agent.algorithm.mixing"]
  no_mixing: ["--agent.algorithm.no-mixing"]
seeds: [1, 2, 3]
devices: ["cpu", "cpu"]
