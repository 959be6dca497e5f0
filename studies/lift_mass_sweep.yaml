# The lift with objects of 4 to 12 kg (half in each hand).
name: lift_mass_sweep
extends: lift.yaml
description: Talos lift, object mass 4 to 12 kg
sweep:
  zip:
    motion.extra_masses[0].mass: [2.0, 3.0, 4.0, 5.0, 6.0]
    motion.extra_masses[1].mass: [2.0, 3.0, 4.0, 5.0, 6.0]
