name: malformed
robot: mini_biped
motion:
  duration: 0.8
   contacts: [right_foot]
