"""Positions in pose-carrying messages, decoded by mcap-ros2-support from the embedded schemas.

Usage: python bag_poses.py FILE.mcap
Prints JSON {topic_or_child_frame: [[stamp_ns, x_bits, y_bits, z_bits, frame_id], ...]} in
log-time order; floats as IEEE-754 bit patterns so the comparison is exact. For TFMessage topics
each transform is keyed by its child_frame_id.
"""
import json
import struct
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

POSE_TYPES = {
    "geometry_msgs/msg/PoseStamped": lambda m: m.pose.position,
    "geometry_msgs/msg/PoseWithCovarianceStamped": lambda m: m.pose.pose.position,
    "geometry_msgs/msg/PointStamped": lambda m: m.point,
    "nav_msgs/msg/Odometry": lambda m: m.pose.pose.position,
}


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def row(header, p):
    return [header.stamp.sec * 1_000_000_000 + header.stamp.nanosec, bits(p.x), bits(p.y), bits(p.z), header.frame_id]


def main(path):
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = [c.topic for c in reader.get_summary().channels.values()
                  if reader.get_summary().schemas[c.schema_id].name in POSE_TYPES
                  or reader.get_summary().schemas[c.schema_id].name == "tf2_msgs/msg/TFMessage"]
        for schema, channel, _message, msg in reader.iter_decoded_messages(topics=topics, log_time_order=True):
            if schema.name == "tf2_msgs/msg/TFMessage":
                for t in msg.transforms:
                    out.setdefault(t.child_frame_id, []).append(row(t.header, t.transform.translation))
            else:
                out.setdefault(channel.topic, []).append(row(msg.header, POSE_TYPES[schema.name](msg)))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
