# Base of extended_kick.yaml: mappings merge, lists and scalars replace.
name: base_kick
robot: mini_biped
motion:
  duration: 0.8
  contacts: [right_foot]
  initial_posture: crouch
friction: {enabled: true, c_r: 100.0, continuation: [10.0]}
criteria:
  - {type: energy}
  - {type: regularization, weight: 0.001}
constraints:
  - {type: joint_limits}
  - {type: contact_stability}
solver: {max_iter: 300, tol: 1.0e-5}
