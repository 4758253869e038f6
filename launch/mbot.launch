<?xml version="1.0"?>
<!-- whole_body_servo on the real MBot: the controller only (the robot's drivers publish
     /joint_states, the marker detector publishes the goal frame on /tf): servo.launch with
     MBot's URDF, controller configuration and robot config.
     roslaunch whole_body_servo mbot.launch [goal_frame:=ar_marker_0] [mode:=arm_base] -->
<launch>
  <arg name="goal_frame" default="ar_marker_0"/>
  <arg name="mode" default="arm_base"/>
  <arg name="autostart" default="false"/>
  <!-- true: after e_success keep servoing the (moving) goal until e_stop -->
  <arg name="follow" default="false"/>
  <!-- Clarabel's time per tick (s); raise it for a debug build of the binary. -->
  <arg name="solver_time_limit" default="0.02"/>
  <!-- success tolerances (m, rad): the paper's real-robot values -->
  <arg name="position_tolerance" default="0.05"/>
  <arg name="orientation_tolerance" default="0.1"/>
  <!-- end effector from forward kinematics (fk) or from a marker fixed to it (marker) -->
  <arg name="ee_source" default="fk"/>
  <arg name="ee_marker_frame" default="ee_marker"/>
  <!-- the marker correction's low-pass time constant (s; 0: the latest detection) -->
  <arg name="ee_marker_filter_time" default="0.5"/>
  <!-- the goal from its detections: latest | average (a still object) |
       constant_velocity (a moving one, with follow) -->
  <arg name="goal_filter" default="latest"/>
  <!-- e_success once the error has stayed within the tolerances this long (s) -->
  <arg name="success_hold_time" default="0.3"/>
  <!-- e_success only where braking from the command would come to rest within the
       tolerances too (false: the error now alone, the original node) -->
  <arg name="success_at_rest" default="true"/>
  <!-- active gaze: point the head camera at the goal (and the gripper with ee_source
       marker) by position commands on /head_pan_joint_position_controller/command -->
  <arg name="gaze" default="false"/>
  <!-- scene obstacles for the node's lifetime (a YAML file with `static_obstacles`, e.g.
       config/scenes/table.yaml); more arrive on /whole_body_servo/obstacles
       (visualization_msgs/MarkerArray: CUBE, SPHERE, CYLINDER in any tf frame) -->
  <arg name="scene" default="$(find whole_body_servo)/config/scenes/none.yaml"/>
  <!-- restart the node when it exits with an error: after the ROS master was lost the
       node commands zero and exits non-zero (rosrust cannot re-register), and comes back
       here once the master is up again (a configuration error does not exit the node) -->
  <arg name="respawn" default="true"/>
  <!-- false when the robot's bringup already loads /robot_description -->
  <arg name="load_robot_description" default="true"/>
  <!-- the arm's command: per_joint (empty: config/mbot.yaml's, MBot's
       JointVelocityControllers) | group | trajectory | position_group; empty topics: the
       node's defaults -->
  <arg name="joint_command" default=""/>
  <arg name="joint_trajectory_topic" default=""/>
  <arg name="joint_group_command_topic" default=""/>
  <arg name="rviz" default="false"/>

  <include file="$(find whole_body_servo)/launch/servo.launch">
    <arg name="urdf" value="$(find whole_body_servo)/robots/mbot.urdf"/>
    <arg name="load_robot_description" value="$(arg load_robot_description)"/>
    <arg name="config" value="$(find whole_body_servo)/config/mbot.yaml"/>
    <!-- collision settings (disabled self-collision pairs) of the URDF's <collision> geometry -->
    <arg name="robot_config" value="$(find whole_body_servo)/robots/mbot.yaml"/>
    <arg name="scene" value="$(arg scene)"/>
    <arg name="respawn" value="$(arg respawn)"/>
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
    <arg name="joint_command" value="$(arg joint_command)"/>
    <arg name="joint_trajectory_topic" value="$(arg joint_trajectory_topic)"/>
    <arg name="joint_group_command_topic" value="$(arg joint_group_command_topic)"/>
  </include>
</launch>
