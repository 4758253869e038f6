<?xml version="1.0"?>
<!--
  MBot service robot: omnidirectional (mecanum) base, head with a pan joint and a
  camera, and a Robai Cyton Gamma 1500 7-DoF arm mounted on the robot's left.
  Written by the whole_body_servo project from the public facts collected in
  DESIGN.md §4 (joint origins, axes and limits of the public Cyton model; joint6's
  pitch is 3.14, not pi, as in that model). Visuals are simple primitives.
  Frames follow REP 103: base_link at floor level, x forward, y left, z up.
-->
<robot name="mbot">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>

  <!-- Base -->
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.6"/></geometry>
      <material name="white"/>
    </visual>
    <!-- Collision: MBot's round base, about 0.6 m wide, from 3 cm above the floor
         (wheel clearance, so that a floor plane does not touch it) to 0.5 m, below
         the arm (whose lowest point at q = 0 is about 0.58 m). -->
    <collision>
      <origin xyz="0 0 0.265" rpy="0 0 0"/>
      <geometry><cylinder radius="0.3" length="0.47"/></geometry>
    </collision>
  </link>

  <!-- Torso: the column between the base and the head that carries the arm on its
       left side (the arm mount plane is at y = 0.106) -->
  <link name="torso_link">
    <collision>
      <origin xyz="-0.02 0 0.6325" rpy="0 0 0"/>
      <geometry><box size="0.28 0.2 0.265"/></geometry>
    </collision>
  </link>
  <joint name="torso_joint" type="fixed">
    <parent link="base_link"/>
    <child link="torso_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="base_laser_front_link"/>
  <joint name="base_laser_front_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_laser_front_link"/>
    <origin xyz="0.2 0 0.2" rpy="0 0 0"/>
  </joint>

  <!-- Head: pan joint and the camera used for marker detection -->
  <link name="head_link">
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <!-- Collision: symmetric about the pan axis, so the pan position does not
         matter (the collision model holds head_pan_joint at 0); it holds the camera. -->
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.13"/></geometry>
    </collision>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="head_link"/>
    <origin xyz="0.05 0 0.765" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="1.0"/>
  </joint>
  <link name="head_camera_link">
    <visual>
      <geometry><box size="0.03 0.12 0.03"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_link"/>
    <child link="head_camera_link"/>
    <!-- looking forward and 35 degrees down, at the table in front of the robot -->
    <origin xyz="0.1 0 0.15" rpy="0 0.6109 0"/>
  </joint>
  <link name="head_camera_optical_frame"/>
  <joint name="head_camera_optical_joint" type="fixed">
    <parent link="head_camera_link"/>
    <child link="head_camera_optical_frame"/>
    <!-- REP 103 optical frame: z forward, x right, y down -->
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>

  <!-- Arm mount -->
  <link name="left_arm_base_link">
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.0115 0.047" rpy="0 0 0"/>
      <geometry><box size="0.154 0.177 0.094"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="left_arm_base_link"/>
    <origin xyz="0.059 0.106 0.6265" rpy="-1.5707963267948966 2.092253 0.05"/>
  </joint>

  <!-- Cyton Gamma 1500. Collision boxes: origin, rpy and size copied from the public
       description socrob/cyton_gamma_1500_description,
       xacro/ist_cyton_gamma_1500_macros.urdf.xacro (links base_link, shoulder_roll,
       shoulder_pitch, shoulder_yaw, elbow_pitch, elbow_yaw and Wrist, which is
       wrist_roll here). That model gives wrist_pitch no collision element: its box
       here spans the link from joint5 to joint6 (0.115 m) with elbow_yaw's width.
       The gripper box stands for the public model's two fingers (0.04 x 0.07 x
       0.165 each, on mimic-joint links MBot's model does not have): it runs from
       the wrist box down to the virtual end effector, around it. -->
  <link name="left_arm_shoulder_roll">
    <visual><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.0587" rpy="1.5708 0 0"/><geometry><box size="0.09829 0.18143 0.08392"/></geometry></collision>
  </link>
  <link name="left_arm_shoulder_pitch">
    <visual><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.02 -0.001 0.064" rpy="1.5708 0 0"/><geometry><box size="0.0709 0.19363 0.083"/></geometry></collision>
  </link>
  <link name="left_arm_shoulder_yaw">
    <visual><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><cylinder radius="0.028" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.003 0.0225 0.057" rpy="1.5708 0 -1.5708"/><geometry><box size="0.0717 0.1846 0.0756"/></geometry></collision>
  </link>
  <link name="left_arm_elbow_pitch">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.026" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.017 0.004 0.0461" rpy="1.5708 0 3.1416"/><geometry><box size="0.0549 0.1557 0.076"/></geometry></collision>
  </link>
  <link name="left_arm_elbow_yaw">
    <visual><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><cylinder radius="0.024" length="0.07"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.0172 0.047" rpy="1.5708 0 1.5708"/><geometry><box size="0.0535 0.1160 0.053"/></geometry></collision>
  </link>
  <link name="left_arm_wrist_pitch">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.022" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.013 0 0.05" rpy="0 0 0"/><geometry><box size="0.053 0.053 0.1"/></geometry></collision>
  </link>
  <link name="left_arm_wrist_roll">
    <visual><origin xyz="0 0 -0.06" rpy="0 0 0"/><geometry><box size="0.04 0.06 0.12"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="-0.013 0 0.0359" rpy="0 0 -1.57"/><geometry><box size="0.06 0.09 0.1"/></geometry></collision>
    <collision><origin xyz="-0.012 0.018 -0.072" rpy="0 0 0"/><geometry><box size="0.07 0.07 0.116"/></geometry></collision>
  </link>
  <link name="left_arm_virtual_endeffector"/>

  <joint name="left_arm_joint0" type="revolute">
    <parent link="left_arm_base_link"/>
    <child link="left_arm_shoulder_roll"/>
    <origin xyz="0 0 0.05315" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5509" upper="2.5585" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_joint1" type="revolute">
    <parent link="left_arm_shoulder_roll"/>
    <child link="left_arm_shoulder_pitch"/>
    <origin xyz="0.0205 0 0.12435" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.707" upper="1.6379" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_joint2" type="revolute">
    <parent link="left_arm_shoulder_pitch"/>
    <child link="left_arm_shoulder_yaw"/>
    <origin xyz="-0.0215 -0.0205 0.1255" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5459" upper="1.73" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_joint3" type="revolute">
    <parent link="left_arm_shoulder_yaw"/>
    <child link="left_arm_elbow_pitch"/>
    <origin xyz="0.018 0.0206 0.1158" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6072" upper="1.6149" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_joint4" type="revolute">
    <parent link="left_arm_elbow_pitch"/>
    <child link="left_arm_elbow_yaw"/>
    <origin xyz="-0.0171 -0.018 0.09746" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.8757" upper="1.4615" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_joint5" type="revolute">
    <parent link="left_arm_elbow_yaw"/>
    <child link="left_arm_wrist_pitch"/>
    <origin xyz="-0.02626 0.018 0.0718" rpy="0 0 3.141592653589793"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5766" upper="1.5382" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_joint6" type="revolute">
    <parent link="left_arm_wrist_pitch"/>
    <child link="left_arm_wrist_roll"/>
    <origin xyz="-0.026255 0 0.115" rpy="0 3.14 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.5279" upper="2.5355" effort="100" velocity="1.0"/>
  </joint>
  <joint name="left_arm_virtual_endeffector_joint" type="fixed">
    <parent link="left_arm_wrist_roll"/>
    <child link="left_arm_virtual_endeffector"/>
    <origin xyz="-0.012 0.018 -0.130" rpy="0 0 0"/>
  </joint>

  <!-- ros_control transmissions of the arm's velocity controllers (ignored by the kinematics) -->
  <transmission name="left_arm_joint0_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_arm_joint0"><hardwareInterface>hardware_interface/VelocityJointInterface</hardwareInterface></joint>
    <actuator name="left_arm_joint0_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
