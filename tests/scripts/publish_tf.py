#!/usr/bin/python3
"""rospy peer for tests/ros_smoke.rs: publishes odom -> base_link on /tf (20 Hz, stamped
now, x growing 0.01 m per message, yaw 0.5 rad) and base_link -> camera once on
/tf_static (latched, as tf2_ros.StaticTransformBroadcaster does). Runs until SIGINT."""
import math

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage


def transform(parent, child, stamp, xyz, yaw):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
    t.transform.rotation.z = math.sin(yaw / 2)
    t.transform.rotation.w = math.cos(yaw / 2)
    return t


def main():
    rospy.init_node("wbs_tf_publisher")
    static = tf2_ros.StaticTransformBroadcaster()
    static.sendTransform(transform("base_link", "camera", rospy.Time.now(), (0.1, 0.0, 1.2), -0.25))
    pub = rospy.Publisher("/tf", TFMessage, queue_size=10)
    rate = rospy.Rate(20)
    k = 0
    while not rospy.is_shutdown():
        pub.publish(TFMessage([transform("odom", "base_link", rospy.Time.now(), (1.0 + 0.01 * k, 2.0, 0.0), 0.5)]))
        k += 1
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
