<?xml version="1.0"?>
<!-- A synthetic 8-DoF chain written for whole_body_servo's kinematics tests (BSD-3-Clause):
     oblique (non-axis-aligned) revolute, continuous and prismatic axes, negative
     aligned axes, rotated joint origins, a rotated fixed joint in the middle and a
     rotated fixed tip. It exercises every FK code path, which the public arm models
     (whose axes are all along ±x, ±y or ±z) do not. -->
<robot name="oblique">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l3b"/>
  <link name="l4"/>
  <link name="l5"/>
  <link name="l6"/>
  <link name="l7"/>
  <link name="l8"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 -0.05 0.3" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2.9" upper="2.9" velocity="1" effort="10"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.2 0.1" rpy="0 0 0"/>
    <axis xyz="0 0.28 -0.96"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.05 0 0.25" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0.48 0.6 0.64"/>
    <limit lower="-0.1" upper="0.4" velocity="0.5" effort="100"/>
  </joint>
  <joint name="j3_fixed" type="fixed">
    <parent link="l3"/><child link="l3b"/>
    <origin xyz="0.02 0.03 -0.04" rpy="-0.7 0.4 2.1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3b"/><child link="l4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5" upper="1.5" velocity="1" effort="10"/>
  </joint>
  <joint name="j5" type="prismatic">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.2" velocity="0.5" effort="100"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="l5"/><child link="l6"/>
    <origin xyz="0.1 0 0.05" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="1" effort="10"/>
  </joint>
  <joint name="j7" type="revolute">
    <parent link="l6"/><child link="l7"/>
    <origin xyz="0 0 0.12" rpy="0 0 -1.2"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3" upper="3" velocity="1" effort="10"/>
  </joint>
  <joint name="j8" type="revolute">
    <parent link="l7"/><child link="l8"/>
    <origin xyz="0.03 0.03 0.03" rpy="0.5 0.5 0.5"/>
    <axis xyz="0.7071067811865476 -0.7071067811865476 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l8"/><child link="tool"/>
    <origin xyz="0.01 -0.02 0.15" rpy="0.3 -0.6 0.9"/>
  </joint>
</robot>
