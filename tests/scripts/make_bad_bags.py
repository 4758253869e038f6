#!/usr/bin/python3
"""Writes bags that a replay must refuse or treat with care, with Debian's
python3-rosbag:
  no_inputs.bag   only /chatter (std_msgs/String): no /joint_states, no tf
  wrong_type.bag  /joint_states carries std_msgs/String; /tf is a valid TFMessage
  outlier.bag     tests/fixtures/bags/front.bag plus two outliers: its first
                  /joint_states message again at record time 0 (as under
                  /use_sim_time before /clock arrived) and its last /tf message again
                  an hour after the end
Usage: make_bad_bags.py OUTDIR"""
import os
import sys

import rosbag
import rospy
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

out = sys.argv[1]
t = rospy.Time(1700000000, 0)
with rosbag.Bag(os.path.join(out, "no_inputs.bag"), "w") as bag:
    bag.write("/chatter", String(data="hello"), t)
with rosbag.Bag(os.path.join(out, "wrong_type.bag"), "w") as bag:
    bag.write("/joint_states", String(data="not a joint state"), t)
    bag.write("/tf", TFMessage(), t)

front = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "bags", "front.bag")
with rosbag.Bag(front) as src, rosbag.Bag(os.path.join(out, "outlier.bag"), "w") as bag:
    first_joint_states, last_tf, end = None, None, None
    for topic, msg, stamp in src.read_messages():
        bag.write(topic, msg, stamp)
        if topic == "/joint_states" and first_joint_states is None:
            first_joint_states = msg
        if topic == "/tf":
            last_tf = msg
        end = stamp
    bag.write("/joint_states", first_joint_states, rospy.Time(0, 0))
    bag.write("/tf", last_tf, end + rospy.Duration(3600))
print("ok")
