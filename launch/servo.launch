<?xml version="1.0"?>
<!-- whole_body_servo for any robot: the controller node with a robot's URDF, controller
     configuration and robot config (the robot's drivers publish /joint_states, a marker
     detector publishes the goal frame on /tf).

     roslaunch whole_body_servo servo.launch urdf:=/path/robot.urdf config:=/path/servo.yaml \
         [robot_config:=/path/robot.yaml] [joint_command:=trajectory] ...

     Node parameters given as arguments here override the configuration file's; an
     argument left empty (the default of most) leaves the configuration file's value, or
     the node's default, in place. mbot.launch is this file with MBot's files. -->
<launch>
  <!-- the robot -->
  <!-- URDF file loaded as /robot_description (plain URDF, not xacro); ignored with
       load_robot_description:=false, when the robot's bringup loads it -->
  <arg name="urdf" default=""/>
  <arg name="load_robot_description" default="true"/>
  <!-- the controller's YAML parameter file (base_frame, ee_frame, rate, limits, ...);
       required -->
  <arg name="config"/>
  <!-- robot config (robots/*.yaml): disabled self-collision pairs and replacements for
       the URDF's <collision> geometry; empty: no self-collision pairs are checked -->
  <arg name="robot_config" default=""/>
  <!-- scene obstacles for the node's lifetime (a YAML file with `static_obstacles`);
       empty: none -->
  <arg name="scene" default=""/>

  <!-- the node -->
  <arg name="node_name" default="whole_body_servo"/>
  <!-- restart the node when it exits with an error: after the ROS master was lost the
       node commands zero and exits non-zero (rosrust cannot re-register), and comes back
       here once the master is up again. A configuration error does not exit the node
       (it stays up without commanding and reports the error once), so it does not
       restart it either. -->
  <arg name="respawn" default="true"/>
  <arg name="rviz" default="false"/>
  <arg name="rviz_config" default="$(find whole_body_servo)/launch/whole_body_servo.rviz"/>

  <!-- node parameters; empty: the configuration file's value or the node's default -->
  <!-- the chain: root (goals and cmd_vel in this frame) and tip links -->
  <arg name="base_frame" default=""/>
  <arg name="ee_frame" default=""/>
  <!-- tf frame of the goal marker (node default ar_marker_0) -->
  <arg name="goal_frame" default=""/>
  <!-- arm | arm_base -->
  <arg name="mode" default=""/>
  <arg name="autostart" default=""/>
  <!-- true: after e_success keep servoing the (moving) goal until e_stop -->
  <arg name="follow" default=""/>
  <!-- Clarabel's / the dense solver's time per tick (s); raise it for a debug build -->
  <arg name="solver_time_limit" default=""/>
  <!-- success tolerances (m, rad) -->
  <arg name="position_tolerance" default=""/>
  <arg name="orientation_tolerance" default=""/>
  <!-- end effector from forward kinematics (fk) or from a marker fixed to it (marker) -->
  <arg name="ee_source" default=""/>
  <arg name="ee_marker_frame" default=""/>
  <!-- the marker correction's low-pass time constant (s; 0: the latest detection) -->
  <arg name="ee_marker_filter_time" default=""/>
  <!-- the goal from its detections: latest | average | constant_velocity -->
  <arg name="goal_filter" default=""/>
  <!-- e_success once the error has stayed within the tolerances this long (s) -->
  <arg name="success_hold_time" default=""/>
  <!-- e_success only where braking from the command would come to rest within the
       tolerances too -->
  <arg name="success_at_rest" default=""/>
  <!-- active gaze: point the head camera at the goal (head_joints,
       head_command_topics, gaze_camera_frame in the configuration file) -->
  <arg name="gaze" default=""/>
  <!-- the arm's command: per_joint | group (velocities) | trajectory
       (trajectory_msgs/JointTrajectory for a JointTrajectoryController) | position_group
       (positions for a JointGroupPositionController) -->
  <arg name="joint_command" default=""/>
  <!-- where `trajectory` publishes (node default arm_controller/command) -->
  <arg name="joint_trajectory_topic" default=""/>
  <!-- where `group` and `position_group` publish (node default
       joint_group_velocity_controller/command or joint_group_position_controller/command) -->
  <arg name="joint_group_command_topic" default=""/>
  <!-- the trajectory point's time_from_start (s; node default 0: one control period) -->
  <arg name="trajectory_time_from_start" default=""/>

  <param if="$(eval arg('load_robot_description') and arg('urdf') != '')"
         name="robot_description" textfile="$(arg urdf)"/>

  <node pkg="whole_body_servo" type="whole_body_servo_node" name="$(arg node_name)"
        output="screen" respawn="$(arg respawn)" respawn_delay="1">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval arg('scene') != '')" command="load" file="$(arg scene)"/>
    <!-- empty: the model comes from /robot_description -->
    <param name="urdf_file" value=""/>
    <param if="$(eval arg('robot_config') != '')" name="robot_config" value="$(arg robot_config)"/>
    <param if="$(eval arg('base_frame') != '')" name="base_frame" value="$(arg base_frame)"/>
    <param if="$(eval arg('ee_frame') != '')" name="ee_frame" value="$(arg ee_frame)"/>
    <param if="$(eval arg('goal_frame') != '')" name="goal_frame" value="$(arg goal_frame)"/>
    <param if="$(eval arg('mode') != '')" name="mode" value="$(arg mode)"/>
    <param if="$(eval arg('autostart') != '')" name="autostart" value="$(arg autostart)"/>
    <param if="$(eval arg('follow') != '')" name="follow" value="$(arg follow)"/>
    <param if="$(eval arg('solver_time_limit') != '')"
           name="solver_time_limit" value="$(arg solver_time_limit)"/>
    <param if="$(eval arg('position_tolerance') != '')"
           name="position_tolerance" value="$(arg position_tolerance)"/>
    <param if="$(eval arg('orientation_tolerance') != '')"
           name="orientation_tolerance" value="$(arg orientation_tolerance)"/>
    <param if="$(eval arg('ee_source') != '')" name="ee_source" value="$(arg ee_source)"/>
    <param if="$(eval arg('ee_marker_frame') != '')"
           name="ee_marker_frame" value="$(arg ee_marker_frame)"/>
    <param if="$(eval arg('ee_marker_filter_time') != '')"
           name="ee_marker_filter_time" value="$(arg ee_marker_filter_time)"/>
    <param if="$(eval arg('goal_filter') != '')" name="goal_filter" value="$(arg goal_filter)"/>
    <param if="$(eval arg('success_hold_time') != '')"
           name="success_hold_time" value="$(arg success_hold_time)"/>
    <param if="$(eval arg('success_at_rest') != '')"
           name="success_at_rest" value="$(arg success_at_rest)"/>
    <param if="$(eval arg('gaze') != '')" name="gaze_enabled" value="$(arg gaze)"/>
    <param if="$(eval arg('joint_command') != '')"
           name="joint_command" value="$(arg joint_command)"/>
    <param if="$(eval arg('joint_trajectory_topic') != '')"
           name="joint_trajectory_topic" value="$(arg joint_trajectory_topic)"/>
    <param if="$(eval arg('joint_group_command_topic') != '')"
           name="joint_group_command_topic" value="$(arg joint_group_command_topic)"/>
    <param if="$(eval arg('trajectory_time_from_start') != '')"
           name="trajectory_time_from_start" value="$(arg trajectory_time_from_start)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
