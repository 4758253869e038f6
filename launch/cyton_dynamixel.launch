<?xml version="1.0"?>
<!--
  The Dynamixel velocity driver of MBot's Cyton Gamma 1500 arm (`whole_body_servo
  dynamixel`, see docs/dynamixel.md): per-joint std_msgs/Float64 velocity commands on
  /left_arm_jointN_velocity_controller/command in, /joint_states out, status on
  /dynamixel/status, e_reset on /dynamixel/event_in.

    roslaunch whole_body_servo cyton_dynamixel.launch port:=/dev/ttyUSB0

  Arguments:
    config                 joint table (YAML); ids, models, zero offsets, limits
    port                   serial port; empty: the table's `port`
    baud_rate              bit/s; 0: the table's `baud_rate`
    robot_state_publisher  also publish tf of the arm from /joint_states and the URDF
    urdf                   URDF loaded into /robot_description for robot_state_publisher
-->
<launch>
  <arg name="config" default="$(find whole_body_servo)/config/cyton_gamma_1500_dynamixel.yaml"/>
  <arg name="port" default=""/>
  <arg name="baud_rate" default="0"/>
  <arg name="robot_state_publisher" default="false"/>
  <arg name="urdf" default="$(find whole_body_servo)/robots/mbot.urdf"/>

  <node pkg="whole_body_servo" type="whole_body_servo" name="dynamixel" args="dynamixel"
        output="screen" required="true">
    <param name="config" value="$(arg config)"/>
    <param name="port" value="$(arg port)" if="$(eval arg('port') != '')"/>
    <param name="baud_rate" value="$(arg baud_rate)" type="int"
           if="$(eval int(arg('baud_rate')) != 0)"/>
  </node>

  <group if="$(arg robot_state_publisher)">
    <param name="robot_description" textfile="$(arg urdf)"/>
    <node pkg="robot_state_publisher" type="robot_state_publisher"
          name="robot_state_publisher"/>
  </group>
</launch>
