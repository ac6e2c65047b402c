"""rclpy (ROS 2 Jazzy) peer of the interop test.

Publishes the simulator's measured UAV poses (CSV `t,x,y,z` from `simulate --csv`) at their own rate
(50 Hz) on /uav/pose (reliable, depth 10, rclpy's default) and, the same trajectory shifted by +5 m in x,
on /uav2/pose with best-effort QoS (sensor data) -- the node's default input QoS must take both; every
25th /uav2 pose has a NaN and every 40th repeats the previous stamp (dropped and counted by the node).
Subscribes to /uav/predicted_path, /uav2/predicted_path and /obstacle_forecaster/markers; reads and sets
node parameters through rclpy's parameter client (horizon 2.0 -> 1.0 while running: later paths must be
shorter; obstacle_topics is fixed at start: the set must be refused).
Keeps publishing until it has what it needs and the independent forecast peer confirmed (`--confirm`
file), or until the trajectory ends; then writes its observations as JSON to --out.
"""
import argparse
import json
import math
import os
import time

import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from visualization_msgs.msg import MarkerArray


def load_csv(path):
    rows = []
    with open(path) as f:
        next(f)
        for line in f:
            t, x, y, z = line.strip().split(",")[:4]
            s, _, frac = t.partition(".")
            ns = int(s) * 1_000_000_000 + int((frac + "000000000")[:9])
            rows.append((ns, float(x), float(y), float(z)))
    return rows


def interp(truth, t_ns):
    """Truth position at t (linear), or None outside."""
    lo, hi = 0, len(truth) - 1
    if t_ns < truth[0][0] or t_ns > truth[-1][0]:
        return None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if truth[mid][0] <= t_ns:
            lo = mid
        else:
            hi = mid
    a, b = truth[lo], truth[hi]
    w = 0.0 if b[0] == a[0] else (t_ns - a[0]) / (b[0] - a[0])
    return [a[k] + (b[k] - a[k]) * w for k in (1, 2, 3)]


def stamp_ns(st):
    return st.sec * 1_000_000_000 + st.nanosec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--measured", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--confirm", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--min-s", type=float, default=19.0)
    a = ap.parse_args()
    measured, truth = load_csv(a.measured), load_csv(a.truth)
    rclpy.init()
    node = rclpy.create_node("uav_peer")
    pub = node.create_publisher(PoseStamped, "/uav/pose", QoSProfile(depth=10))
    pub2 = node.create_publisher(PoseStamped, "/uav2/pose", qos_profile_sensor_data)
    paths = {"uav": [], "uav2": []}
    markers = []

    def on_path(key):
        def cb(msg):
            paths[key].append((time.monotonic(), msg))
        return cb

    node.create_subscription(Path, "/uav/predicted_path", on_path("uav"), 10)
    node.create_subscription(Path, "/uav2/predicted_path", on_path("uav2"), 10)
    node.create_subscription(MarkerArray, "/obstacle_forecaster/markers", lambda m: markers.append((time.monotonic(), m)), 10)
    params = AsyncParameterClient(node, "obstacle_forecaster")
    result = {"param": {}}

    # Wait (bounded) for the node's subscription before the trajectory starts.
    t_wait = time.monotonic()
    while pub.get_subscription_count() == 0 and time.monotonic() - t_wait < 20:
        rclpy.spin_once(node, timeout_sec=0.05)
    result["wait_for_node_s"] = time.monotonic() - t_wait

    def spin_until(fut, timeout=5.0):
        end = time.monotonic() + timeout
        while not fut.done() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.02)
        return fut.result() if fut.done() else None

    start = time.monotonic()
    t_first = measured[0][0]
    k = 0
    set_done_at = None
    param_phase = 0
    while k < len(measured):
        due = start + (measured[k][0] - t_first) * 1e-9
        now = time.monotonic()
        if now < due:
            rclpy.spin_once(node, timeout_sec=min(0.005, due - now))
            continue
        ns, x, y, z = measured[k]
        for p, dx in ((pub, 0.0), (pub2, 5.0)):
            m = PoseStamped()
            m.header.frame_id = "map"
            m.header.stamp.sec, m.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
            m.pose.position.x, m.pose.position.y, m.pose.position.z = x + dx, y, z
            if p is pub2 and k % 25 == 7:
                m.pose.position.y = float("nan")      # bad input: must be dropped and counted
            if p is pub2 and k % 40 == 13 and k > 0:
                prev = measured[k - 1][0]              # bad input: a repeated stamp
                m.header.stamp.sec, m.header.stamp.nanosec = prev // 1_000_000_000, prev % 1_000_000_000
            m.pose.orientation.w = 1.0
            p.publish(m)
        k += 1
        elapsed = time.monotonic() - start
        # Parameter checks once forecasts flow.
        if param_phase == 0 and elapsed > 6.0 and params.wait_for_services(timeout_sec=0.0):
            listed = spin_until(params.list_parameters())
            got = spin_until(params.get_parameters(["horizon", "time_step", "obstacle_topics"]))
            result["param"]["listed"] = sorted(listed.result.names) if listed else None
            result["param"]["before"] = [v.double_value for v in got.values[:2]] if got else None
            result["param"]["topics"] = list(got.values[2].string_array_value) if got else None
            res = spin_until(params.set_parameters([Parameter("horizon", Parameter.Type.DOUBLE, 1.0)]))
            result["param"]["set_horizon"] = [r.successful for r in res.results] if res else None
            bad = spin_until(params.set_parameters([Parameter("obstacle_topics", Parameter.Type.STRING_ARRAY, ["/x/pose"])]))
            result["param"]["set_topics"] = [(r.successful, r.reason) for r in bad.results] if bad else None
            after = spin_until(params.get_parameters(["horizon"]))
            result["param"]["after"] = [v.double_value for v in after.values] if after else None
            set_done_at = time.monotonic()
            param_phase = 1
        if elapsed > a.min_s and os.path.exists(a.confirm) and len(paths["uav"]) > 50 and len(markers) > 20:
            break
    result["published"] = k
    result["publish_s"] = time.monotonic() - start
    # Drain what is in flight.
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)

    def summarize(key):
        lst = paths[key]
        out = {"count": len(lst)}
        if len(lst) < 2:
            return out
        recv = [t for t, _ in lst]
        # Rate over the steady part: after the first 3 s of forecasts.
        steady = [t for t in recv if t > recv[0] + 3.0]
        out["rate_hz"] = (len(steady) - 1) / (steady[-1] - steady[0]) if len(steady) > 2 else None
        errs, hold_errs, lens_before, lens_after, ordered, frames = [], [], set(), set(), True, set()
        non_finite = 0
        seq_after = []
        dx = 5.0 if key == "uav2" else 0.0
        for t_recv, msg in lst:
            frames.add(msg.header.frame_id)
            non_finite += sum(1 for q in msg.poses for v in (q.pose.position.x, q.pose.position.y, q.pose.position.z)
                              if not math.isfinite(v))
            n = len(msg.poses)
            (lens_after if set_done_at and t_recv > set_done_at else lens_before).add(n)
            if set_done_at and t_recv > set_done_at:
                seq_after.append(n)
            head = stamp_ns(msg.header.stamp)
            st = [stamp_ns(p.header.stamp) for p in msg.poses]
            ordered &= all(b > a for a, b in zip([head] + st, st))
            # Error at the pose 0.5 s ahead (5th pose at 0.1 s steps) against the truth.
            if n >= 5:
                p = msg.poses[4]
                tr = interp(truth, st[4])
                now = interp(truth, head)
                if tr is not None and now is not None:
                    fc = [p.pose.position.x - dx, p.pose.position.y, p.pose.position.z]
                    errs.append(math.dist(fc, tr))
                    hold_errs.append(math.dist(now, tr))
        out.update({"frames": sorted(frames), "stamps_increasing": bool(ordered),
                    "lengths_before_set": sorted(lens_before), "lengths_after_set": sorted(lens_after),
                    "err_0_5s_mean": sum(errs) / len(errs) if errs else None,
                    "hold_err_0_5s_mean": sum(hold_errs) / len(hold_errs) if hold_errs else None,
                    "scored": len(errs), "non_finite": non_finite,
                    # After the set: a fit already running ends with the old horizon, then every
                    # path has the new length.
                    "switched_to_10": 10 in seq_after and all(x == 10 for x in seq_after[seq_after.index(10):]),
                    "paths_after_set": len(seq_after)})
        return out

    result["uav"] = summarize("uav")
    result["uav2"] = summarize("uav2")
    mrecv = [t for t, _ in markers]
    result["markers"] = {
        "count": len(markers),
        "rate_hz": (len(mrecv) - 1) / (mrecv[-1] - mrecv[0]) if len(mrecv) > 2 else None,
        "namespaces": sorted({mk.ns for _, m in markers for mk in m.markers}),
        "types": sorted({mk.type for _, m in markers for mk in m.markers if mk.action == 0}),
        "deletes": sum(1 for _, m in markers for mk in m.markers if mk.action == 2),
    }
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
