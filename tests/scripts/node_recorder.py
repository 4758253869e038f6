#!/usr/bin/python3
"""rospy peer for tests/ros_node.rs: records what the controller node publishes and
prints one JSON object per message (and /odom, when published) on stdout (flushed), until SIGINT:
{"t": receive time (s), "topic": name, ...fields}; with sim.launch also the simulator's
/sim/true_error (topic "true_error": p m, r rad) and /sim/clearance (topic
"clearance": d, the robot's true smallest distance to the scene and itself, m).

usage: node_recorder.py NODE_NAME CMD_VEL_TOPIC JOINT [JOINT...]
(per-joint commands on /<JOINT>_velocity_controller/command)."""
import json
import sys

import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64, Float64MultiArray, String


def emit(topic, **fields):
    fields.update(t=rospy.Time.now().to_sec(), topic=topic)
    sys.stdout.write(json.dumps(fields) + "\n")
    sys.stdout.flush()


def main():
    node, cmd_vel, joints = sys.argv[1], sys.argv[2], sys.argv[3:]
    rospy.init_node("wbs_recorder")
    rospy.Subscriber(cmd_vel, Twist, lambda m: emit(
        "cmd_vel", x=m.linear.x, y=m.linear.y, wz=m.angular.z))
    for j in joints:
        topic = "/%s_velocity_controller/command" % j
        rospy.Subscriber(topic, Float64, lambda m, j=j: emit("joint", joint=j, v=m.data))
    rospy.Subscriber(node + "/event_out", String, lambda m: emit("event", data=m.data))
    rospy.Subscriber(node + "/diagnostics", DiagnosticArray, lambda m: emit(
        "diagnostics", stamp=m.header.stamp.to_sec(),
        values={kv.key: kv.value for s in m.status for kv in s.values}))
    rospy.Subscriber("/odom", Odometry, lambda m: emit(
        "odom", stamp=m.header.stamp.to_sec(),
        x=m.pose.pose.position.x, y=m.pose.pose.position.y,
        qz=m.pose.pose.orientation.z, qw=m.pose.pose.orientation.w))
    rospy.Subscriber("/sim/true_error", Float64MultiArray, lambda m: emit(
        "true_error", p=m.data[0], r=m.data[1]))
    rospy.Subscriber("/sim/clearance", Float64, lambda m: emit("clearance", d=m.data))
    emit("ready")
    rospy.spin()


if __name__ == "__main__":
    main()
