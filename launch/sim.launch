<?xml version="1.0"?>
<!-- The whole loop in simulation: the kinematic simulator (in place of Gazebo),
     robot_state_publisher, and the controller of mbot.launch.
     roslaunch whole_body_servo sim.launch, then:
     rostopic pub -1 /whole_body_servo/event_in std_msgs/String e_start -->
<launch>
  <arg name="goal_frame" default="ar_marker_0"/>
  <arg name="mode" default="arm_base"/>
  <arg name="autostart" default="false"/>
  <arg name="solver_time_limit" default="0.02"/>
  <!-- success tolerances (m, rad): the paper's simulation values -->
  <arg name="position_tolerance" default="0.01"/>
  <arg name="orientation_tolerance" default="0.05"/>
  <!-- object (marker) pose in odom: x y z (m) roll pitch yaw (rad); velocity (m/s) -->
  <arg name="object_pose" default="[0.6, 0.1, 0.75, 0.0, -1.5708, 0.0]"/>
  <arg name="object_velocity" default="[0.0, 0.0, 0.0]"/>
  <arg name="start_configuration" default="pregrasp"/>
  <arg name="rviz" default="false"/>

  <include file="$(find whole_body_servo)/launch/mbot.launch">
    <arg name="goal_frame" value="$(arg goal_frame)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="autostart" value="$(arg autostart)"/>
    <arg name="solver_time_limit" value="$(arg solver_time_limit)"/>
    <arg name="position_tolerance" value="$(arg position_tolerance)"/>
    <arg name="orientation_tolerance" value="$(arg orientation_tolerance)"/>
  </include>

  <node pkg="whole_body_servo" type="whole_body_servo_sim" name="sim" output="screen">
    <param name="urdf_file" value=""/>
    <param name="robot_config" value="$(find whole_body_servo)/robots/mbot.yaml"/>
    <param name="start_configuration" value="$(arg start_configuration)"/>
    <param name="marker_frame" value="$(arg goal_frame)"/>
    <rosparam param="object_pose" subst_value="true">$(arg object_pose)</rosparam>
    <rosparam param="object_velocity" subst_value="true">$(arg object_velocity)</rosparam>
    <rosparam param="extra_joints">[head_pan_joint]</rosparam>
  </node>

  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find whole_body_servo)/launch/whole_body_servo.rviz"/>
</launch>
