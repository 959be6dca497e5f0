# Talos lifts an 8 kg object (seed paper, section 4.1): double support; a rigid 8 kg box held by
# both hands; the legs and torso move in the sagittal plane (lateral joints fixed);
# the initial (grasp) and final (lifted) postures are pre-computed as statically stable postures.
# 15 coefficients, 121 integration points, 25 constraint points, as in the paper.
name: lift
description: Talos lifts an 8 kg object from knee height to chest height, both feet on the ground
robot: talos
postures:
  # the hands hold the box 40 cm apart in both postures with the same orientations, so the box
  # is held the same way (the grasp closure of motion.object needs it)
  grasp:
    from: half_sitting
    targets:
      - {frame: gripper_left_base_link, position: [0.40, 0.20, 0.45], orientation: [0.41, -0.66, -0.96]}
      - {frame: gripper_right_base_link, position: [0.40, -0.20, 0.45], orientation: [0.42, 0.66, -2.17]}
  lifted:
    from: half_sitting
    targets:
      - {frame: gripper_left_base_link, position: [0.40, 0.20, 1.00], orientation: [0.41, -0.66, -0.96]}
      - {frame: gripper_right_base_link, position: [0.40, -0.20, 1.00], orientation: [0.42, 0.66, -2.17]}
motion:
  duration: 1.6
  free_time: true
  duration_bounds: [0.8, 3.0]
  contacts: [right_foot, left_foot]
  initial_posture: grasp
  final_posture: lifted
  rest_start: true
  rest_end: true
  # an 8 kg box (30 x 30 x 30 cm) held by both hands: a rigid object, so the hands keep their
  # relative placement (the right arm follows from the left hand: a closed chain)
  object: {mass: 8.0, size: [0.3, 0.3, 0.3],
           hands: [gripper_left_base_link, gripper_right_base_link]}
  # sagittal plane: hip yaw and roll, ankle roll of the support leg, torso yaw, head (the left
  # leg follows from the base by closed-form IK, so its lateral joints stay put by symmetry)
  fixed_joints:
    leg_right_1_joint: initial
    leg_right_2_joint: initial
    leg_right_6_joint: initial
    torso_1_joint: initial
    head_1_joint: initial
    head_2_joint: initial
discretization:
  degree: 3
  coefficients: 15
  integration_points: 121
  constraint_points: 25
  dense_factor: 10
  refinement: {enabled: true, tolerance: 0.01, max_rounds: 6}   # one run of three needed 4 rounds and still had 4.3% between points (docs/index.md)
friction:
  enabled: true
  c_r: 100.0
  continuation: [10.0]  # solve soft first, then warm at c_r (measured: docs/performance.md)
criteria:
  - {type: energy, power: signed}
constraints:
  - {type: joint_limits}
  - {type: speed_limits, scale: 0.98}    # 2% margin: the closed right arm's joint speeds are not splines and overshoot between points (measured 2.8% after 3 rounds)
  - {type: voltage_limits, scale: 0.99}   # 1% margin: the dense check allows 1% between points
  - {type: torque_limits, scale: 0.99}   # 1% margin: measured 1.005 of the limit on the 200 Hz reference between points (arm_right_6, 0.26 s)
  - {type: contact_stability, sole_scale: 0.97}   # 3% CoP margin: the dense check allows 1% between points
solver:
  hessian: exact
  compile: true           # C code of the per-point functions, built once per machine (cache)
  max_iter: 1000
  time_limit: 3600
  # measured on the box lift (docs/performance.md): from IPOPT's default barrier start 0.1 the
  # monotone strategy steps into restoration and stalls; from 0.01 it converges (114 iterations)
  options: {mu_init: 0.01}
post:
  rate: 200.0
  # holding 8 kg, the return to half-sitting at the default transition speed (half of qd_max,
  # reached in 0.5 s) overloads arm_left_4 and tips the CoP out of the soles: return slower.
  # The return is checked after the box is set down (from_end: false): ruckig's joint path to
  # half_sitting takes the hands apart (held on the box, the right hand cannot stay on it from
  # 0.885 s of 2.375 s; docs/post.md), so no return to that posture can keep the two-hand grasp
  checks: {transition_velocity_fraction: 0.25, transition_accel_time: 1.0,
           transition_payload: {from_end: false}}
exports:
  formats: [csv, fmu2]
simulate:               # played on the MuJoCo plant after the export (docs/simulate.md)
  enabled: true
  robustness: [ground_soft, ground_stiff, mass_plus_5, mass_minus_5, delay_2ms, friction_coulomb]
