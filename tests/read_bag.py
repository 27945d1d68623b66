"""Reads a kilobots bag as ROS 2 tools do, with two third-party readers,
using only the message definitions stored in the file:

- rosbags' AnyReader on the rosbag2 folder (metadata.yaml + .mcap);
- mcap-ros2-support's read_ros2_messages on the .mcap file.

Decodes every message of every topic with both and prints a JSON summary:
per topic, the count each reader decoded and the count metadata.yaml states.
Exits non-zero if a reader fails or a count differs.

    python3 tests/read_bag.py results/exp1a/bag
"""
import json
import sys
from collections import Counter
from pathlib import Path

import yaml
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader


def main(bag_dir: str) -> int:
    bag = Path(bag_dir)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    stated = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}

    rosbags_counts = Counter()
    sample = {}
    with AnyReader([bag]) as reader:
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            rosbags_counts[conn.topic] += 1
            if conn.topic not in sample:
                sample[conn.topic] = type(msg).__name__

    mcap_counts = Counter()
    light_ticks = []
    for m in read_ros2_messages(str(bag / "bag_0.mcap")):
        mcap_counts[m.channel.topic] += 1
        if m.channel.topic == "/kilobot_0/light":
            light_ticks.append(m.ros_msg.tick)

    summary = {
        "stated": stated,
        "rosbags": dict(rosbags_counts),
        "mcap_ros2": dict(mcap_counts),
        "types": sample,
        "light_ticks_increasing": light_ticks == sorted(light_ticks),
    }
    print(json.dumps(summary, sort_keys=True))
    ok = stated == dict(rosbags_counts) == dict(mcap_counts) and summary["light_ticks_increasing"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
