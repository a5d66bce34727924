sim:
  num_envs: 256
  backend: mujoco
  num_workers: 0
  worker_timeout_s: 30.0
  device: cpu
  robot: widow_go1
  urdf_path: resources/robots/widow_go1/widow_go1.urdf
  physics_dt: 0.005
  substeps: 4
  env_spacing: 0.0
  use_cuda_graph: false
  seed: 0
  terrain:
    kind: rough
    size:
    - 40.0
    - 40.0
    horizontal_scale: 0.05
    octaves: 1
    lacunarity: 2.0
    gain: 0.25
    frequency: 10.0
    amplitude: 0.15
    seed: 0
    friction: 1.0
    levels: 2
    level_blend: 0.5
    strip_length: 5.0
  pd:
    leg_kp: 50.0
    leg_kd: 1.0
    arm_kp: 5.0
    arm_kd: 0.5
    finger_kp: 200.0
    finger_kd: 5.0
    finger_opening: 0.037
    armature_leg: 0.01
    armature_arm: 0.01
  contact:
    gap: 0.005
    nconmax_per_world: 48
    njmax_per_world: 256
    foot_contact_threshold: 1.5
    pipeline: newton
control:
  leg_delta_range:
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  - 0.45
  arm_delta_range:
  - 2.1
  - 1.0
  - 1.0
  - 2.1
  - 1.7
  - 2.1
  action_delay: 2
  action_clip: 100.0
commands:
  velocity:
    lin_vel_x_range:
    - 0.0
    - 0.9
    ang_vel_yaw_range:
    - -1.0
    - 1.0
    resampling_time: 3.0
    dead_band_lin_vel_x: 0.3
    dead_band_ang_vel_yaw: 0.6
    turn_in_place_share: 0.4
    turn_lin_vel_x_range:
    - 0.0
    - 0.0
  ee:
    l_range:
    - 0.2
    - 0.7
    p_range:
    - -1.2566370614359172
    - 0.6283185307179586
    y_range:
    - -1.8849555921538759
    - 1.8849555921538759
    traj_time_range:
    - 1.0
    - 3.0
    hold_time_range:
    - 0.5
    - 2.0
    frame_height: 0.53
    collision_lower:
    - -0.2
    - -0.15
    - -0.515
    collision_upper:
    - 0.3
    - 0.15
    - -0.115
    underground_limit: -0.57
    rejection_tries: 10
    rejection_points: 10
    init_start_sphere:
    - 0.0
    - 0.0
    - 0.0
    low_goal_share: 0.2
    low_l_range:
    - 0.5
    - 0.7
    low_p_range:
    - -1.2566370614359172
    - -0.95
    world_fixed_share: 1.0
rewards:
  terms:
    tracking_ee_sphere:
      func: legged_manip.envs.rewards:tracking_ee_sphere
      weight: 0.55
      stream: manip
      params:
        weights:
        - 2.0
        - 0.5305164769729844
        - 0.2652582384864922
    arm_energy_abs_sum:
      func: legged_manip.envs.rewards:arm_energy_abs_sum
      weight: -0.004
      stream: manip
      params: {}
    tracking_ee_cartesian_exp:
      func: legged_manip.envs.rewards:tracking_ee_cartesian_exp
      weight: 0.0
      stream: manip
      params:
        sigma: 0.05
    arm_self_contact:
      func: legged_manip.envs.rewards:arm_self_contact
      weight: -0.5
      stream: manip
      params: {}
    tracking_lin_vel_x_l1:
      func: legged_manip.envs.rewards:tracking_lin_vel_x_l1
      weight: 3.0
      stream: loco
      params:
        zero_command_scale: 0.25
    tracking_ang_vel_yaw_exp:
      func: legged_manip.envs.rewards:tracking_ang_vel_yaw_exp
      weight: 2.0
      stream: loco
      params:
        sigma: 0.3
    tracking_ang_vel_yaw_l1:
      func: legged_manip.envs.rewards:tracking_ang_vel_yaw_l1
      weight: 0.0
      stream: loco
      params: {}
    survive:
      func: legged_manip.envs.rewards:survive
      weight: 0.2
      stream: loco
      params: {}
    energy_square:
      func: legged_manip.envs.rewards:energy_square
      weight: -6.0e-05
      stream: loco
      params: {}
    hip_action_l2:
      func: legged_manip.envs.rewards:hip_action_l2
      weight: -0.01
      stream: loco
      params: {}
    foot_contacts_z:
      func: legged_manip.envs.rewards:foot_contacts_z
      weight: -0.0001
      stream: loco
      params: {}
    foot_support_z:
      func: legged_manip.envs.rewards:foot_support_z
      weight: 0.0
      stream: loco
      params: {}
    feet_air_time:
      func: legged_manip.envs.rewards:feet_air_time
      weight: 2.0
      stream: loco
      params:
        target: 0.25
    feet_clearance:
      func: legged_manip.envs.rewards:feet_clearance
      weight: 0.3
      stream: loco
      params:
        target: 0.08
    stance_under_command:
      func: legged_manip.envs.rewards:stance_under_command
      weight: -0.6
      stream: loco
      params: {}
    standing_drift:
      func: legged_manip.envs.rewards:standing_drift
      weight: -1.0
      stream: loco
      params: {}
    standing_travel:
      func: legged_manip.envs.rewards:standing_travel
      weight: 0.0
      stream: loco
      params:
        cap: 0.5
    leg_action_rate:
      func: legged_manip.envs.rewards:leg_action_rate
      weight: 0.0
      stream: loco
      params: {}
    body_ground_contact:
      func: legged_manip.envs.rewards:body_ground_contact
      weight: 0.0
      stream: loco
      params: {}
  divisor: 100.0
  positive_streams:
  - loco
  penalty_ramp_steps: 0
termination:
  base_height: 0.23
  roll_limit: 0.4
  pitch_limit: 0.4
  episode_length_s: 20.0
  tilt_reference: ground
randomization:
  randomize_friction: true
  friction_range:
  - 0.25
  - 2.0
  randomize_added_mass: true
  added_mass_range:
  - -0.5
  - 2.5
  randomize_com_offset: true
  com_offset_range:
  - -0.15
  - 0.15
  randomize_payload: true
  payload_range:
  - 0.0
  - 0.1
  randomize_motor_strength: true
  motor_strength_range:
  - 0.7
  - 1.3
  motor_strength_per_reset: false
  push_robots: true
  push_interval_s: 3.0
  push_vel_range:
  - -0.5
  - 0.5
  push_standing_scale: 2.5
reset:
  joint_pos_scale_range:
  - 0.8
  - 1.2
  root_vel_range:
  - -0.1
  - 0.1
  xy_perturb_range:
  - -0.5
  - 0.5
  ledge_distance_range:
  - 0.5
  - 1.25
  max_footprint_spread: 0.03
  spawn_tries: 10
  base_height: 0.33
history_length: 10
curriculum:
  enabled: false
  initial_max_level: 0
  promote_ratio: 0.5
  demote_ratio: 0.25
  min_commanded_distance: 1.0
critic_base_velocity: true
policy_ee_error: false
policy_ee_error_scale: 10.0
critic_height_scan: true
policy_height_scan: true
policy_height_scan_scale: 20.0
