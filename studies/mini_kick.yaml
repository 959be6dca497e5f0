# A quick kick of the small test biped (13 joints): the same formulation as studies/kick.yaml, in
# seconds instead of minutes. Used by the tests and as a first study to read.
name: mini_kick
description: mini_biped kicks forward with its left foot while standing on the right one
robot: mini_biped
motion:
  duration: 0.8
  free_time: true
  duration_bounds: [0.3, 2.0]
  contacts: [right_foot]          # single support: the base follows from the right sole
  initial_posture: crouch         # guess: the initial posture is optimised (free_initial)
  free_initial: true
  final_posture: initial          # the kick returns to its stance
  rest_start: true
  rest_end: true
discretization:
  degree: 3
  coefficients: 9
  integration_points: 61
  constraint_points: 13
friction:
  enabled: true
  c_r: 100.0
criteria:
  - {type: energy, power: signed}
constraints:
  - {type: joint_limits}
  - {type: speed_limits}
  - {type: voltage_limits}
  - {type: contact_stability}
  - {type: body_position, name: foot_start_end, frame: left_sole, at: [0.0, 1.0], position: initial}
  - {type: body_orientation, name: foot_flat, frame: left_sole, at: [0.0, 1.0], orientation: initial}
  - {type: body_velocity, name: kick, frame: left_sole, direction: [1, 0, 0], at: 0.5, min: 1.0}
solver:
  hessian: exact
  compile: false
  max_iter: 500
exports:
  formats: [csv]
