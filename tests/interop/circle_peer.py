"""Live accuracy peer: starts the node, publishes a steady circle with sensor noise through rclpy
and scores the node's /c1/predicted_path on the wire against the exact circle.

The circle: radius 3 m, 0.8 rad/s, z = 1 m, Gaussian noise 1 cm per axis (seed 5), 50 Hz, stamped
with the publisher's clock, on /c1/pose (reliable). For every path received after the first 10 s,
the error of its last pose (lead >= 1.9 s) against the circle at that pose's stamp. Writes JSON to
--out: the count, median and 90th percentile of those errors and the median lead. With
--node-cpus (e.g. `0`) the node may use only those CPUs (`sched_setaffinity`). Every process it
starts it stops by PID.
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import time

import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from run_interop import noisy_pose, spin_until, stop

R, W, Z, NOISE, HZ = 3.0, 0.8, 1.0, 0.01, 50.0


def truth(t):
    return (R * math.cos(W * t), R * math.sin(W * t), Z)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--node", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seconds", type=float, default=25.0)
    ap.add_argument("--node-cpus", default=None, help="comma-separated CPUs the node may use")
    a = ap.parse_args()
    cpus = {int(c) for c in a.node_cpus.split(",")} if a.node_cpus else None
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="23")
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="23")
    log = open(os.path.join(a.work, "node.log"), "w")
    node_p = subprocess.Popen([a.node, "run", "--run-for", str(a.seconds + 20), "--ros-args",
                               "-p", "obstacle_topics:=['/c1/pose']"], stdout=log, stderr=subprocess.STDOUT, env=env,
                              preexec_fn=(lambda: os.sched_setaffinity(0, cpus)) if cpus else None)
    result = {}
    try:
        rclpy.init()
        n = rclpy.create_node("circle_peer")
        pub = n.create_publisher(PoseStamped, "/c1/pose", 10)
        t0 = None
        errors, leads = [], []

        def on_path(msg):
            if t0 is None or not msg.poses:
                return
            last = msg.poses[-1]
            ts = last.header.stamp.sec + last.header.stamp.nanosec * 1e-9
            lead = ts - (msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
            if ts - t0 < 10.0 + lead:
                return
            p = last.pose.position
            q = truth(ts - t0)
            errors.append(math.dist((p.x, p.y, p.z), q))
            leads.append(lead)

        n.create_subscription(Path, "/c1/predicted_path", on_path, 10)
        rng = random.Random(5)
        start = time.monotonic()
        next_t = start
        while time.monotonic() - start < a.seconds:
            now_ns = n.get_clock().now().nanoseconds
            if t0 is None:
                t0 = now_ns * 1e-9
            t = now_ns * 1e-9 - t0
            pub.publish(noisy_pose(PoseStamped(), now_ns, truth(t), rng, NOISE))
            next_t += 1.0 / HZ
            spin_until(rclpy, n, next_t)
        result = {
            "paths_scored": len(errors),
            "median_end_error_m": statistics.median(errors) if errors else None,
            "p90_end_error_m": sorted(errors)[int(0.9 * (len(errors) - 1))] if errors else None,
            "median_lead_s": statistics.median(leads) if leads else None,
        }
        n.destroy_node()
        rclpy.shutdown()
    finally:
        result["node_exit"] = stop(node_p)
        log.close()
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
