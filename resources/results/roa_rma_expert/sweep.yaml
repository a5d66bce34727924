name: roa_rma_expert_cpu
task: widow_go1
base:
- --preset
- cpu-mujoco
- --agent.max-iterations
- '1000'
- --env.critic-base-velocity
- --env.rewards.terms.tracking-lin-vel-x-l1.weight
- '2.0'
- --env.rewards.terms.tracking-ang-vel-yaw-exp.weight
- '1.2'
variants:
  roa:
  - --agent.algorithm.roa-lambda-schedule.begin-step
  - '500'
  - --agent.algorithm.roa-lambda-schedule.duration
  - '500'
  rma:
  - --agent.algorithm.mode
  - rma
  expert:
  - --agent.algorithm.mode
  - expert
seeds:
- 1
devices:
- cpu
- cpu
logs_dir: logs
