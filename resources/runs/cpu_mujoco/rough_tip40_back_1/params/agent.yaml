num_steps_per_env: 40
max_iterations: 600
save_interval: 50
save_minutes: 2.0
seed: 1
experiment_name: widow_go1
run_name: ''
logger: tensorboard
check_for_nan: true
torch_compile_mode: null
obs_groups:
  actor:
  - policy
  - height_scan
  critic:
  - critic
  encoder:
  - privileged
  adaptation:
  - history
algorithm:
  class_name: rsl_rl_ext.algorithm:MixedAdvantageROAPPO
  mode: roa
  num_learning_epochs: 5
  num_mini_batches: 4
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  value_loss_coef: 1.0
  entropy_coef: 0.0
  learning_rate: 0.001
  max_grad_norm: 1.0
  optimizer: adam
  use_clipped_value_loss: true
  schedule: adaptive
  desired_kl: 0.01
  normalize_advantage_per_mini_batch: false
  use_mixed_precision: false
  adaptation_interval: 20
  adaptation_learning_rate: 0.0002
  adaptation_num_learning_epochs: 5
  adaptation_num_mini_batches: 4
  adaptation_max_grad_norm: 1.0
  beta_schedule:
    start: 1.0
    end: 1.0
    begin_step: 0
    duration: 3000
  roa_lambda_schedule:
    start: 0.0
    end: 1.0
    begin_step: 5000
    duration: 5000
  mixing: true
  advantage_normalization: per_stream
  mirror_loss_coef: 3.0
actor:
  class_name: rsl_rl_ext.models:ROAActorModel
  latent_dim: 20
  trunk_dims:
  - 128
  head_dims:
  - 128
  - 128
  head_sizes:
  - 12
  - 6
  activation: elu
  output_activation: tanh
  obs_normalization: false
  encoder_hidden_dims:
  - 64
  adaptation_frame_embed_dim: 30
  adaptation_conv_channels:
  - 20
  - 10
  adaptation_kernel_sizes:
  - 4
  - 2
  adaptation_strides:
  - 2
  - 1
  init_std:
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.2
  - 0.2
  - 0.2
  - 0.2
  - 0.2
  - 0.2
  min_std:
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.1
  - 0.2
  - 0.2
  - 0.2
  - 0.2
  - 0.2
  - 0.2
  std_type: scalar
critic:
  class_name: rsl_rl.models:MLPModel
  trunk_dims:
  - 128
  head_dims:
  - 128
  - 128
  activation: elu
  obs_normalization: false
