# The small kick played on a MuJoCo plant (docs/simulate.md): the exported FMU drives a joint PD +
# feed-forward controller, the verdict goes into summary.json. Nothing in mini_kick keeps the swing
# foot off the floor and its toe dips 7 mm into it: the plant reports that contact (verdict "stays
# up", not passed) until the optimizer keeps swing soles above the ground.
name: mini_kick_simulate
extends: mini_kick.yaml
description: mini_biped kick validated by simulation
exports:
  formats: [csv, fmu2]
simulate:
  enabled: true
  hold: 0.5
  robustness: [ground_soft, mass_plus_5, delay_2ms, friction_coulomb]
