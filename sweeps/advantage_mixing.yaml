# Advantage-mixing ablation (supplementary Fig. 2): the unified policy trained with and without advantage mixing,
# 3 seeds each, on the paper's task. Run with
#
#     python -m legged_manip.sweep sweeps/advantage_mixing.yaml
#
# Sized for a GPU: the paper preset (5000 envs x 40 steps x 10000 iterations per run). With one device the 6 runs
# train one after the other; list one device per GPU (e.g. ["cuda:0", "cuda:1", "cuda:2"]) to train that many at
# once, each in its own process.
#
# On a smaller budget, e.g. 1000 iterations (2e8 samples), the mixing weight beta (0 -> 1 over 3000 updates, the
# reference code's ramp) would stop at 0.33; compress it with the budget: add to `base`
# "--agent.max-iterations", "1000", "--agent.algorithm.beta-schedule.duration", "300".
#
# To make it small (a CPU check, a few minutes per run on 2 cores): set `base` to ["--preset", "cpu"] and remove
# `devices`; shorter still with e.g. ["--preset", "cpu", "--agent.max-iterations", "5"].
name: advantage_mixing
task: widow_go1
base: ["--preset", "paper"]
variants:
  mixing: ["--agent.algorithm.mixing"]
  no_mixing: ["--agent.algorithm.no-mixing"]
seeds: [1, 2, 3]
devices: ["cuda:0"]
