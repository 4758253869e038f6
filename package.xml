<?xml version="1.0"?>
<package format="2">
  <name>whole_body_servo</name>
  <version>0.1.0</version>
  <description>
    Real-time optimisation-based whole-body (arm + mobile base) Cartesian velocity
    controller for mobile manipulators; drop-in for the MBot controller (ROS 1).
    Built with cargo, not catkin: see README.md.
  </description>
  <maintainer email="dev@whole-body-servo.invalid">whole_body_servo developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cargo</buildtool_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rosbag</exec_depend>

  <export/>
</package>
