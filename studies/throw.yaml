# Talos throw (seed paper, section 4.1): double support, initial and final configuration fixed
# (half-sitting); the only motion constraint is the speed of the throwing hand at mid-motion.
# 15 coefficients, 121 integration points, 25 constraint points, as in the paper.
name: throw
description: Talos swings its right hand forward to throw, both feet on the ground
robot: talos
motion:
  duration: 0.9
  free_time: true
  duration_bounds: [0.5, 2.0]
  contacts: [right_foot, left_foot]   # the base follows from the right sole; the left one closes the chain
  initial_posture: half_sitting
  final_posture: initial
  rest_start: true
  rest_end: true
discretization:
  degree: 3
  coefficients: 15
  integration_points: 121
  constraint_points: 25
  dense_factor: 10
  refinement: {enabled: true, tolerance: 0.01, max_rounds: 3}
friction:
  enabled: true
  c_r: 100.0
  continuation: [10.0]  # solve soft first, then warm at c_r (measured: docs/performance.md)
criteria:
  - {type: energy, power: signed}
constraints:
  - {type: joint_limits}
  - {type: speed_limits}
  - {type: voltage_limits, scale: 0.99}   # 1% margin: the dense check allows 1% between points
  - {type: torque_limits}
  - {type: contact_stability}
  - {type: body_velocity, name: release_speed, frame: gripper_right_base_link, direction: [1, 0, 0],
     at: 0.5, min: 2.0}
  - {type: half_plane, name: right_hand_clear, frame: gripper_right_base_link, relative_to: torso_2_link,
     normal: [0, 1, 0], point: [0, -0.2, 0]}
solver:
  hessian: exact
  compile: true           # C code of the per-point functions, built once per machine (cache)
  max_iter: 1000
  time_limit: 3600
post:
  rate: 200.0
exports:
  formats: [csv, fmu2]
simulate:               # played on the MuJoCo plant after the export (docs/simulate.md)
  enabled: true
  robustness: [ground_soft, ground_stiff, mass_plus_5, mass_minus_5, delay_2ms, friction_coulomb]
