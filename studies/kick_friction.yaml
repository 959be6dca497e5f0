# The kick with joint friction on and off (the paper's comparison): both must converge; the
# comparison dashboard (.rrd) is written next to the results.
name: kick_friction
extends: kick.yaml
description: Talos kick, friction on vs off
sweep:
  grid: {friction.enabled: [true, false]}
dashboard:
  enabled: true
