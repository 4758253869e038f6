<?xml version="1.0"?>
<!-- The whole loop in simulation: the kinematic simulator (in place of Gazebo),
     robot_state_publisher, and the controller, on MBot: servo_sim.launch with MBot's
     URDF, controller configuration and robot config.
     roslaunch whole_body_servo sim.launch, then:
     rostopic pub -1 /whole_body_servo/event_in std_msgs/String e_start -->
<launch>
  <arg name="goal_frame" default="ar_marker_0"/>
  <arg name="mode" default="arm_base"/>
  <arg name="autostart" default="false"/>
  <!-- true: after e_success keep servoing the (moving) goal until e_stop -->
  <arg name="follow" default="false"/>
  <arg name="solver_time_limit" default="0.02"/>
  <!-- success tolerances (m, rad): the paper's simulation values -->
  <arg name="position_tolerance" default="0.01"/>
  <arg name="orientation_tolerance" default="0.05"/>
  <!-- object (marker) pose in odom: x y z (m) roll pitch yaw (rad); velocity (m/s) -->
  <arg name="object_pose" default="[0.6, 0.1, 0.75, 0.0, -1.5708, 0.0]"/>
  <arg name="object_velocity" default="[0.0, 0.0, 0.0]"/>
  <arg name="start_configuration" default="pregrasp"/>
  <arg name="rviz" default="false"/>
  <!-- end effector from fk or from the end-effector marker the simulated camera sees -->
  <arg name="ee_source" default="fk"/>
  <arg name="ee_marker" default="true"/>
  <arg name="ee_marker_frame" default="ee_marker"/>
  <arg name="ee_marker_filter_time" default="0.5"/>
  <arg name="goal_filter" default="latest"/>
  <arg name="success_hold_time" default="0.3"/>
  <arg name="success_at_rest" default="true"/>
  <!-- the controller aims the head camera (the simulated head follows its commands) -->
  <arg name="gaze" default="false"/>
  <!-- the head camera and its perception faults; the defaults are ideal perception -->
  <arg name="camera_frame" default="head_camera_optical_frame"/>
  <!-- The joints that aim the simulated head camera (MBot: its pan joint). -->
  <arg name="head_joints" default="[head_pan_joint]"/>
  <arg name="camera_fov" default="[]"/>             <!-- [h, v] full angles (rad), e.g. [1.012, 0.785] -->
  <arg name="camera_range" default="0.0"/>          <!-- m; 0: unlimited -->
  <arg name="occlusion_radius" default="0.0"/>      <!-- m; arm links hide markers; 0: off -->
  <arg name="marker_rate" default="0.0"/>           <!-- Hz; 0: every step -->
  <arg name="marker_latency" default="0.0"/>        <!-- s -->
  <arg name="marker_position_noise" default="0.0"/> <!-- m -->
  <arg name="marker_orientation_noise" default="0.0"/> <!-- rad -->
  <arg name="marker_dropout" default="[]"/>         <!-- [mean visible, mean hidden] s -->
  <arg name="calibration_joint_offset" default="0.0"/>       <!-- rad (σ) -->
  <arg name="calibration_camera_position" default="0.0"/>    <!-- m (σ) -->
  <arg name="calibration_camera_orientation" default="0.0"/> <!-- rad (σ) -->
  <arg name="seed" default="0"/>
  <!-- the simulated world's obstacles (a YAML file with `static_obstacles` in odom or
       base_link, e.g. config/scenes/table.yaml): the simulator publishes them on
       /whole_body_servo/obstacles, so the controller learns them as from a perception
       node, and reports the robot's true clearance on /sim/clearance (m) -->
  <arg name="scene" default="$(find whole_body_servo)/config/scenes/none.yaml"/>

  <include file="$(find whole_body_servo)/launch/servo_sim.launch">
    <arg name="urdf" value="$(find whole_body_servo)/robots/mbot.urdf"/>
    <arg name="config" value="$(find whole_body_servo)/config/mbot.yaml"/>
    <arg name="robot_config" value="$(find whole_body_servo)/robots/mbot.yaml"/>
    <arg name="controller_scene" value="$(find whole_body_servo)/config/scenes/none.yaml"/>
    <arg name="scene" value="$(arg scene)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="goal_frame" value="$(arg goal_frame)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="autostart" value="$(arg autostart)"/>
    <arg name="follow" value="$(arg follow)"/>
    <arg name="solver_time_limit" value="$(arg solver_time_limit)"/>
    <arg name="position_tolerance" value="$(arg position_tolerance)"/>
    <arg name="orientation_tolerance" value="$(arg orientation_tolerance)"/>
    <arg name="ee_source" value="$(arg ee_source)"/>
    <arg name="ee_marker_frame" value="$(arg ee_marker_frame)"/>
    <arg name="ee_marker_filter_time" value="$(arg ee_marker_filter_time)"/>
    <arg name="goal_filter" value="$(arg goal_filter)"/>
    <arg name="success_hold_time" value="$(arg success_hold_time)"/>
    <arg name="success_at_rest" value="$(arg success_at_rest)"/>
    <arg name="gaze" value="$(arg gaze)"/>
    <arg name="start_configuration" value="$(arg start_configuration)"/>
    <arg name="object_pose" value="$(arg object_pose)"/>
    <arg name="object_velocity" value="$(arg object_velocity)"/>
    <arg name="ee_marker" value="$(arg ee_marker)"/>
    <arg name="camera_frame" value="$(arg camera_frame)"/>
    <arg name="head_joints" value="$(arg head_joints)"/>
    <arg name="camera_fov" value="$(arg camera_fov)"/>
    <arg name="camera_range" value="$(arg camera_range)"/>
    <arg name="occlusion_radius" value="$(arg occlusion_radius)"/>
    <arg name="marker_rate" value="$(arg marker_rate)"/>
    <arg name="marker_latency" value="$(arg marker_latency)"/>
    <arg name="marker_position_noise" value="$(arg marker_position_noise)"/>
    <arg name="marker_orientation_noise" value="$(arg marker_orientation_noise)"/>
    <arg name="marker_dropout" value="$(arg marker_dropout)"/>
    <arg name="calibration_joint_offset" value="$(arg calibration_joint_offset)"/>
    <arg name="calibration_camera_position" value="$(arg calibration_camera_position)"/>
    <arg name="calibration_camera_orientation" value="$(arg calibration_camera_orientation)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
</launch>
