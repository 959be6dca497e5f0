# Small floating-base biped for fast tests (13 actuated joints after locking the gripper).
# Covers every joint type the dynamics support: revolute about x/y, revolute about an unaligned axis
# (torso_tilt), prismatic (forearm_slide), fixed (sole frames), plus a locked joint (gripper).
name: mini_biped
description: test biped written for motionopt (round-number masses, not a real robot)
urdf: {file: mini_biped.urdf}
base: free-flyer
locked_joints:
  gripper: 0.1
contacts:
  left_foot:
    frame: left_sole
    mu: 0.8
    sole: {x_neg: 0.06, x_pos: 0.10, y_neg: 0.04, y_pos: 0.04, z_surf: 0.0}
  right_foot:
    frame: right_sole
    mu: 0.8
    sole: {x_neg: 0.06, x_pos: 0.10, y_neg: 0.04, y_pos: 0.04, z_surf: 0.0}
postures:
  crouch:
    joints: {left_hip_pitch: -0.4, left_knee: 0.8, left_ankle_pitch: -0.4,
             right_hip_pitch: -0.4, right_knee: 0.8, right_ankle_pitch: -0.4}
actuator_types:
  leg:   {K_em: 6.0, R: 0.4, u_d: 2.0, u_v: 0.5}
  torso: {K_em: 8.0, R: 1.0, u_d: 1.0, u_v: 0.3}
  arm:   {K_em: 8.0, R: 1.5, u_d: 0.5, u_v: 0.1}
joints:
  left_hip_roll:     {type: leg}
  left_hip_pitch:    {type: leg}
  left_knee:         {type: leg}
  left_ankle_pitch:  {type: leg}
  left_ankle_roll:   {type: leg}
  right_hip_roll:    {type: leg}
  right_hip_pitch:   {type: leg}
  right_knee:        {type: leg}
  right_ankle_pitch: {type: leg}
  right_ankle_roll:  {type: leg}
  torso_tilt:        {type: torso}
  shoulder_pitch:    {type: arm}
  forearm_slide:     {type: arm, K_em: 200.0, R: 2.0}   # linear actuator: N/A and N limits
# Joint PD gains of `motionopt simulate` (u = tau_ff + kp (q_ref - q) + kd (qd_ref - qd)), per
# actuator type or joint: N m/rad and N m s/rad (N/m, N s/m for the prismatic forearm_slide).
# Chosen on the mini_kick played on the default plant: stiffer legs make the stance foot chatter
# on the ground at a 1 ms plant step (models/mini_biped/README.md).
controller:
  leg:   {kp: 500.0, kd: 25.0}
  torso: {kp: 360.0, kd: 18.0}
  arm:   {kp: 240.0, kd: 12.0}
  forearm_slide: {kp: 2000.0, kd: 100.0}
  # the balance stabilizer (simulate.stabilizer, docs/simulate.md): CoM shift per m of CoM error,
  # per m/s of CoM velocity error [s], the largest shift [m], support threshold (share of weight)
  stabilizer: {k_com: 2.0, d_com: 0.2, max_shift: 0.05, support_force: 0.05}
