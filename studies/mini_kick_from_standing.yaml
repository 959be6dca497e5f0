# The mini biped kicks from standing: both feet on the ground in the crouch, the weight shifts to
# the right foot, the left foot lifts off, kicks forward, lands where it started, and the motion
# ends in double support: three phases [right + left] -> [right] -> [right + left] optimized as one
# motion (motion.phases, docs/formulation.md section 4). The right foot is in every phase: the
# floating base follows it. The left foot's wrench is a spline over its stance phases only (zero
# in the swing, reaching zero continuously at lift-off and starting from zero at touch-down); it
# lands with zero velocity. In seconds, like mini_kick; used by tests/test_contact_phases.py.
name: mini_kick_from_standing
description: mini_biped shifts its weight, kicks with its left foot and lands back in double support
robot: mini_biped
motion:
  duration: 1.2
  free_time: true
  duration_bounds: [1.0, 3.0]       # shorter: faster weight shifts, more refinement rounds
  phases:                          # shares of T fixed by these durations (0.25, 0.5, 0.25)
    - {contacts: [right_foot, left_foot], duration: 0.3}
    - {contacts: [right_foot], duration: 0.6}
    - {contacts: [right_foot, left_foot], duration: 0.3}
  initial_posture: crouch          # both soles flat on the ground
  final_posture: initial           # back to the same stance
  rest_start: true
  rest_end: true
discretization:
  degree: 3
  coefficients: 15                 # 12 knot spans: the switches at 0.25 and 0.75 are knots
  integration_points: 37           # 3 per knot span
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
  - {type: body_velocity, name: kick, frame: left_sole, direction: [1, 0, 0], at: 0.5, min: 1.0}
solver:
  hessian: exact
  compile: false
  max_iter: 500
exports:
  formats: [csv]
