"""Decodes a replay output bag with the independent `mcap` + `mcap-ros2-support` readers.

Usage: decode_replay.py FILE.mcap
Prints one JSON object: message count per topic, number of non-finite floats found anywhere in
any decoded message, and per forecast topic the checks on its shape (stamps/poses/covariance
lengths) and its status texts.
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def floats(obj, depth=0):
    """Yields every float inside a decoded message (recursively)."""
    if depth > 20:
        return
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, (list, tuple)):
        for x in obj:
            yield from floats(x, depth + 1)
    elif hasattr(obj, "__slots__") or hasattr(obj, "__dict__"):
        names = getattr(obj, "__slots__", None) or list(vars(obj).keys())
        for n in names:
            yield from floats(getattr(obj, n, None), depth + 1)


def main():
    counts = {}
    non_finite = 0
    shapes_ok = True
    statuses = {}
    path_lengths = set()
    with open(sys.argv[1], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            non_finite += sum(1 for v in floats(msg) if not math.isfinite(v))
            if schema.name == "obstacle_forecaster_msgs/msg/ObstacleForecast":
                n = len(msg.poses)
                if msg.status_text != "stale":
                    shapes_ok &= n > 0 and len(msg.stamps) == n and len(msg.position_covariance) == 9 * n
                    shapes_ok &= len(msg.band50_radius) == n and len(msg.band90_radius) == n
                statuses[msg.status_text] = statuses.get(msg.status_text, 0) + 1
            if schema.name == "nav_msgs/msg/Path":
                path_lengths.add(len(msg.poses))
                stamps = [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in msg.poses]
                head = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                shapes_ok &= all(b > a for a, b in zip([head] + stamps, stamps))
                shapes_ok &= all(p.header.frame_id == msg.header.frame_id for p in msg.poses)
    print(json.dumps({"counts": counts, "non_finite": non_finite, "shapes_ok": bool(shapes_ok),
                      "statuses": statuses, "path_lengths": sorted(path_lengths)}))


if __name__ == "__main__":
    main()
