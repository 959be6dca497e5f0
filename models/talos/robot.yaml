# Talos (PAL Robotics) from the example-robot-data package, grippers locked: 30 actuated joints,
# HRP-2's count in the seed paper. Units: SI (rad, m, N m, ohm, N m/A, rad/s).
# Where every number comes from: models/talos/README.md.
name: talos
description: Talos humanoid, reduced URDF, free-flyer base, grippers locked (30 actuated joints)
urdf:
  distribution: example-robot-data          # found through package metadata, never a site-packages path
  file: talos_data/robots/talos_reduced.urdf
  package: example-robot-data               # the package:// name its mesh URIs use
srdf:
  distribution: example-robot-data
  file: talos_data/srdf/talos.srdf
base: free-flyer
locked_joints:
  gripper_left_joint: 0.0
  gripper_right_joint: 0.0
contacts:
  left_foot:
    frame: left_sole_link
    mu: 0.7
    sole: {x_neg: 0.10, x_pos: 0.10, y_neg: 0.065, y_pos: 0.065, z_surf: 0.0}
  right_foot:
    frame: right_sole_link
    mu: 0.7
    sole: {x_neg: 0.10, x_pos: 0.10, y_neg: 0.065, y_pos: 0.065, z_surf: 0.0}
postures:
  half_sitting: {srdf: half_sitting}
# Motor sizes of Talos, grouped by the URDF's (effort, velocity) limit pairs. u_max and qd_max
# default to the URDF limits; K_em = V/qd_max and R = K_em^2 qd_max/u_max with a 48 V supply make the
# voltage line -u_max <= u + u_max/qd_max qd <= u_max that of a DC motor (stall torque u_max,
# no-load speed qd_max). Friction: u_d = 3% of u_max, u_v = 3% of u_max at qd_max (README).
actuator_types:
  hip_yaw:        {K_em: 12.40, R: 5.953, u_d: 3.0,   u_v: 0.7752}   # 100 N m, 3.87 rad/s
  hip_roll_pitch: {K_em: 8.276, R: 2.483, u_d: 4.8,   u_v: 0.8276}   # 160 N m, 5.8 rad/s
  knee:           {K_em: 6.857, R: 1.097, u_d: 9.0,   u_v: 1.286}    # 300 N m, 7.0 rad/s
  ankle_roll:     {K_em: 10.00, R: 4.800, u_d: 3.0,   u_v: 0.625}    # 100 N m, 4.8 rad/s
  torso:          {K_em: 8.889, R: 5.470, u_d: 2.34,  u_v: 0.4333}   # 78 N m, 5.4 rad/s
  shoulder:       {K_em: 17.78, R: 19.12, u_d: 1.339, u_v: 0.496}    # 44.64 N m, 2.7 rad/s
  arm_2:          {K_em: 13.11, R: 28.20, u_d: 0.6696, u_v: 0.183}   # 22.32 N m, 3.66 rad/s
  arm_3_4:        {K_em: 10.48, R: 28.17, u_d: 0.5358, u_v: 0.117}   # 17.86 N m, 4.58 rad/s
  wrist_5:        {K_em: 24.62, R: 393.8, u_d: 0.09,  u_v: 0.04615}  # 3.0 N m, 1.95 rad/s
  wrist_6_7:      {K_em: 27.27, R: 198.3, u_d: 0.198, u_v: 0.1125}   # 6.6 N m, 1.76 rad/s
  head_pitch:     {K_em: 48.00, R: 288.0, u_d: 0.24,  u_v: 0.24}     # 8 N m, 1.0 rad/s
  head_yaw:       {K_em: 48.00, R: 576.0, u_d: 0.12,  u_v: 0.12}     # 4 N m, 1.0 rad/s
joints:
  leg_left_1_joint:  {type: hip_yaw}
  leg_left_2_joint:  {type: hip_roll_pitch}
  leg_left_3_joint:  {type: hip_roll_pitch}
  leg_left_4_joint:  {type: knee}
  leg_left_5_joint:  {type: hip_roll_pitch}
  leg_left_6_joint:  {type: ankle_roll}
  leg_right_1_joint: {type: hip_yaw}
  leg_right_2_joint: {type: hip_roll_pitch}
  leg_right_3_joint: {type: hip_roll_pitch}
  leg_right_4_joint: {type: knee}
  leg_right_5_joint: {type: hip_roll_pitch}
  leg_right_6_joint: {type: ankle_roll}
  torso_1_joint:     {type: torso}
  torso_2_joint:     {type: torso}
  arm_left_1_joint:  {type: shoulder}
  arm_left_2_joint:  {type: arm_2}
  arm_left_3_joint:  {type: arm_3_4}
  arm_left_4_joint:  {type: arm_3_4}
  arm_left_5_joint:  {type: wrist_5}
  arm_left_6_joint:  {type: wrist_6_7}
  arm_left_7_joint:  {type: wrist_6_7}
  arm_right_1_joint: {type: shoulder}
  arm_right_2_joint: {type: arm_2}
  arm_right_3_joint: {type: arm_3_4}
  arm_right_4_joint: {type: arm_3_4}
  arm_right_5_joint: {type: wrist_5}
  arm_right_6_joint: {type: wrist_6_7}
  arm_right_7_joint: {type: wrist_6_7}
  head_1_joint:      {type: head_pitch}
  head_2_joint:      {type: head_yaw}
# Joint PD gains of `motionopt simulate` (u = tau_ff + kp (q_ref - q) + kd (qd_ref - qd)), per
# actuator type [N m/rad, N m s/rad]: kp = u_max / 0.15 rad (the motor's stall torque at 0.15 rad
# of error), kd = 0.05 s * kp. On the lift, 4x stiffer gains quarter the tracking error but do not
# change the verdict (docs/simulate.md).
controller:
  hip_yaw:        {kp: 667.0,  kd: 33.3}
  hip_roll_pitch: {kp: 1067.0, kd: 53.3}
  knee:           {kp: 2000.0, kd: 100.0}
  ankle_roll:     {kp: 667.0,  kd: 33.3}
  torso:          {kp: 520.0,  kd: 26.0}
  shoulder:       {kp: 298.0,  kd: 14.9}
  arm_2:          {kp: 149.0,  kd: 7.4}
  arm_3_4:        {kp: 119.0,  kd: 6.0}
  wrist_5:        {kp: 20.0,   kd: 1.0}
  wrist_6_7:      {kp: 44.0,   kd: 2.2}
  head_pitch:     {kp: 53.0,   kd: 2.7}
  head_yaw:       {kp: 27.0,   kd: 1.3}
  # the balance stabilizer (simulate.stabilizer, docs/simulate.md): CoM shift per m of CoM error,
  # per m/s of CoM velocity error [s], the largest shift [m], support threshold (share of weight)
  stabilizer: {k_com: 2.0, d_com: 0.2, max_shift: 0.05, support_force: 0.05}
