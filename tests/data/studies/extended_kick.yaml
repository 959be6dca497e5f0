name: extended_kick
extends: base_kick.yaml
motion:
  duration: 1.2
friction: {c_r: 1000.0}
criteria:
  - {type: energy, power: positive}
solver: {max_iter: 800}
sweep:
  grid: {criteria.energy.weight: [1.0, 2.0]}
