#!/usr/bin/python3
"""rospy peer for tests/ros_faults.rs: publishes broken transforms of CHILD on /tf at
20 Hz until SIGINT, stamped now, one kind for half a second after the other, in a
cycle: a NaN translation, an infinite one, an unnormalised quaternion (norm 2), CHILD
under a second parent (OTHER_PARENT), and BASE under CHILD (a loop: CHILD is below
BASE).

usage: publish_bad_tf.py BASE CHILD OTHER_PARENT"""
import math
import sys

import rospy
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage


def transform(parent, child, x=0.5, qw=1.0):
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x = x
    t.transform.rotation.w = qw
    return t


def main():
    base, child, other = sys.argv[1], sys.argv[2], sys.argv[3]
    rospy.init_node("wbs_bad_tf")
    pub = rospy.Publisher("/tf", TFMessage, queue_size=10)
    rate = rospy.Rate(20.0)
    kinds = (lambda: transform(base, child, x=math.nan),
             lambda: transform(base, child, x=math.inf),
             lambda: transform(base, child, qw=2.0),
             lambda: transform(other, child),
             lambda: transform(child, base))
    k = 0
    while not rospy.is_shutdown():
        pub.publish(TFMessage([kinds[(k // 10) % len(kinds)]()]))
        k += 1
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
