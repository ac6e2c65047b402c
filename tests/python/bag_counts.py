"""Per-topic message counts and log times of MCAP files, as the Python `mcap` reader sees them.

Usage: python bag_counts.py FILE.mcap [FILE.mcap ...]
Prints JSON {file: {"counts": {topic: n}, "log_times": {topic: [ns, ...]}, "metadata": [name, ...]}}.
Uses make_reader(...).iter_messages(log_time_order=True), i.e. the summary and index when the
file has them, the linear reader otherwise.
"""
import json
import sys

from mcap.reader import make_reader


def main(paths):
    out = {}
    for path in paths:
        with open(path, "rb") as f:
            reader = make_reader(f)
            counts, times = {}, {}
            for _schema, channel, message in reader.iter_messages(log_time_order=True):
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                times.setdefault(channel.topic, []).append(message.log_time)
            names = [m.name for m in reader.iter_metadata()]
        out[path] = {"counts": counts, "log_times": times, "metadata": names}
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1:])
