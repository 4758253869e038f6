#!/usr/bin/python3
"""rospy stand-in for a ros_control position controller and the arm behind it, for
tests/ros_position_outputs.rs and tests/ros_launch.rs.

MODE trajectory: a JointTrajectoryController. Subscribes trajectory_msgs/JointTrajectory
on TOPIC; a message with points moves the desired state linearly from where it is to
the last point's positions, reached time_from_start after the header stamp (zero:
reception, as ros_controllers does); an empty message holds the arm's actual position
(as ros_controllers' setHoldPosition). MODE group: a JointGroupPositionController: each
std_msgs/Float64MultiArray on TOPIC is the desired state at once.

The arm's joints follow the desired state with a first-order lag (TAU s) and the URDF's
velocity limits; they are published on /joint_states at 100 Hz, stamped now. Continuous
joints are reported in (-pi, pi] and a command for one is taken on the turn nearest the
desired state (as ros_controllers' angle wrap-around).

Prints one JSON object per line on stdout (flushed):
  {"topic": "ready"}
  {"topic": "command", "t", "points", "positions", "velocities", "time_from_start"}
  {"topic": "state", "t", "q", "excess", "bad"} at 10 Hz: the actual positions, the
      largest excursion of a commanded or actual position beyond its URDF limits (rad or
      m; <= 0: none), and the messages that broke the interface so far, each with why
      (trajectory: a non-zero stamp, joint_names not JOINTS in order, more than one
      point, positions or velocities not one per joint, time_from_start <= 0; group: not
      one value per joint; any: a non-finite value).

usage: position_controller_standin.py MODE TOPIC URDF TAU JOINT=START [JOINT=START ...]"""
import json
import math
import sys
import threading
import xml.etree.ElementTree as ET

import rospy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory


def emit(**fields):
    sys.stdout.write(json.dumps(fields) + "\n")
    sys.stdout.flush()


def urdf_joints(path):
    """name -> (type, lower, upper, velocity) of the URDF's joints."""
    out = {}
    for j in ET.parse(path).getroot().findall("joint"):
        limit = j.find("limit")
        get = lambda k, d: float(limit.get(k, d)) if limit is not None else d
        out[j.get("name")] = (j.get("type"), get("lower", 0.0), get("upper", 0.0),
                              get("velocity", 1.0))
    return out


def wrap(q):
    w = math.fmod(q, 2 * math.pi)
    if w > math.pi:
        w -= 2 * math.pi
    elif w <= -math.pi:
        w += 2 * math.pi
    return w


class Arm:
    def __init__(self, names, start, info, tau):
        self.names = names
        self.n = len(names)
        self.kind = [info[j][0] for j in names]
        self.limits = [(info[j][1], info[j][2]) for j in names]
        self.speed = [info[j][3] if info[j][3] > 0 else 1.0 for j in names]
        self.tau = tau
        self.actual = list(start)
        self.desired = list(start)
        self.seg = (list(start), list(start), 0.0, 1.0)  # from, to, t0, duration
        self.excess = -math.inf
        self.bad = []
        self.lock = threading.Lock()
        self.check(start)

    def check(self, q):
        for i, v in enumerate(q):
            if self.kind[i] in ("revolute", "prismatic"):
                lo, hi = self.limits[i]
                self.excess = max(self.excess, lo - v, v - hi)

    def nearest_turn(self, q):
        out = []
        for i, v in enumerate(q):
            if self.kind[i] == "continuous":
                v -= 2 * math.pi * round((v - self.desired[i]) / (2 * math.pi))
            out.append(v)
        return out

    def on_trajectory(self, msg):
        now = rospy.get_time()
        with self.lock:
            why = []
            if msg.header.stamp.to_sec() != 0.0:
                why.append("stamp %r is not zero" % msg.header.stamp.to_sec())
            if list(msg.joint_names) != self.names:
                why.append("joint_names %r" % list(msg.joint_names))
            if len(msg.points) > 1:
                why.append("%d points" % len(msg.points))
            if not msg.points:
                emit(topic="command", t=now, points=0)
                self.seg = (list(self.actual), list(self.actual), now, 1.0)
            else:
                p = msg.points[-1]
                tfs = p.time_from_start.to_sec()
                if len(p.positions) != self.n or len(p.velocities) != self.n:
                    why.append("%d positions, %d velocities" % (len(p.positions), len(p.velocities)))
                if tfs <= 0.0:
                    why.append("time_from_start %r" % tfs)
                values = list(p.positions) + list(p.velocities)
                if not all(math.isfinite(v) for v in values):
                    why.append("non-finite values")
                emit(topic="command", t=now, points=len(msg.points), positions=list(p.positions),
                     velocities=list(p.velocities), time_from_start=tfs)
                if len(p.positions) == self.n and tfs > 0.0 and not why:
                    self.check(p.positions)
                    self.seg = (list(self.desired), self.nearest_turn(p.positions), now, tfs)
            if why:
                self.bad.append("; ".join(why))

    def on_group(self, msg):
        now = rospy.get_time()
        with self.lock:
            emit(topic="command", t=now, positions=list(msg.data))
            if len(msg.data) != self.n or not all(math.isfinite(v) for v in msg.data):
                self.bad.append("group command %r" % list(msg.data))
                return
            self.check(msg.data)
            q = self.nearest_turn(msg.data)
            self.seg = (q, q, now, 1.0)

    def step(self, now, h):
        with self.lock:
            start, goal, t0, duration = self.seg
            s = min(max((now - t0) / duration, 0.0), 1.0)
            alpha = 1.0 - math.exp(-h / self.tau)
            for i in range(self.n):
                self.desired[i] = start[i] + s * (goal[i] - start[i])
                step = (self.desired[i] - self.actual[i]) * alpha
                limit = self.speed[i] * h
                self.actual[i] += min(max(step, -limit), limit)
            self.check(self.actual)
            return [wrap(q) if self.kind[i] == "continuous" else q
                    for i, q in enumerate(self.actual)]


def main():
    argv = rospy.myargv()
    mode, topic, urdf, tau = argv[1], argv[2], argv[3], float(argv[4])
    pairs = [a.split("=") for a in argv[5:]]
    names = [p[0] for p in pairs]
    start = [float(p[1]) for p in pairs]
    rospy.init_node("wbs_position_controller")
    arm = Arm(names, start, urdf_joints(urdf), tau)
    if mode == "trajectory":
        rospy.Subscriber(topic, JointTrajectory, arm.on_trajectory, queue_size=10)
    else:
        rospy.Subscriber(topic, Float64MultiArray, arm.on_group, queue_size=10)
    pub = rospy.Publisher("/joint_states", JointState, queue_size=10)
    emit(topic="ready")
    rate = rospy.Rate(100)
    last = rospy.get_time()
    k = 0
    while not rospy.is_shutdown():
        now = rospy.get_time()
        reported = arm.step(now, max(now - last, 0.0))
        last = now
        msg = JointState()
        msg.header.stamp = rospy.Time.now()
        msg.name = names
        msg.position = reported
        pub.publish(msg)
        k += 1
        if k % 10 == 0:
            with arm.lock:
                excess = arm.excess if math.isfinite(arm.excess) else None
                emit(topic="state", t=now, q=list(arm.actual), excess=excess, bad=list(arm.bad))
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
