"""Decodes a replay output bag with the independent `mcap` + `mcap-ros2-support` readers.

Usage: decode_replay.py FILE.mcap
Prints one JSON object: message count per topic, number of non-finite floats found anywhere in
any decoded message, whether every forecast (on /<id>/forecast and inside the ~/forecasts arrays)
has a consistent shape (steps one time_step apart after header.stamp, never-zero covariances,
hypotheses with one position per step and weights summing to 1), whether every array holds each
obstacle at most once and only forecasts also published on /<id>/forecast, and the status texts.
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

FORECAST = "obstacle_forecaster_msgs/msg/ObstacleForecast"
ARRAY = "obstacle_forecaster_msgs/msg/ObstacleForecastArray"
DEBUG = "obstacle_forecaster_msgs/msg/ForecastDebug"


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


def ns(t):
    return t.sec * 10**9 + t.nanosec


def forecast_ok(m):
    """True when one ObstacleForecast has a consistent shape."""
    ok = len(m.state_covariance) == 36 and all(m.state_covariance[7 * i] > 0 for i in range(6))
    ok &= m.radius >= 0
    n = len(m.steps)
    if m.status_text in ("stale", "insufficient_data"):
        return ok and n == 0 and not m.hypotheses
    ok &= n > 0
    prev, step = ns(m.header.stamp), ns(m.time_step)
    for s in m.steps:
        ok &= abs(ns(s.stamp) - prev - step) <= 1000
        prev = ns(s.stamp)
        ok &= len(s.position_covariance) == 9 and all(s.position_covariance[4 * i] > 0 for i in range(3))
        ok &= s.band90_radius >= s.band50_radius >= 0
    ok &= len(m.hypotheses) <= 5 and len(m.hypotheses) != 1  # MAX_HYPOTHESES
    if m.hypotheses:
        ok &= abs(sum(h.weight for h in m.hypotheses) - 1) < 1e-9
        ok &= all(len(h.positions) == n for h in m.hypotheses)
    return ok


def main():
    counts = {}
    non_finite = 0
    shapes_ok = True
    statuses = {}
    path_lengths = set()
    published = set()
    in_arrays = []
    arrays_unique = True
    with_hypotheses = 0
    debug_ids = set()
    with open(sys.argv[1], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            non_finite += sum(1 for v in floats(msg) if not math.isfinite(v))
            if schema.name == FORECAST:
                shapes_ok &= forecast_ok(msg)
                statuses[msg.status_text] = statuses.get(msg.status_text, 0) + 1
                published.add((msg.obstacle_id, ns(msg.header.stamp), len(msg.steps)))
                with_hypotheses += bool(msg.hypotheses)
            if schema.name == ARRAY:
                ids = [x.obstacle_id for x in msg.forecasts]
                arrays_unique &= len(ids) == len(set(ids)) and len(ids) > 0
                for x in msg.forecasts:
                    shapes_ok &= forecast_ok(x)
                    in_arrays.append((x.obstacle_id, ns(x.header.stamp), len(x.steps)))
            if schema.name == DEBUG:
                debug_ids.add(msg.obstacle_id)
                shapes_ok &= 0 <= msg.model_weight <= 1 and msg.fit_time >= 0
            if schema.name == "nav_msgs/msg/Path":
                path_lengths.add(len(msg.poses))
                stamps = [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in msg.poses]
                head = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                shapes_ok &= all(b > a for a, b in zip([head] + stamps, stamps))
                shapes_ok &= all(p.header.frame_id == msg.header.frame_id for p in msg.poses)
    print(json.dumps({"counts": counts, "non_finite": non_finite, "shapes_ok": bool(shapes_ok),
                      "statuses": statuses, "path_lengths": sorted(path_lengths),
                      "array_forecasts": len(in_arrays), "arrays_unique": bool(arrays_unique),
                      "arrays_match": all(k in published for k in in_arrays),
                      "with_hypotheses": with_hypotheses, "debug_ids": sorted(debug_ids)}))


if __name__ == "__main__":
    main()
