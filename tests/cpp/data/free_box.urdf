<?xml version="1.0"?>
<!-- One free box: the smallest model, for the free-fall test. -->
<robot name="free_box">
  <link name="box">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <collision name="box"><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
</robot>
