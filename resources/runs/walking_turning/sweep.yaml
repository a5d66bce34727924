name: walking_turning
task: widow_go1
base:
- --preset
- paper
- --env.sim.num-envs
- '4096'
- --agent.num-steps-per-env
- '24'
- --agent.max-iterations
- '1500'
- --agent.algorithm.advantage-normalization
- per_stream
- --agent.algorithm.schedule
- adaptive
- --agent.algorithm.desired-kl
- '0.01'
- --agent.algorithm.learning-rate
- 1e-3
- --env.critic-base-velocity
- --env.rewards.terms.tracking-lin-vel-x-l1.weight
- '2.0'
- --env.rewards.terms.tracking-ang-vel-yaw-exp.weight
- '1.2'
- --env.rewards.terms.tracking-ang-vel-yaw-exp.params.sigma
- '0.3'
- --env.rewards.penalty-ramp-steps
- '0'
- --env.commands.velocity.turn-in-place-share
- '0.25'
variants:
  turn_flat:
  - --env.sim.terrain.kind
  - flat
  turn_rough:
  - --env.sim.terrain.kind
  - rough
  - --env.sim.terrain.levels
  - '10'
  - --env.curriculum.enabled
seeds:
- 1
devices:
- cuda:0
- cuda:0
logs_dir: logs
