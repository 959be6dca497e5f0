name: unknown_frame
robot: mini_biped
motion:
  duration: 0.8
  contacts: [right_foot]
  initial_posture: crouch
criteria:
  - {type: energy}
constraints:
  - {type: body_position, frame: left_sol, at: 0.0, position: initial}
