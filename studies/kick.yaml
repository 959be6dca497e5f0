# Talos kick (seed paper, section 4.1): single support on the right foot, the left foot starts and
# ends flat at its stance position and swings forward; hands and elbows stay clear of the legs;
# the support knee keeps 20 degrees (the stabilizer does not handle stretched legs).
# 9 coefficients, 61 integration points, 13 constraint points, as in the paper.
name: kick
description: Talos kicks forward with its left foot, standing on the right one
robot: talos
motion:
  duration: 0.8
  free_time: true
  duration_bounds: [0.4, 2.0]
  contacts: [right_foot]
  initial_posture: half_sitting   # guess; the stance itself is optimised and the kick returns to it
  free_initial: true
  final_posture: initial
  rest_start: true
  rest_end: true
discretization:
  degree: 3
  coefficients: 9
  integration_points: 61
  constraint_points: 13
  dense_factor: 10
  refinement: {enabled: true, tolerance: 0.01, max_rounds: 3}
friction:
  enabled: true
  c_r: 100.0
  continuation: [30.0]  # solve soft first, then warm at c_r (measured: docs/performance.md)
criteria:
  - {type: energy, power: signed}
constraints:
  - type: joint_limits
    overrides:
      leg_right_4_joint: [0.349, null]     # support knee >= 20 deg
  - {type: speed_limits}
  - {type: voltage_limits, scale: 0.99}   # 1% margin: the dense check allows 1% between points
  - {type: torque_limits}
  - {type: contact_stability}
  - {type: body_position, name: kick_foot_stance, frame: left_sole_link, at: [0.0, 1.0], position: initial}
  - {type: body_orientation, name: kick_foot_flat, frame: left_sole_link, at: [0.0, 1.0], orientation: initial}
  - {type: body_velocity, name: kick_speed, frame: left_sole_link, direction: [1, 0, 0], at: 0.5, min: 1.0}
  - {type: half_plane, name: left_hand_clear, frame: gripper_left_base_link, relative_to: torso_2_link,
     normal: [0, -1, 0], point: [0, 0.25, 0]}
  - {type: half_plane, name: right_hand_clear, frame: gripper_right_base_link, relative_to: torso_2_link,
     normal: [0, 1, 0], point: [0, -0.25, 0]}
  - {type: half_plane, name: left_elbow_clear, frame: arm_left_4_link, relative_to: torso_2_link,
     normal: [0, -1, 0], point: [0, 0.22, 0]}
  - {type: half_plane, name: right_elbow_clear, frame: arm_right_4_link, relative_to: torso_2_link,
     normal: [0, 1, 0], point: [0, -0.22, 0]}
solver:
  hessian: exact
  compile: true           # C code of the per-point functions, built once per machine (cache)
  max_iter: 1000
  time_limit: 1800
post:
  rate: 200.0
exports:
  formats: [csv, fmu2]
simulate:               # played on the MuJoCo plant after the export (docs/simulate.md)
  enabled: true
  robustness: [ground_soft, ground_stiff, mass_plus_5, mass_minus_5, delay_2ms, friction_coulomb]
