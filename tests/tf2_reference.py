#!/usr/bin/python3
"""Reference answers from Debian's tf2 (python3-tf2-ros) for tests/tf_parity.rs.

Usage: /usr/bin/python3 tests/tf2_reference.py IN.json OUT.json

IN:  {"scenarios": [{"cache_secs": float,
                     "transforms": [{"parent", "child", "stamp_nanos", "static",
                                     "t": [x, y, z], "q": [x, y, z, w]}, ...],
                     "queries": [{"target", "source", "time_nanos"}, ...]}, ...]}
OUT: {"scenarios": [{"answers": [answer, ...]}, ...]} where an answer is
     {"ok": true, "t": [...], "q": [...], "stamp_nanos": int} or
     {"ok": false, "error": "<tf2 exception class>", "message": str,
      "requested_nanos": int, "available_nanos": int}  (the last two for extrapolation)

Transforms are inserted in the given order into a fresh tf2.BufferCore per scenario,
then the queries run lookup_transform_core. BufferCore is the C++ tf2 core that
tf2_ros.Buffer (python3-tf2-ros) subclasses and whose lookup_transform ends in
lookup_transform_core; tf2_ros.Buffer itself needs a running master (it registers a
service at construction), which this offline comparison does not need.
"""
import json
import re
import sys

import rospy
import tf2_py as tf2
from geometry_msgs.msg import TransformStamped

EXTRAPOLATION_PATTERNS = [
    re.compile(r"Requested time ([0-9]+\.[0-9]+) but the (?:latest|earliest) data is at time ([0-9]+\.[0-9]+)"),
    re.compile(r"extrapolation at time ([0-9]+\.[0-9]+), but only time ([0-9]+\.[0-9]+) is in the buffer"),
]


def to_time(nanos):
    secs, nsecs = divmod(int(nanos), 1_000_000_000)
    return rospy.Time(secs, nsecs)


def decimal_to_nanos(text):
    whole, frac = text.split(".")
    return int(whole) * 1_000_000_000 + int((frac + "000000000")[:9])


def message_of(entry):
    msg = TransformStamped()
    msg.header.frame_id = entry["parent"]
    msg.child_frame_id = entry["child"]
    msg.header.stamp = to_time(entry["stamp_nanos"])
    (msg.transform.translation.x, msg.transform.translation.y,
     msg.transform.translation.z) = entry["t"]
    (msg.transform.rotation.x, msg.transform.rotation.y,
     msg.transform.rotation.z, msg.transform.rotation.w) = entry["q"]
    return msg


def answer(buffer, query):
    try:
        result = buffer.lookup_transform_core(query["target"], query["source"],
                                              to_time(query["time_nanos"]))
    except (tf2.LookupException, tf2.ConnectivityException, tf2.ExtrapolationException,
            tf2.InvalidArgumentException) as error:
        out = {"ok": False, "error": type(error).__name__, "message": str(error)}
        for pattern in EXTRAPOLATION_PATTERNS:
            match = pattern.search(str(error))
            if match:
                out["requested_nanos"] = decimal_to_nanos(match.group(1))
                out["available_nanos"] = decimal_to_nanos(match.group(2))
                break
        return out
    t = result.transform.translation
    q = result.transform.rotation
    return {"ok": True, "t": [t.x, t.y, t.z], "q": [q.x, q.y, q.z, q.w],
            "stamp_nanos": result.header.stamp.to_nsec()}


def run(scenario):
    buffer = tf2.BufferCore(rospy.Duration.from_sec(scenario["cache_secs"]))
    for entry in scenario["transforms"]:
        if entry["static"]:
            buffer.set_transform_static(message_of(entry), "tf_parity")
        else:
            buffer.set_transform(message_of(entry), "tf_parity")
    return {"answers": [answer(buffer, q) for q in scenario["queries"]]}


def main():
    with open(sys.argv[1]) as f:
        request = json.load(f)
    reply = {"scenarios": [run(s) for s in request["scenarios"]]}
    with open(sys.argv[2], "w") as f:
        json.dump(reply, f)


if __name__ == "__main__":
    main()
