"""Reads a kilobots bag as ROS 2 tools do, with two third-party readers,
using only the message definitions stored in the file:

- rosbags' AnyReader on the rosbag2 folder (metadata.yaml + .mcap);
- mcap-ros2-support's read_ros2_messages on the .mcap file.

Decodes every message of every topic with both and prints a JSON summary:
per topic, the count each reader decoded and the count metadata.yaml states,
and each topic's offered QoS as rosbags reads it from metadata.yaml and as
the MCAP channel metadata holds it (parsed with PyYAML), with the
`rosbag2` metadata record's ROS_DISTRO.
Exits non-zero if a reader fails or a count differs.

    python3 tests/read_bag.py results/exp1a/bag
"""
import json
import sys
from collections import Counter
from pathlib import Path

import yaml
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader


def qos_of(profiles):
    """(history, depth, reliability, durability) of each profile, as names."""
    def name(v):
        return v.name.lower() if hasattr(v, "name") else str(v)
    out = []
    for q in profiles:
        if isinstance(q, dict):
            out.append([q["history"], q["depth"], q["reliability"], q["durability"]])
        else:
            out.append([name(q.history), q.depth, name(q.reliability), name(q.durability)])
    return out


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

    qos_metadata = {}
    hashes = {t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"] for t in meta["topics_with_message_count"]}
    with Reader(bag) as reader:
        for c in reader.connections:
            qos_metadata[c.topic] = qos_of(c.ext.offered_qos_profiles)
    qos_channels = {}
    channel_hashes = {}
    distro = None
    with open(bag / "bag_0.mcap", "rb") as f:
        summary_section = make_reader(f).get_summary()
        for c in summary_section.channels.values():
            qos_channels[c.topic] = qos_of(yaml.safe_load(c.metadata.get("offered_qos_profiles", "[]")) or [])
            channel_hashes[c.topic] = c.metadata.get("topic_type_hash")
        f.seek(0)
        for record in make_reader(f).iter_metadata():
            if record.name == "rosbag2":
                distro = record.metadata.get("ROS_DISTRO")

    summary = {
        "hashes": hashes,
        "channel_hashes": channel_hashes,
        "qos_metadata": qos_metadata,
        "qos_channels": qos_channels,
        "ros_distro": distro,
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
