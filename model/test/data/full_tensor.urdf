<?xml version="1.0"?>
<!-- Test fixture: rotated inertial frame with a full tensor, a non-unit
     axis, and a massive link on a fixed joint. -->
<robot name="full_tensor">
  <link name="base">
    <inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="arm">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/>
      <mass value="2"/>
      <inertia ixx="0.2" ixy="0.01" ixz="0.02" iyy="0.18" iyz="0.03" izz="0.1"/>
    </inertial>
  </link>
  <link name="tip">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="arm"/><child link="tip"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
  </joint>
</robot>
