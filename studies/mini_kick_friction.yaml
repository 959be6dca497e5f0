# The small kick with friction on and off, compared in a rerun dashboard written next to the
# results (runs/mini_kick_friction/comparison.rrd): the quick twin of kick_friction.yaml.
name: mini_kick_friction
extends: mini_kick.yaml
description: mini_biped kick, friction on vs off
sweep:
  grid: {friction.enabled: [true, false]}
dashboard:
  enabled: true
