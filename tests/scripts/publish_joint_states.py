#!/usr/bin/python3
"""rospy peer for tests/ros_smoke.rs: publishes a partial sensor_msgs/JointState
(only `head_pan_joint`, position 0.3, velocity 0.0) on /joint_states at 10 Hz until
SIGINT, as a second publisher beside rostopic pub."""
import rospy
from sensor_msgs.msg import JointState


def main():
    rospy.init_node("wbs_head_joint_states")
    pub = rospy.Publisher("/joint_states", JointState, queue_size=10)
    rate = rospy.Rate(10)
    while not rospy.is_shutdown():
        msg = JointState()
        msg.header.stamp = rospy.Time.now()
        msg.name = ["head_pan_joint"]
        msg.position = [0.3]
        msg.velocity = [0.0]
        pub.publish(msg)
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
