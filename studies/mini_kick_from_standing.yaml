# The mini biped kicks from standing: both feet on the ground in the crouch, the weight shifts to
# the right foot, the left foot lifts off, kicks forward, lands where it started, and the motion
# ends in double support: three phases [right + left] -> [right] -> [right + left] optimized as one
# motion (motion.phases, docs/formulation.md section 4). The right foot is in every phase: the
# floating base follows it. The left foot's wrench is a spline over its stance phases only (zero
# in the swing, reaching zero continuously at lift-off and starting from zero at touch-down); it
# lands with zero velocity. Then played on the MuJoCo plant from its first instant, in double
# support. 4-5 min on a loaded machine (730 IPOPT iterations; about 300, 55 s, before the
# support's rows below); used by tests/test_contact_phases.py. Post: every check passes but the
# half-speed retime, a real verdict (docs/post.md: the swing is dynamically balanced).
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
  # the support's CoP: its rows hold at the constraint points only, and their violation is judged in
  # moment units (fractions of 0.1 m x the weight): where a foot carries little, a CoP far out
  # between points looks small (post, at 200 Hz, saw the right CoP at 1.039 of its sole's
  # half-width at 0.14 s, in double support, carrying 49 N, while the dense check said 0.0066):
  # at least 80 N on the right foot (30% of the weight), and a 5% CoP margin on both (lift.yaml)
  - {type: contact_stability, name: support, contacts: [right_foot], sole_scale: 0.95, fz_min: 80.0}
  - {type: contact_stability, name: kicking, contacts: [left_foot], sole_scale: 0.95}
  # the swinging sole clears the floor by 5 mm from 5% of T after lift-off (default 20%: its
  # corners skimmed the floor at under 0.4 mm for 0.15 s, sliding at up to 0.46 m/s, and the
  # plant's foot, sagging 0.5 mm, landed 50 ms early and slipped 31 mm)
  - {type: ground_clearance, ramp: 0.05}
  - {type: body_velocity, name: kick, frame: left_sole, direction: [1, 0, 0], at: 0.5, min: 1.0}
solver:
  hessian: exact
  compile: false
  max_iter: 500
exports:
  formats: [csv, fmu2]
# played on the MuJoCo plant from its first instant in double support (docs/simulate.md,
# "Contact sequences"): the stabilizer holds the feet the current phase has down; the variants of
# mini_kick_simulate
simulate:
  enabled: true
  hold: 0.5
  robustness: [ground_soft, mass_plus_5, delay_2ms, friction_coulomb]
