# The small kick played on a MuJoCo plant (docs/simulate.md): the exported FMU drives a joint PD +
# feed-forward controller, the verdict goes into summary.json. The swing sole's ground clearance
# (on by default) keeps its toe off the floor, so the plant's swing foot touches nothing.
name: mini_kick_simulate
extends: mini_kick.yaml
description: mini_biped kick validated by simulation
exports:
  formats: [csv, fmu2]
simulate:
  enabled: true
  hold: 0.5
  robustness: [ground_soft, mass_plus_5, delay_2ms, friction_coulomb]
