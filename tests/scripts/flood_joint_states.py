#!/usr/bin/python3
"""rospy peer for tests/ros_faults.rs: floods /joint_states at RATE Hz (default 1000)
with the joints NAME=POSITION given, stamped now, until SIGINT. Prints the number of
messages sent every second ({"sent": N}) so the test can check the flood rate.

usage: flood_joint_states.py RATE NAME=POSITION [NAME=POSITION...]"""
import json
import sys
import time

import rospy
from sensor_msgs.msg import JointState


def main():
    rate_hz = float(sys.argv[1])
    pairs = [a.split("=") for a in sys.argv[2:]]
    names = [n for n, _ in pairs]
    positions = [float(p) for _, p in pairs]
    rospy.init_node("wbs_flood", anonymous=True)
    pub = rospy.Publisher("/joint_states", JointState, queue_size=1)
    period = 1.0 / rate_hz
    sent, last_report, next_t = 0, time.monotonic(), time.monotonic()
    while not rospy.is_shutdown():
        msg = JointState(name=names, position=positions)
        msg.header.stamp = rospy.Time.now()
        pub.publish(msg)
        sent += 1
        now = time.monotonic()
        if now - last_report >= 1.0:
            sys.stdout.write(json.dumps({"sent": sent}) + "\n")
            sys.stdout.flush()
            last_report = now
        next_t += period
        delay = next_t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        else:
            next_t = time.monotonic()


if __name__ == "__main__":
    main()
