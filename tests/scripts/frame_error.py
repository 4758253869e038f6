#!/usr/bin/python3
"""rospy judge for tests/ros_position_outputs.rs and tests/ros_launch.rs: the distance
between two tf frames, looked up by tf2 (what robot_state_publisher makes of the joint
states, independent of the controller), at 10 Hz until SIGINT. Prints one JSON object
per line on stdout (flushed): {"topic": "ready"}, then
{"topic": "error", "t": s, "p": position distance (m), "r": rotation angle (rad)}.

usage: frame_error.py BASE FRAME_A FRAME_B"""
import json
import math
import sys

import rospy
import tf2_ros


def main():
    base, a, b = rospy.myargv()[1:4]
    rospy.init_node("wbs_frame_error")
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer)
    sys.stdout.write(json.dumps({"topic": "ready"}) + "\n")
    sys.stdout.flush()
    rate = rospy.Rate(10)
    while not rospy.is_shutdown():
        try:
            ta = buffer.lookup_transform(base, a, rospy.Time(0)).transform
            tb = buffer.lookup_transform(base, b, rospy.Time(0)).transform
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException,
                tf2_ros.ExtrapolationException):
            ta = tb = None
        if ta is not None:
            pa, pb = ta.translation, tb.translation
            p = math.sqrt((pa.x - pb.x) ** 2 + (pa.y - pb.y) ** 2 + (pa.z - pb.z) ** 2)
            qa, qb = ta.rotation, tb.rotation
            dot = abs(qa.x * qb.x + qa.y * qb.y + qa.z * qb.z + qa.w * qb.w)
            r = 2.0 * math.acos(min(1.0, dot))
            sys.stdout.write(json.dumps(
                {"topic": "error", "t": rospy.get_time(), "p": p, "r": r}) + "\n")
            sys.stdout.flush()
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
