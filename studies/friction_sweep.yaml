# How much energy does friction cost on the kick, and which regularisation c_r is stiff enough:
# friction on with c_r = 10, 100, 1000, and friction off.
name: friction_sweep
extends: kick.yaml
description: Talos kick, friction off and on with three regularisations
sweep:
  zip:
    friction.enabled: [true, true, true, false]
    friction.c_r: [10.0, 100.0, 1000.0, 100.0]
    friction.continuation: [[], [30.0], [30.0], []]   # kick.yaml's [30] must stay below c_r
dashboard:
  enabled: true
