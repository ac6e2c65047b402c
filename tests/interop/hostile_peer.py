"""Hostile-input peer: the node forecasts a clean circle on /c1/pose while /h1/pose carries hostile
samples; every message the node publishes is recorded on the wire.

Two phases, each with its own node process (started and stopped by PID):
- `clean`: /c1/pose carries the circle of circle_peer.py (radius 3 m, 0.8 rad/s, 1 cm noise, 50 Hz),
  /h1/pose a benign slow line at 50 Hz in frame `map`;
- `hostile`: the same circle, and on /h1/pose the same line interleaved with hostile samples:
  coordinates of 1e300, NaN, 1 km teleports (and back), stamps 10^6 s ahead and at
  sec = 2147483647, a 64 KB frame_id, and a frame switch (map <-> odom) every 3 s.

Every topic the node publishes (the fixed outputs plus any other the graph lists for it) is read by
a Cyclone DDS reader that keeps the raw CDR bytes (no type definition needed: the serialized size is
what is measured); standard types are then decoded with rclpy's deserializer to check their numbers
and stamps. /c1/predicted_path is scored as in circle_peer.py (end point, paths after 10 s).

Writes JSON to --out: per phase, per topic the message count and largest size, the problems found
(non-finite or implausible numbers, stamps far from the clock), the circle's errors, the node's log
line count (stdout + stderr before its exit summary) and /rosout count, the exit code and summary.
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import time
from dataclasses import dataclass

import rclpy
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import uint8
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import Log
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from circle_peer import HZ, NOISE, truth
from run_interop import stop

NS = 1_000_000_000
NODE = "obstacle_forecaster"
MAX_POSITION = 1e6  # the node's default max_position, m
HORIZON = 2.0  # the node's default horizon, s
DECODE = {
    "nav_msgs/msg/Path": Path,
    "visualization_msgs/msg/MarkerArray": MarkerArray,
    "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray,
    "rcl_interfaces/msg/Log": Log,
}
FIXED = {
    "/c1/predicted_path": "nav_msgs/msg/Path",
    "/h1/predicted_path": "nav_msgs/msg/Path",
    "/c1/forecast": "obstacle_forecaster_msgs/msg/ObstacleForecast",
    "/h1/forecast": "obstacle_forecaster_msgs/msg/ObstacleForecast",
    "/obstacle_forecaster/markers": "visualization_msgs/msg/MarkerArray",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/rosout": "rcl_interfaces/msg/Log",
}


class Raw:
    """One received sample: its serialized bytes (CDR with the encapsulation header)."""

    def __init__(self, data):
        self.data = bytes(data)
        self.sample_info = None


def raw_type(ros_type):
    """A Cyclone DDS type named as ROS 2 names `ros_type` on the wire, keeping raw bytes."""
    pkg, sub, name = ros_type.split("/")

    @dataclass
    class T(IdlStruct, typename=f"{pkg}::{sub}::dds_::{name}_"):
        unused: uint8

        @classmethod
        def deserialize(cls, data, has_header=True, use_version_2=None):
            return Raw(data)

    return T


def stamp_s(st):
    return st.sec + st.nanosec * 1e-9


def bad_point(p):
    v = (p.x, p.y, p.z)
    return not all(math.isfinite(c) and abs(c) <= MAX_POSITION for c in v)


def nan_words(data):
    """Count of 8-byte-aligned words of a CDR body whose float64 reading is NaN or infinite."""
    body = data[4:]
    n = 0
    for i in range(0, len(body) - 7, 8):
        if body[i + 7] & 0x7F == 0x7F and body[i + 6] & 0xF0 == 0xF0:
            n += 1
    return n


class Recorder:
    """Raw readers on the node's output topics; decodes and checks what it can."""

    def __init__(self, dp):
        self.dp = dp
        self.readers = {}
        self.topics = {}
        self.problems = []
        self.circle_errors = []
        self.t0 = None
        self.rosout = []
        self.qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
                       Policy.Durability.Volatile, Policy.History.KeepLast(1000),
                       Policy.DataRepresentation(use_cdrv0_representation=True))

    def add(self, topic, ros_type):
        if topic in self.readers:
            return
        t = Topic(self.dp, "rt" + topic, raw_type(ros_type))
        self.readers[topic] = (DataReader(self.dp, t, qos=self.qos), ros_type)
        self.topics[topic] = {"type": ros_type, "count": 0, "max_bytes": 0, "sizes": []}

    def problem(self, topic, what):
        if len(self.problems) < 50:
            self.problems.append(f"{topic}: {what}")

    def poll(self):
        now = time.time()
        for topic, (reader, ros_type) in self.readers.items():
            for s in reader.take(N=200):
                if not isinstance(s, Raw):
                    continue
                rec = self.topics[topic]
                if ros_type == "rcl_interfaces/msg/Log":
                    m = deserialize_message(s.data, Log)
                    if m.name != NODE:
                        continue  # other nodes' log lines (the peer's own)
                    self.rosout.append({"level": m.level, "len": len(m.msg), "msg": m.msg[:200]})
                rec["count"] += 1
                rec["max_bytes"] = max(rec["max_bytes"], len(s.data))
                if len(rec["sizes"]) < 5:
                    rec["sizes"].append(len(s.data))
                if nan_words(s.data):
                    self.problem(topic, f"{nan_words(s.data)} non-finite float64 words")
                cls = DECODE.get(ros_type)
                if cls is not None and ros_type != "rcl_interfaces/msg/Log":
                    self.check(topic, deserialize_message(s.data, cls), now)

    def check_stamp(self, topic, st, now, ahead):
        t = stamp_s(st)
        if t < now - 60.0 or t > now + ahead:
            self.problem(topic, f"stamp {t:.3f} s, clock {now:.3f} s")

    def check(self, topic, m, now):
        if isinstance(m, Path):
            self.check_stamp(topic, m.header.stamp, now, 5.0)
            for p in m.poses:
                if bad_point(p.pose.position):
                    self.problem(topic, f"position {p.pose.position}")
                self.check_stamp(topic, p.header.stamp, now, HORIZON + 5.0)
            if topic == "/c1/predicted_path" and self.t0 is not None and m.poses:
                last = m.poses[-1]
                ts = stamp_s(last.header.stamp)
                lead = ts - stamp_s(m.header.stamp)
                if ts - self.t0 >= 10.0 + lead:
                    p = last.pose.position
                    self.circle_errors.append(math.dist((p.x, p.y, p.z), truth(ts - self.t0)))
        elif isinstance(m, MarkerArray):
            for mk in m.markers:
                self.check_stamp(topic, mk.header.stamp, now, 5.0)
                if bad_point(mk.pose.position) or any(bad_point(p) for p in mk.points):
                    self.problem(topic, f"marker {mk.ns}/{mk.id} position")
                sc = (mk.scale.x, mk.scale.y, mk.scale.z)
                if not all(math.isfinite(v) and abs(v) <= MAX_POSITION for v in sc):
                    self.problem(topic, f"marker {mk.ns}/{mk.id} scale {sc}")
        elif isinstance(m, DiagnosticArray):
            for st in m.status:
                for kv in st.values:
                    if kv.value.strip().lower() in ("nan", "inf", "-inf", "infinity"):
                        self.problem(topic, f"{st.name}: {kv.key} = {kv.value}")

    def summary(self):
        e = self.circle_errors
        return {
            "topics": self.topics,
            "problems": self.problems,
            "circle_scored": len(e),
            "circle_median_m": statistics.median(e) if e else None,
            "circle_p90_m": sorted(e)[int(0.9 * (len(e) - 1))] if e else None,
            "rosout_count": len(self.rosout),
            "rosout_max_len": max((r["len"] for r in self.rosout), default=0),
            "rosout_warnings": [r["msg"] for r in self.rosout if r["level"] >= 30][:40],
        }


def pose(frame, ns, p):
    m = PoseStamped()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, NS)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = p
    m.pose.orientation.w = 1.0
    return m


def line(t):
    """The benign second obstacle: 0.5 m/s along x, from (10, 0, 1)."""
    return (10.0 + 0.5 * t, 0.0, 1.0)


def hostile(k, t, now_ns):
    """The /h1/pose messages for step k (t s into the phase): the benign sample, and sometimes a
    hostile one before it. Returns a list of (frame, stamp ns, position)."""
    frame = "map" if int(t / 3.0) % 2 == 0 else "odom"
    out = []
    if k % 10 == 3:
        out.append((frame, now_ns, (1e300, -1e300, 1e300)))
    if k % 30 == 7:
        out.append((frame, now_ns, (math.nan, 0.0, 1.0)))
    if k % 25 == 11:
        x, y, z = line(t)
        out.append((frame, now_ns, (x + 1000.0, y, z)))  # 1 km teleport; the next sample is back
    if k % 15 == 5:
        out.append((frame, now_ns + 1_000_000 * NS, line(t)))  # 10^6 s ahead
    if k % 40 == 13:
        out.append((frame, 2147483647 * NS + 999_999_999, line(t)))  # the last Time there is
    if k % 20 == 9:
        out.append(("f" * 65536, now_ns, line(t)))  # 64 KB frame_id
    out.append((frame, now_ns, line(t)))
    return out


def run_phase(name, a, env, seconds):
    log_path = os.path.join(a.work, f"node_{name}.log")
    summary_path = os.path.join(a.work, f"summary_{name}.json")
    log = open(log_path, "w")
    node_p = subprocess.Popen([a.node, "run", "--run-for", str(seconds + 25), "--summary", summary_path,
                               "--ros-args", "-p", "obstacle_topics:=['/c1/pose', '/h1/pose']"],
                              stdout=log, stderr=subprocess.STDOUT, env=env)
    started = time.monotonic()
    result = {}
    dp = DomainParticipant(int(env["ROS_DOMAIN_ID"]))
    rec = Recorder(dp)
    for topic, ty in FIXED.items():
        rec.add(topic, ty)
    try:
        n = rclpy.create_node(f"hostile_peer_{name}")
        c1 = n.create_publisher(PoseStamped, "/c1/pose", 10)
        h1 = n.create_publisher(PoseStamped, "/h1/pose", 100)
        end = time.monotonic() + 20
        while time.monotonic() < end and (c1.get_subscription_count() == 0 or h1.get_subscription_count() == 0):
            rclpy.spin_once(n, timeout_sec=0.05)
        result["matched"] = c1.get_subscription_count() > 0 and h1.get_subscription_count() > 0
        # Any other topic the node publishes is recorded too (once the graph lists the node).
        end = time.monotonic() + 5
        while time.monotonic() < end:
            try:
                for topic, types in n.get_publisher_names_and_types_by_node(NODE, "/"):
                    if topic != "/parameter_events":
                        rec.add(topic, types[0])
                break
            except rclpy.node.NodeNameNonExistentError:
                rclpy.spin_once(n, timeout_sec=0.1)
        result["graph_topics"] = sorted(rec.topics)
        rng = random.Random(5)
        start = time.monotonic()
        next_t = start
        k = 0
        sent_hostile = 0
        while time.monotonic() - start < seconds:
            now_ns = n.get_clock().now().nanoseconds
            if rec.t0 is None:
                rec.t0 = now_ns * 1e-9
            t = now_ns * 1e-9 - rec.t0
            x, y, z = (c + rng.gauss(0.0, NOISE) for c in truth(t))
            c1.publish(pose("map", now_ns, (x, y, z)))
            if name == "hostile":
                msgs = hostile(k, t, now_ns)
                sent_hostile += len(msgs) - 1
            else:
                msgs = [("map", now_ns, line(t))]
            for frame, ns, p in msgs:
                h1.publish(pose(frame, ns, p))
            k += 1
            next_t += 1.0 / HZ
            while True:
                rclpy.spin_once(n, timeout_sec=max(0.0, min(0.005, next_t - time.monotonic())))
                rec.poll()
                if time.monotonic() >= next_t:
                    break
        tail = time.monotonic() + 1.0
        while time.monotonic() < tail:
            rclpy.spin_once(n, timeout_sec=0.02)
            rec.poll()
        result["sent_hostile"] = sent_hostile
        n.destroy_node()
    finally:
        result["node_exit"] = stop(node_p)
        result["node_run_s"] = time.monotonic() - started
        log.close()
    rec.poll()
    result.update(rec.summary())
    with open(log_path, errors="replace") as f:
        lines = f.read().splitlines()
    # The exit summary (pretty JSON from `{` on) is not a log line.
    body = lines[:lines.index("{")] if "{" in lines else lines
    result["log_lines"] = len(body)
    result["log_max_line"] = max((len(x) for x in body), default=0)
    result["log_tail"] = "\n".join(x[:300] for x in body[-30:])
    try:
        with open(summary_path) as f:
            result["summary"] = json.load(f)
    except (OSError, ValueError) as e:
        result["summary"] = {"error": str(e)}
    return result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--node", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seconds", type=float, default=25.0)
    a = ap.parse_args()
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="29")
    env = dict(os.environ)
    rclpy.init()
    out = {}
    try:
        for name in ("clean", "hostile"):
            out[name] = run_phase(name, a, env, a.seconds)
    finally:
        rclpy.shutdown()
        with open(a.out, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
