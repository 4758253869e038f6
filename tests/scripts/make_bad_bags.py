#!/usr/bin/python3
"""Writes bags that a replay must refuse, with Debian's python3-rosbag:
  no_inputs.bag   only /chatter (std_msgs/String): no /joint_states, no tf
  wrong_type.bag  /joint_states carries std_msgs/String; /tf is a valid TFMessage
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
print("ok")
