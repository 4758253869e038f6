#!/usr/bin/python3
"""rospy peer for the end-to-end test: publishes PARENT -> CHILD once on /tf_static
(latched, with tf2_ros.StaticTransformBroadcaster, as static_transform_publisher does)
at x y z and quaternion qx qy qz qw, then spins until SIGINT.

usage: static_goal_tf.py PARENT CHILD X Y Z QX QY QZ QW"""
import sys

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped


def main():
    args = rospy.myargv(sys.argv)
    parent, child = args[1], args[2]
    x, y, z, qx, qy, qz, qw = (float(v) for v in args[3:10])
    rospy.init_node("wbs_static_goal_tf")
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = qx, qy, qz, qw
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform(t)
    rospy.spin()


if __name__ == "__main__":
    main()
