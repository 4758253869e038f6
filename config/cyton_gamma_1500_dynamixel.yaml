# Joint table of MBot's Cyton Gamma 1500 arm for `whole_body_servo dynamixel`.
#
# Units: rad, rad/s, s, Hz. Joint angle q and servo angle s (rad from the servo's centre
# tick, counter-clockwise positive seen from the horn): q = direction * (s - zero_offset).
# Position limits are those of robots/mbot.urdf (left_arm_joint0..6), velocity limits
# its 1.0 rad/s. The Cyton Gamma 1500 has MX-64 servos in the shoulder and MX-28 in the
# elbow and wrist (protocol 1.0 firmware); the gripper servo (id 8, MX-28) is not a URDF
# joint and is not driven here. Ids, zero offsets and directions are the factory
# assumptions (id = joint number + 1, centre tick = joint zero, direction +1): calibrate
# them on the robot.
port: /dev/ttyUSB0
baud_rate: 1000000
protocol: 1              # bus-wide; a joint may override it with its own `protocol`
rate: 50.0               # Hz, cycle rate of the ROS node
command_timeout: 0.25    # s: a command older than this stops its joint
reply_timeout: 0.02      # s: wait for one status packet
max_retries: 2           # retries of a failed exchange before the arm is stopped
reopen_backoff_initial: 0.1  # s, doubles after each failed reopen
reopen_backoff_max: 2.0      # s
joints:
  - { name: left_arm_joint0, id: 1, model: MX-64, zero_offset: 0.0, direction: 1, position_limits: [-2.5509, 2.5585], velocity_limit: 1.0 }
  - { name: left_arm_joint1, id: 2, model: MX-64, zero_offset: 0.0, direction: 1, position_limits: [-1.707, 1.6379], velocity_limit: 1.0 }
  - { name: left_arm_joint2, id: 3, model: MX-64, zero_offset: 0.0, direction: 1, position_limits: [-1.5459, 1.73], velocity_limit: 1.0 }
  - { name: left_arm_joint3, id: 4, model: MX-28, zero_offset: 0.0, direction: 1, position_limits: [-1.6072, 1.6149], velocity_limit: 1.0 }
  - { name: left_arm_joint4, id: 5, model: MX-28, zero_offset: 0.0, direction: 1, position_limits: [-1.8757, 1.4615], velocity_limit: 1.0 }
  - { name: left_arm_joint5, id: 6, model: MX-28, zero_offset: 0.0, direction: 1, position_limits: [-1.5766, 1.5382], velocity_limit: 1.0 }
  - { name: left_arm_joint6, id: 7, model: MX-28, zero_offset: 0.0, direction: 1, position_limits: [-2.5279, 2.5355], velocity_limit: 1.0 }
