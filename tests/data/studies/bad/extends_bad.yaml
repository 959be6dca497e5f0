name: extends_bad
extends: base_bad.yaml
motion:
  duration: 1.0
