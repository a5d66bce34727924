name: walking_tracking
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
- --env.sim.terrain.kind
- flat
- --agent.algorithm.advantage-normalization
- per_stream
- --agent.algorithm.schedule
- adaptive
- --agent.algorithm.desired-kl
- '0.01'
- --agent.algorithm.learning-rate
- 1e-3
variants:
  per_stream_flat: []
  critic_velocity_flat:
  - --env.critic-base-velocity
  critic_velocity_x4_flat:
  - --env.critic-base-velocity
  - --env.rewards.terms.tracking-lin-vel-x-l1.weight
  - '2.0'
seeds:
- 1
devices:
- cuda:0
- cuda:0
- cuda:0
logs_dir: logs
