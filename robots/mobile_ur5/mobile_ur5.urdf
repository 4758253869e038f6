<?xml version="1.0"?>
<!--
  mobile_ur5: a Universal Robots UR5 on an omnidirectional (mecanum) base, with a
  two-finger gripper and a pan-tilt head camera on a mast. Written for this project
  as the example of an arm from a package mounted on a base of one's own.

  The base, mast, head and gripper are this project's (boxes and cylinders). The UR5's
  kinematics (joint origins, axes, limits) are those of the UR5 description shipped in
  PyPI's example-robot-data 6.0.0 (robots/ur_description/urdf/ur5_robot.urdf, upstream
  ros-industrial/universal_robot), with the links prefixed `ur5_`; its collision and
  visual meshes are referred to in that package, never copied:
    package://example-robot-data/robots/ur_description/meshes/ur5/...
  `scripts/robot-data.sh` installs the package; put its `share` folder on
  ROS_PACKAGE_PATH.

  Frames (REP 103): base_footprint on the floor under the base's centre, x forward,
  y left, z up; base_link 0.10 m above it, at the wheels' axles.
-->
<robot name="mobile_ur5">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="blue"><color rgba="0.2 0.3 0.7 1"/></material>

  <link name="base_footprint"/>

  <!-- The base: 0.80 x 0.60 m, its deck 0.35 m above the floor. -->
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.125"/>
      <geometry><box size="0.80 0.60 0.25"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125"/>
      <geometry><box size="0.80 0.60 0.25"/></geometry>
    </collision>
  </link>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.10"/>
  </joint>

  <!-- Four mecanum wheels (radius 0.10 m), free to turn: their joints are outside the
       controlled chain, as on a real base. -->
  <link name="front_left_wheel_link">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry><material name="dark"/></visual>
    <collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry></collision>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_left_wheel_link"/>
    <origin xyz="0.28 0.35 0"/><axis xyz="0 1 0"/>
    <limit effort="50" velocity="20"/>
  </joint>
  <link name="front_right_wheel_link">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry><material name="dark"/></visual>
    <collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry></collision>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_right_wheel_link"/>
    <origin xyz="0.28 -0.35 0"/><axis xyz="0 1 0"/>
    <limit effort="50" velocity="20"/>
  </joint>
  <link name="rear_left_wheel_link">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry><material name="dark"/></visual>
    <collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry></collision>
  </link>
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_left_wheel_link"/>
    <origin xyz="-0.28 0.35 0"/><axis xyz="0 1 0"/>
    <limit effort="50" velocity="20"/>
  </joint>
  <link name="rear_right_wheel_link">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry><material name="dark"/></visual>
    <collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.10" length="0.08"/></geometry></collision>
  </link>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_right_wheel_link"/>
    <origin xyz="-0.28 -0.35 0"/><axis xyz="0 1 0"/>
    <limit effort="50" velocity="20"/>
  </joint>

  <!-- A mast at the back of the deck with a pan-tilt head and its camera. -->
  <link name="mast_link">
    <visual><origin xyz="0 0 0.40"/><geometry><box size="0.10 0.10 0.80"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.40"/><geometry><box size="0.10 0.10 0.80"/></geometry></collision>
  </link>
  <joint name="mast_joint" type="fixed">
    <parent link="base_link"/><child link="mast_link"/>
    <origin xyz="-0.30 0 0.25"/>
  </joint>
  <link name="head_pan_link">
    <visual><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.05" length="0.06"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.05" length="0.06"/></geometry></collision>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="mast_link"/><child link="head_pan_link"/>
    <origin xyz="0 0 0.80"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="5" velocity="1.5"/>
  </joint>
  <link name="head_tilt_link">
    <visual><origin xyz="0.03 0 0.04"/><geometry><box size="0.08 0.20 0.06"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0.03 0 0.04"/><geometry><box size="0.08 0.20 0.06"/></geometry></collision>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/><child link="head_tilt_link"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.2" effort="5" velocity="1.5"/>
  </joint>
  <link name="head_camera_link"/>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_tilt_link"/><child link="head_camera_link"/>
    <origin xyz="0.08 0 0.04"/>
  </joint>
  <!-- REP 103 optical frame: z forward, x right, y down. -->
  <link name="head_camera_optical_frame"/>
  <joint name="head_camera_optical_joint" type="fixed">
    <parent link="head_camera_link"/><child link="head_camera_optical_frame"/>
    <origin rpy="-1.5708 0 -1.5708"/>
  </joint>

  <!-- The UR5, on the front half of the deck. -->
  <link name="ur5_base_link">
    <visual>
      <geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae"/></geometry>
    </visual>
    <collision>
      <geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/base.stl"/></geometry>
    </collision>
  </link>
  <joint name="ur5_mount_joint" type="fixed">
    <parent link="base_link"/><child link="ur5_base_link"/>
    <origin xyz="0.20 0 0.25"/>
  </joint>
  <link name="ur5_shoulder_link">
    <visual><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/shoulder.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/shoulder.stl"/></geometry></collision>
  </link>
  <joint name="ur5_shoulder_pan_joint" type="revolute">
    <parent link="ur5_base_link"/><child link="ur5_shoulder_link"/>
    <origin xyz="0.0 0.0 0.089159"/><axis xyz="0 0 1"/>
    <limit effort="150.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.15"/>
  </joint>
  <link name="ur5_upper_arm_link">
    <visual><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/upperarm.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/upperarm.stl"/></geometry></collision>
  </link>
  <joint name="ur5_shoulder_lift_joint" type="revolute">
    <parent link="ur5_shoulder_link"/><child link="ur5_upper_arm_link"/>
    <origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.13585 0.0"/><axis xyz="0 1 0"/>
    <limit effort="150.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.15"/>
  </joint>
  <link name="ur5_forearm_link">
    <visual><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/forearm.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl"/></geometry></collision>
  </link>
  <joint name="ur5_elbow_joint" type="revolute">
    <parent link="ur5_upper_arm_link"/><child link="ur5_forearm_link"/>
    <origin xyz="0.0 -0.1197 0.425"/><axis xyz="0 1 0"/>
    <limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15"/>
  </joint>
  <link name="ur5_wrist_1_link">
    <visual><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist1.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist1.stl"/></geometry></collision>
  </link>
  <joint name="ur5_wrist_1_joint" type="revolute">
    <parent link="ur5_forearm_link"/><child link="ur5_wrist_1_link"/>
    <origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.0 0.39225"/><axis xyz="0 1 0"/>
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2"/>
  </joint>
  <link name="ur5_wrist_2_link">
    <visual><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist2.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist2.stl"/></geometry></collision>
  </link>
  <joint name="ur5_wrist_2_joint" type="revolute">
    <parent link="ur5_wrist_1_link"/><child link="ur5_wrist_2_link"/>
    <origin xyz="0.0 0.093 0.0"/><axis xyz="0 0 1"/>
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2"/>
  </joint>
  <link name="ur5_wrist_3_link">
    <visual><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist3.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist3.stl"/></geometry></collision>
  </link>
  <joint name="ur5_wrist_3_joint" type="revolute">
    <parent link="ur5_wrist_2_link"/><child link="ur5_wrist_3_link"/>
    <origin xyz="0.0 0.0 0.09465"/><axis xyz="0 1 0"/>
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2"/>
  </joint>
  <!-- The tool flange (z out of the flange), as the package's tool0. -->
  <link name="ur5_tool0"/>
  <joint name="ur5_tool0_joint" type="fixed">
    <parent link="ur5_wrist_3_link"/><child link="ur5_tool0"/>
    <origin rpy="-1.57079632679 0 0" xyz="0 0.0823 0"/>
  </joint>

  <!-- A parallel gripper on the flange: its body, two fingers on prismatic joints
       (the right one mimics the left), and the grasp point between the fingertips,
       0.16 m out of the flange along tool z. -->
  <link name="gripper_link">
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.06 0.12 0.07"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.06 0.12 0.07"/></geometry></collision>
  </link>
  <joint name="gripper_mount_joint" type="fixed">
    <parent link="ur5_tool0"/><child link="gripper_link"/>
  </joint>
  <link name="gripper_left_finger_link">
    <visual><origin xyz="0 0.005 0.04"/><geometry><box size="0.02 0.01 0.08"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0.005 0.04"/><geometry><box size="0.02 0.01 0.08"/></geometry></collision>
  </link>
  <joint name="gripper_left_finger_joint" type="prismatic">
    <parent link="gripper_link"/><child link="gripper_left_finger_link"/>
    <origin xyz="0 0.005 0.07"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="40" velocity="0.1"/>
  </joint>
  <link name="gripper_right_finger_link">
    <visual><origin xyz="0 -0.005 0.04"/><geometry><box size="0.02 0.01 0.08"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 -0.005 0.04"/><geometry><box size="0.02 0.01 0.08"/></geometry></collision>
  </link>
  <joint name="gripper_right_finger_joint" type="prismatic">
    <parent link="gripper_link"/><child link="gripper_right_finger_link"/>
    <origin xyz="0 -0.005 0.07"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="40" velocity="0.1"/>
    <mimic joint="gripper_left_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="grasp_link"/>
  <joint name="grasp_joint" type="fixed">
    <parent link="gripper_link"/><child link="grasp_link"/>
    <origin xyz="0 0 0.14"/>
  </joint>
</robot>
