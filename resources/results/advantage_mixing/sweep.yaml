name: advantage_mixing_cpu
task: widow_go1
base:
- --preset
- cpu-mujoco
- --agent.max-iterations
- '1000'
- --agent.algorithm.beta-schedule.duration
- '300'
- --env.critic-base-velocity
- --env.rewards.terms.tracking-lin-vel-x-l1.weight
- '2.0'
- --env.rewards.terms.tracking-ang-vel-yaw-exp.weight
- '1.2'
variants:
  mixing:
  - --agent.algorithm.mixing
  no_mixing:
  - --agent.algorithm.no-mixing
seeds:
- 1
- 2
- 3
devices: []
logs_dir: logs
