<?xml version="1.0"?>
<!-- The whole loop in simulation, for any robot: the kinematic simulator (`whole_body_servo
     sim`, node /sim, in place of Gazebo), robot_state_publisher, and the controller of
     servo.launch. The simulator takes the controller's velocity commands
     (/<joint>_velocity_controller/command and /cmd_vel): joint_command per_joint.

     roslaunch whole_body_servo servo_sim.launch urdf:=/path/robot.urdf \
         config:=/path/servo.yaml ee_frame:=tool0 [base_frame:=base_link] \
         [robot_config:=/path/robot.yaml start_configuration:=home] [camera_frame:=...]

     Simulator parameters left empty keep the simulator's defaults; controller arguments
     left empty keep the configuration file's values. sim.launch is this file with MBot's
     files. -->
<launch>
  <!-- the robot (as servo.launch) -->
  <arg name="urdf"/>
  <arg name="config"/>
  <arg name="robot_config" default=""/>
  <!-- chain root and tip for the simulator, which does not read the controller's
       configuration (empty: the simulator's defaults, MBot's base_link and
       left_arm_virtual_endeffector); given, they are set on the controller too -->
  <arg name="base_frame" default=""/>
  <arg name="ee_frame" default=""/>
  <!-- omnidirectional | differential (empty: the simulator's omnidirectional) -->
  <arg name="base_kind" default=""/>
  <!-- the simulated world's obstacles (a YAML file with `static_obstacles` in odom or
       the base frame): published on /whole_body_servo/obstacles for the controller -->
  <arg name="scene" default=""/>
  <!-- obstacles the controller knows from its start (`static_obstacles`); empty: none
       (the simulated world's reach it on its ~obstacles topic) -->
  <arg name="controller_scene" default=""/>
  <arg name="rviz" default="false"/>
  <arg name="rviz_config" default="$(find whole_body_servo)/launch/whole_body_servo.rviz"/>

  <!-- the controller (servo.launch's arguments; empty: the configuration file's) -->
  <arg name="goal_frame" default="ar_marker_0"/>
  <arg name="mode" default=""/>
  <arg name="autostart" default=""/>
  <arg name="follow" default=""/>
  <arg name="solver_time_limit" default=""/>
  <arg name="position_tolerance" default=""/>
  <arg name="orientation_tolerance" default=""/>
  <arg name="ee_source" default=""/>
  <arg name="ee_marker_frame" default="ee_marker"/>
  <arg name="ee_marker_filter_time" default=""/>
  <arg name="goal_filter" default=""/>
  <arg name="success_hold_time" default=""/>
  <arg name="success_at_rest" default=""/>
  <arg name="gaze" default=""/>
  <arg name="respawn" default="true"/>

  <!-- the simulator (see docs/ros.md; empty: the simulator's default) -->
  <!-- start: a named configuration of robot_config, or joint positions (chain order) -->
  <arg name="start_configuration" default=""/>
  <arg name="start_positions" default=""/>
  <!-- other joints published at 0 on /joint_states, e.g. [head_tilt_joint] -->
  <arg name="extra_joints" default=""/>
  <!-- object (marker) pose in odom: [x, y, z (m), roll, pitch, yaw (rad)]; velocity (m/s) -->
  <arg name="object_pose" default=""/>
  <arg name="object_velocity" default=""/>
  <!-- publish the end-effector marker the simulated camera sees -->
  <arg name="ee_marker" default=""/>
  <!-- the camera and its perception faults -->
  <arg name="camera_frame" default=""/>
  <!-- the joints that aim the simulated camera, e.g. [head_pan_joint, head_tilt_joint] -->
  <arg name="head_joints" default=""/>
  <arg name="camera_fov" default=""/>                <!-- [h, v] full angles (rad) -->
  <arg name="camera_range" default=""/>              <!-- m; 0: unlimited -->
  <arg name="occlusion_radius" default=""/>          <!-- m; arm links hide markers; 0: off -->
  <arg name="marker_rate" default=""/>               <!-- Hz; 0: every step -->
  <arg name="marker_latency" default=""/>            <!-- s -->
  <arg name="marker_position_noise" default=""/>     <!-- m -->
  <arg name="marker_orientation_noise" default=""/>  <!-- rad -->
  <arg name="marker_dropout" default=""/>            <!-- [mean visible, mean hidden] s -->
  <arg name="calibration_joint_offset" default=""/>       <!-- rad (σ) -->
  <arg name="calibration_camera_position" default=""/>    <!-- m (σ) -->
  <arg name="calibration_camera_orientation" default=""/> <!-- rad (σ) -->
  <arg name="seed" default=""/>

  <include file="$(find whole_body_servo)/launch/servo.launch">
    <arg name="urdf" value="$(arg urdf)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="robot_config" value="$(arg robot_config)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="ee_frame" value="$(arg ee_frame)"/>
    <arg name="scene" value="$(arg controller_scene)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="rviz_config" value="$(arg rviz_config)"/>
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
    <arg name="joint_command" value="per_joint"/>
  </include>

  <node pkg="whole_body_servo" type="whole_body_servo_sim" name="sim" output="screen">
    <!-- empty: the model comes from /robot_description -->
    <param name="urdf_file" value=""/>
    <param if="$(eval arg('robot_config') != '')" name="robot_config" value="$(arg robot_config)"/>
    <param if="$(eval arg('base_frame') != '')" name="base_frame" value="$(arg base_frame)"/>
    <param if="$(eval arg('ee_frame') != '')" name="ee_frame" value="$(arg ee_frame)"/>
    <param if="$(eval arg('base_kind') != '')" name="base_kind" value="$(arg base_kind)"/>
    <param if="$(eval arg('start_configuration') != '')"
           name="start_configuration" value="$(arg start_configuration)"/>
    <rosparam if="$(eval arg('start_positions') != '')" param="start_positions"
              subst_value="true">$(arg start_positions)</rosparam>
    <rosparam if="$(eval arg('extra_joints') != '')" param="extra_joints"
              subst_value="true">$(arg extra_joints)</rosparam>
    <param name="marker_frame" value="$(arg goal_frame)"/>
    <rosparam if="$(eval arg('object_pose') != '')" param="object_pose"
              subst_value="true">$(arg object_pose)</rosparam>
    <rosparam if="$(eval arg('object_velocity') != '')" param="object_velocity"
              subst_value="true">$(arg object_velocity)</rosparam>
    <param if="$(eval arg('ee_marker') != '')" name="ee_marker" value="$(arg ee_marker)"/>
    <param name="ee_marker_frame" value="$(arg ee_marker_frame)"/>
    <param if="$(eval arg('camera_frame') != '')" name="camera_frame" value="$(arg camera_frame)"/>
    <rosparam if="$(eval arg('head_joints') != '')" param="head_joints"
              subst_value="true">$(arg head_joints)</rosparam>
    <rosparam if="$(eval arg('camera_fov') != '')" param="camera_fov"
              subst_value="true">$(arg camera_fov)</rosparam>
    <param if="$(eval arg('camera_range') != '')" name="camera_range" value="$(arg camera_range)"/>
    <param if="$(eval arg('occlusion_radius') != '')"
           name="occlusion_radius" value="$(arg occlusion_radius)"/>
    <param if="$(eval arg('marker_rate') != '')" name="marker_rate" value="$(arg marker_rate)"/>
    <param if="$(eval arg('marker_latency') != '')"
           name="marker_latency" value="$(arg marker_latency)"/>
    <param if="$(eval arg('marker_position_noise') != '')"
           name="marker_position_noise" value="$(arg marker_position_noise)"/>
    <param if="$(eval arg('marker_orientation_noise') != '')"
           name="marker_orientation_noise" value="$(arg marker_orientation_noise)"/>
    <rosparam if="$(eval arg('marker_dropout') != '')" param="marker_dropout"
              subst_value="true">$(arg marker_dropout)</rosparam>
    <param if="$(eval arg('calibration_joint_offset') != '')"
           name="calibration_joint_offset" value="$(arg calibration_joint_offset)"/>
    <param if="$(eval arg('calibration_camera_position') != '')"
           name="calibration_camera_position" value="$(arg calibration_camera_position)"/>
    <param if="$(eval arg('calibration_camera_orientation') != '')"
           name="calibration_camera_orientation" value="$(arg calibration_camera_orientation)"/>
    <param if="$(eval arg('seed') != '')" name="seed" value="$(arg seed)"/>
    <rosparam if="$(eval arg('scene') != '')" command="load" file="$(arg scene)"/>
  </node>

  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
</launch>
