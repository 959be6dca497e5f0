# The paper's experiment (section 4.2): the lift optimized without actuator limits "could not be
# executed by the real robot". Same as lift.yaml without its voltage_limits (torque-speed line) and
# torque_limits constraints; `motionopt simulate` plays both on the same plant, whose motors do
# saturate (docs/simulate.md compares the two verdicts).
name: lift_no_limits
extends: lift.yaml
description: Talos lifts 8 kg without actuator limits (the paper's counter-example)
constraints:
  - {type: joint_limits}
  - {type: speed_limits, scale: 0.98}   # as lift.yaml
  - {type: contact_stability, sole_scale: 0.97}
