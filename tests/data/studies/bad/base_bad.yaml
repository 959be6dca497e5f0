name: base_bad
robot: mini_biped
motion:
  duration: 0.8
  contacts: [right_foot]
  initial_posture: crouch
criteria:
  - {type: energy}
solver:
  max_iter: 300
  tol: -1.0
