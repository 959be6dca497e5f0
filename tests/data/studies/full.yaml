# Every section of a study, for the schema round trip and the documentation examples.
name: full_kick
description: right-foot support kick of the mini biped, every section given
robot: mini_biped
motion:
  duration: 0.8
  free_time: true
  duration_bounds: [0.3, 3.0]
  contacts: [right_foot]
  initial_posture: crouch
  final_posture: initial
  rest_start: true
  rest_end: true
  extra_masses:
    - {frame: hand, mass: 0.5, offset: [0.0, 0.0, -0.05]}
  fixed_joints: {forearm_slide: initial, torso_tilt: 0.0}
discretization:
  degree: 3
  coefficients: 9
  integration_points: 61
  constraint_points: 13
  dense_factor: 10
  convex_hull_limits: true
  refinement: {enabled: true, tolerance: 0.01, max_rounds: 3}
friction:
  enabled: true
  c_r: 100.0
  continuation: [1.0, 5.0]
criteria:
  - {type: energy, power: positive, positive_smoothing: 0.5}
  - {type: time, weight: 0.1}
  - {type: body_speed, name: foot_speed, frame: left_sole, direction: [1, 0, 0], at: 0.6, weight: 0.01}
  - {type: regularization, weight: 1.0e-4}
constraints:
  - {type: joint_limits, margin: 0.01, overrides: {left_knee: [0.1, null]}}
  - {type: speed_limits, scale: 0.9}
  - {type: voltage_limits}
  - {type: contact_stability, contacts: [right_foot], fz_min: 5.0, mu: 0.6}
  - {type: body_position, frame: left_sole, at: [0.0, 1.0], position: initial, axes: xz}
  - {type: half_plane, frame: left_sole, normal: [0, 0, -1], point: [0, 0, 0], relative_to: world}
  - {type: body_velocity, frame: left_sole, direction: [1, 0, 0], at: 0.6, min: 1.0}
  - {type: body_orientation, name: torso_upright, frame: torso, at: 0.5, orientation: [0, 0, 0], enabled: false}
solver:
  hessian: exact
  tol: 1.0e-6
  max_iter: 500
  linear_solver: mumps
  print_level: 0
  compile: true
  time_limit: 900
  warm_start: nearest
  options: {mu_strategy: adaptive, acceptable_iter: 10}
post: {enabled: true, rate: 200.0, retime_factor: 1.5}
exports: {formats: [csv, fmu2]}
dashboard: {enabled: false, compare_with: []}
sweep:
  grid: {friction.enabled: [true, false], friction.c_r: [10, 100, 1000]}
  zip: {discretization.coefficients: [7, 9], discretization.constraint_points: [11, 13]}
