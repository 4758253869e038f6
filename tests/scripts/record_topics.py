#!/usr/bin/python3
"""rospy peer for the Dynamixel node tests: subscribes to the topics given as
TOPIC:TYPE arguments (TYPE JointState or String) and prints every message as one JSON
line {"topic", "received" (wall time, s), fields...} on stdout until SIGINT.
The node name is taken from __name:= (default wbs_recorder)."""
import json
import sys
import time

import rospy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

TYPES = {"JointState": JointState, "String": String}


def emit(topic, fields):
    fields["topic"] = topic
    fields["received"] = time.time()
    sys.stdout.write(json.dumps(fields) + "\n")
    sys.stdout.flush()


def on_joint_state(topic):
    def callback(msg):
        emit(topic, {
            "stamp": msg.header.stamp.to_sec(),
            "name": list(msg.name),
            "position": list(msg.position),
            "velocity": list(msg.velocity),
            "effort": list(msg.effort),
        })
    return callback


def on_string(topic):
    return lambda msg: emit(topic, {"data": msg.data})


def main():
    rospy.init_node("wbs_recorder")
    subscribers = []
    for spec in rospy.myargv(sys.argv)[1:]:
        topic, kind = spec.rsplit(":", 1)
        handler = on_joint_state(topic) if kind == "JointState" else on_string(topic)
        subscribers.append(rospy.Subscriber(topic, TYPES[kind], handler, queue_size=100))
    rospy.spin()


if __name__ == "__main__":
    main()
