# The lift with boxes of 4 to 12 kg.
name: lift_mass_sweep
extends: lift.yaml
description: Talos lift, object mass 4 to 12 kg
sweep:
  grid:
    motion.object.mass: [4.0, 6.0, 8.0, 10.0, 12.0]
