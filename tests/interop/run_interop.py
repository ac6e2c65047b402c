"""Runs the live interop test inside a loopback-only network namespace (started by
tests/node_interop.rs as `unshare -n bash -c 'ip link set lo up; exec python run_interop.py ...'`).

Starts the node, the Cyclone DDS forecast peer and the rclpy UAV peer; every process it starts it
stops by its PID (SIGTERM, then SIGKILL after a grace period). Writes one JSON object to --out with
each peer's observations, the node's exit code, its exit summary and the tail of its log.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import time


def stop(p, grace=10.0):
    """Stops one process by PID; returns its exit code (None if it had to be killed)."""
    if p.poll() is not None:
        return p.returncode
    os.kill(p.pid, signal.SIGTERM)
    try:
        return p.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        return None


def noisy_pose(msg, now_ns, xyz, rng, noise, frame="map"):
    """Fills a geometry_msgs/PoseStamped `msg` stamped `now_ns` at `xyz` plus Gaussian noise of
    standard deviation `noise` (m) from `rng`, identity orientation; returns it."""
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now_ns, 1_000_000_000)
    x, y, z = (c + rng.gauss(0.0, noise) for c in xyz)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    msg.pose.orientation.w = 1.0
    return msg


def spin_until(rclpy, node, t):
    """Spins `node` until `time.monotonic()` reaches `t` (the pacing of a fixed-rate publisher)."""
    while True:
        rclpy.spin_once(node, timeout_sec=max(0.0, t - time.monotonic()))
        if time.monotonic() >= t:
            break


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--node", required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--measured", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--timeout", type=float, default=90)
    a = ap.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="17")
    w = a.work
    confirm, until = os.path.join(w, "confirmed.json"), os.path.join(w, "until")
    node_log = open(os.path.join(w, "node.log"), "w")
    procs = []
    result = {}
    try:
        node = subprocess.Popen([a.node, "run", "--params-file", a.params, "--summary", os.path.join(w, "summary.json"),
                                 "--run-for", str(a.timeout)], stdout=node_log, stderr=subprocess.STDOUT, env=env)
        procs.append(node)
        fpeer = subprocess.Popen([sys.executable, os.path.join(here, "forecast_peer.py"), "--confirm", confirm,
                                  "--until", until, "--out", os.path.join(w, "forecast_peer.json"),
                                  "--timeout", str(a.timeout)], env=env)
        procs.append(fpeer)
        upeer = subprocess.Popen([sys.executable, os.path.join(here, "uav_peer.py"), "--measured", a.measured,
                                  "--truth", a.truth, "--confirm", confirm, "--out", os.path.join(w, "uav_peer.json")],
                                 env=env)
        procs.append(upeer)
        try:
            result["uav_peer_exit"] = upeer.wait(timeout=a.timeout)
        except subprocess.TimeoutExpired:
            result["uav_peer_exit"] = stop(upeer)
        open(until, "w").close()
        try:
            result["forecast_peer_exit"] = fpeer.wait(timeout=10)
        except subprocess.TimeoutExpired:
            result["forecast_peer_exit"] = stop(fpeer)
        t = time.monotonic()
        result["node_exit"] = stop(node)
        result["node_stop_s"] = time.monotonic() - t
    finally:
        for p in procs:
            stop(p, grace=3)
        node_log.close()
    for name in ("uav_peer", "forecast_peer", "summary"):
        try:
            with open(os.path.join(w, name + ".json")) as f:
                result[name] = json.load(f)
        except (OSError, ValueError) as e:
            result[name] = {"error": str(e)}
    result["confirmed"] = os.path.exists(confirm)
    with open(os.path.join(w, "node.log")) as f:
        result["node_log_tail"] = f.read()[-3000:]
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
