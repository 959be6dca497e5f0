<?xml version="1.0"?>
<!-- One revolute joint about z carrying a disk; gravity along -z gives no torque, so the joint is a
     pure inertia J = 0.05 kg m^2 (closed-form optimal-control tests). Written for motionopt. -->
<robot name="rotor">
  <link name="base"/>
  <link name="disk">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <link name="marker"/>
  <joint name="spin" type="revolute">
    <parent link="base"/>
    <child link="disk"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.0" upper="6.0" effort="20" velocity="20"/>
  </joint>
  <joint name="marker_fix" type="fixed">
    <parent link="disk"/>
    <child link="marker"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
</robot>
