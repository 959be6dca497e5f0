# Talos kicks from standing (issue 21): half-sitting on both feet, the weight shifts to the right
# foot, the left foot lifts off, kicks forward (the left sole at >= 1 m/s forward in the middle of
# the swing), lands where it started, and the motion ends half-sitting on both feet again: three
# phases [right + left] -> [right] -> [right + left] optimized as one motion (motion.phases,
# docs/formulation.md section 4), like studies/mini_kick_from_standing.yaml on the mini biped.
# The right foot is in every phase: the floating base follows it. The left foot's wrench is a
# spline over its stance phases only; its closure rows hold it at its initial placement in both
# stances (so kick.yaml's body_position / body_orientation of the left sole are not needed); it
# lands with zero velocity. Unlike kick.yaml the stance is given (the robot starts from standing).
name: kick_from_standing
description: Talos shifts its weight from half-sitting, kicks with its left foot and lands back in double support
robot: talos
motion:
  duration: 1.6
  free_time: true
  duration_bounds: [1.0, 4.0]
  phases:                          # shares of T fixed by these durations (0.25, 0.5, 0.25)
    - {contacts: [right_foot, left_foot], duration: 0.4}
    - {contacts: [right_foot], duration: 0.8}
    - {contacts: [right_foot, left_foot], duration: 0.4}
  initial_posture: half_sitting    # given, not free: both soles flat on the ground
  final_posture: initial           # back to the same stance
  rest_start: true
  rest_end: true
discretization:
  degree: 3
  coefficients: 15                 # 12 knot spans: the switches at 0.25 and 0.75 are knots
  integration_points: 61           # 5 per knot span (the switches are points 15 and 45)
  constraint_points: 25            # 2 per knot span (the switches are points 6 and 18)
  dense_factor: 10
  refinement: {enabled: true, tolerance: 0.01, max_rounds: 3}
friction:
  enabled: true
  c_r: 100.0
  continuation: [30.0]  # soft first, then warm at c_r, as kick.yaml
criteria:
  - {type: energy, power: signed}
constraints:
  - type: joint_limits
    overrides:
      leg_right_4_joint: [0.349, null]     # support knee >= 20 deg
  - {type: speed_limits}
  - {type: voltage_limits, scale: 0.99}   # 1% margin: the dense check allows 1% between points
  - {type: torque_limits}
  # the support foot keeps >= 100 N (11% of the weight): from the default, 1 N, the fast weight shift
  # (T at its lower bound) unloaded it to 23 N, where the CoP between the points is very sensitive
  # (post: cop_y ratio 1.36 at 200 Hz); 3% CoP margin on both soles, as the lift
  - {type: contact_stability, name: support_stability, contacts: [right_foot], fz_min: 100.0, sole_scale: 0.97}
  - {type: contact_stability, contacts: [left_foot], sole_scale: 0.97}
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
simulate:               # played from its first instant in double support (docs/simulate.md)
  enabled: true
  robustness: [ground_soft, ground_stiff, mass_plus_5, mass_minus_5, delay_2ms, friction_coulomb]
