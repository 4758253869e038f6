#!/usr/bin/python3
"""Writes the seed bags of the bag-reader fuzz target (tests/fuzz_bag.rs) from
tests/fixtures/bags/front.bag, with Debian's python3-rosbag: the first messages of
each input topic and of the node's diagnostics, in 2 KiB chunks (several chunks,
index and chunk-info records), once per chunk codec:
  tests/fixtures/bags/fuzz_seed_{none,lz4,bz2}.bag
Usage: make_fuzz_seed_bags.py   (run from anywhere; rerun only to change the seeds)"""
import os

import rosbag

here = os.path.dirname(os.path.abspath(__file__))
bags = os.path.join(here, "..", "fixtures", "bags")
keep = {
    "/joint_states": 4,
    "/tf": 4,
    "/tf_static": 1,
    "/whole_body_servo/event_in": 1,
    "/whole_body_servo/diagnostics": 1,
    "/cmd_vel": 2,
}
messages, counts = [], {}
with rosbag.Bag(os.path.join(bags, "front.bag")) as src:
    for topic, msg, t in src.read_messages():
        if counts.get(topic, 0) < keep.get(topic, 0):
            counts[topic] = counts.get(topic, 0) + 1
            messages.append((topic, msg, t))
for codec in ["none", "lz4", "bz2"]:
    path = os.path.join(bags, "fuzz_seed_%s.bag" % codec)
    with rosbag.Bag(path, "w", compression=codec, chunk_threshold=2048) as out:
        for topic, msg, t in messages:
            out.write(topic, msg, t)
    print(path, os.path.getsize(path))
