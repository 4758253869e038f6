#!/usr/bin/env python3
"""Writes a longer bag by repeating a recorded one back to back (Debian's rosbag
module; run with /usr/bin/python3): tile_bag.py IN OUT SECONDS.

Each repetition is shifted in record time (and in header / transform stamps) by the
input's span; /tf_static is kept from the first repetition only. The benchmark of
`whole_body_servo replay` uses it to time a 60 s bag from a 6 s fixture.
"""
import sys

import rosbag
import rospy


def shift_stamps(msg, offset):
    header = getattr(msg, "header", None)
    if header is not None:
        header.stamp += offset
    for t in getattr(msg, "transforms", []):
        t.header.stamp += offset


def main():
    src, dst, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    with rosbag.Bag(src) as bag:
        start, end = bag.get_start_time(), bag.get_end_time()
        span = end - start + 0.05
        messages = list(bag.read_messages())
    repeats = int(seconds // span) + 1
    with rosbag.Bag(dst, "w") as out:
        for k in range(repeats):
            offset = rospy.Duration.from_sec(k * span)
            for topic, msg, t in messages:
                if k > 0 and topic == "/tf_static":
                    continue
                if t.to_sec() - start + k * span > seconds:
                    continue
                shift_stamps(msg, offset)
                out.write(topic, msg, t + offset)
                shift_stamps(msg, -offset)


if __name__ == "__main__":
    main()
