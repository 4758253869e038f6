<?xml version="1.0"?>
<!-- whole_body_servo on the real MBot: the controller only (the robot's drivers publish
     /joint_states, the marker detector publishes the goal frame on /tf).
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
       here once the master is up again -->
  <arg name="respawn" default="true"/>
  <!-- false when the robot's bringup already loads /robot_description -->
  <arg name="load_robot_description" default="true"/>

  <param if="$(arg load_robot_description)" name="robot_description"
         textfile="$(find whole_body_servo)/robots/mbot.urdf"/>

  <node pkg="whole_body_servo" type="whole_body_servo_node" name="whole_body_servo" output="screen"
        respawn="$(arg respawn)" respawn_delay="1">
    <rosparam command="load" file="$(find whole_body_servo)/config/mbot.yaml"/>
    <rosparam command="load" file="$(arg scene)"/>
    <!-- empty: the model comes from /robot_description -->
    <param name="urdf_file" value=""/>
    <!-- collision settings (disabled self-collision pairs) of the URDF's <collision> geometry -->
    <param name="robot_config" value="$(find whole_body_servo)/robots/mbot.yaml"/>
    <param name="goal_frame" value="$(arg goal_frame)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="autostart" value="$(arg autostart)"/>
    <param name="follow" value="$(arg follow)"/>
    <param name="solver_time_limit" value="$(arg solver_time_limit)"/>
    <param name="position_tolerance" value="$(arg position_tolerance)"/>
    <param name="orientation_tolerance" value="$(arg orientation_tolerance)"/>
    <param name="ee_source" value="$(arg ee_source)"/>
    <param name="ee_marker_frame" value="$(arg ee_marker_frame)"/>
    <param name="ee_marker_filter_time" value="$(arg ee_marker_filter_time)"/>
    <param name="goal_filter" value="$(arg goal_filter)"/>
    <param name="success_hold_time" value="$(arg success_hold_time)"/>
    <param name="success_at_rest" value="$(arg success_at_rest)"/>
    <param name="gaze_enabled" value="$(arg gaze)"/>
  </node>
</launch>
