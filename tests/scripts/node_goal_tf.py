#!/usr/bin/python3
"""rospy peer for tests/ros_node.rs: publishes PARENT -> CHILD on /tf at RATE Hz,
stamped now, at x y z and quaternion qx qy qz qw, until SIGINT.

usage: node_goal_tf.py PARENT CHILD X Y Z QX QY QZ QW [RATE]"""
import sys

import rospy
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage


def main():
    parent, child = sys.argv[1], sys.argv[2]
    x, y, z, qx, qy, qz, qw = (float(v) for v in sys.argv[3:10])
    rate_hz = float(sys.argv[10]) if len(sys.argv) > 10 else 20.0
    rospy.init_node("wbs_goal_tf")
    pub = rospy.Publisher("/tf", TFMessage, queue_size=10)
    rate = rospy.Rate(rate_hz)
    while not rospy.is_shutdown():
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = qx, qy, qz, qw
        pub.publish(TFMessage([t]))
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
