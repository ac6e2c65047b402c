"""Live peer with the rosidl-generated messages (tests/rosidl_msgs.rs runs it inside a loopback-only
network namespace, with the environment of scripts/build_msgs.sh).

Starts the node and the planner-side example examples/forecast_consumer.py, then publishes two
obstacles through rclpy at 50 Hz for --seconds (1 cm noise, seed 7, z = 1 m, stamped on the host
clock, t from the first sample):
- `cross` crosses the ego's path: x = 0, y = -3 + 0.3 t (m);
- `side` passes 2 m outside it:    x = -3 + 0.3 t, y = 2.
Their radii are set with obstacle_radii (cross 0.5 m, side 0.3 m).
The consumer checks the ego trajectory (-2, 0, 1) -> (2, 0, 1) in 2 s, radius 0.4 m, against every forecast
on /cross/forecast and /side/forecast. This peer subscribes with the generated types
(obstacle_forecaster_msgs.msg.ObstacleForecast, ObstacleForecastArray, ForecastDebug) to
/cross/forecast, /side/forecast, /obstacle_forecaster/forecasts and /obstacle_forecaster/debug and
checks every message (finite numbers, step stamps, covariances, ids, the error against the truth).
Every process it starts it stops by PID. Writes one JSON object to --out.
"""
import argparse
import json
import math
import os
import random
import signal
import statistics
import subprocess
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from obstacle_forecaster_msgs.msg import ForecastDebug, ObstacleForecast, ObstacleForecastArray
from rclpy.qos import QoSProfile

from run_interop import noisy_pose, spin_until, stop

NS = 1_000_000_000
SPEED, NOISE, HZ = 0.3, 0.01, 50.0
EGO = "0,-2,0,1;2,2,0,1"
EGO_RADIUS = 0.4
RADII = {"cross": 0.5, "side": 0.3}  # obstacle_radii, m
# The verdicts are scored from this many s after the first sample: the node's first forecasts carry
# wide calibrated bands (metres at 2 s ahead) while its error statistics settle, and the consumer
# rightly flags those as conflicts.
WARMUP_S = 5.0
# A check is a true conflict when the true centres come within keep-out - 0.2 m over the trajectory,
# truly far when they stay more than keep-out + 1 m apart.
TRUE_CONFLICT_M, TRUE_FAR_M = -0.2, 1.0
# A flag whose 90 % region (largest semi-axis) is at least this wide is the forecast's own
# uncertainty at work; a narrower one must be a true near miss.
WIDE_M = 1.0


def truth(name, t):
    """True position of obstacle `name` at t s after the first sample."""
    if name == "cross":
        return (0.0, -3.0 + SPEED * t, 1.0)
    return (-3.0 + SPEED * t, 2.0, 1.0)


def ego_at(lead):
    """The consumer's ego at `lead` s after the check."""
    a = min(max(lead / 2.0, 0.0), 1.0)
    return (-2.0 + 4.0 * a, 0.0, 1.0)


def stamp_ns(st):
    return st.sec * NS + st.nanosec


def numbers(fc):
    """Every float of one ObstacleForecast."""
    v = [fc.radius, fc.position.x, fc.position.y, fc.position.z, fc.velocity.x, fc.velocity.y, fc.velocity.z]
    v += list(fc.state_covariance)
    for s in fc.steps:
        v += [s.position.x, s.position.y, s.position.z, s.velocity.x, s.velocity.y, s.velocity.z,
              s.band50_radius, s.band90_radius] + list(s.position_covariance)
    for h in fc.hypotheses:
        v.append(h.weight)
        for p in h.positions:
            v += [p.x, p.y, p.z]
    return v


class Checker:
    """Per obstacle id: counts and the problems found in its forecasts."""

    def __init__(self, t0):
        self.t0 = t0  # list holding the first sample's stamp, ns
        self.by_id = {}

    def add(self, fc):
        o = self.by_id.setdefault(fc.obstacle_id, {"count": 0, "problems": [], "statuses": {}, "radii": [],
                                                   "n_steps": [], "frames": [], "n_hypotheses": [],
                                                   "err_1s": []})
        o["count"] += 1
        o["statuses"][fc.status_text] = o["statuses"].get(fc.status_text, 0) + 1
        for key, val in (("radii", fc.radius), ("n_steps", len(fc.steps)), ("frames", fc.header.frame_id),
                         ("n_hypotheses", len(fc.hypotheses))):
            if val not in o[key]:
                o[key].append(val)
        bad = o["problems"]
        if not all(math.isfinite(x) for x in numbers(fc)):
            bad.append("non-finite number")
        step = stamp_ns(fc.time_step)
        prev = stamp_ns(fc.header.stamp)
        for k, s in enumerate(fc.steps):
            if abs(stamp_ns(s.stamp) - prev - step) > 1000:
                bad.append(f"step {k} stamp not one time_step after the previous")
                break
            prev = stamp_ns(s.stamp)
            c = np.asarray(s.position_covariance).reshape(3, 3)
            if not np.allclose(c, c.T, atol=1e-12) or np.linalg.eigvalsh(c).min() <= 0.0:
                bad.append(f"step {k} covariance not symmetric positive definite")
                break
        if fc.hypotheses:
            w = sum(h.weight for h in fc.hypotheses)
            if abs(w - 1.0) > 1e-6 or any(len(h.positions) != len(fc.steps) for h in fc.hypotheses):
                bad.append(f"hypotheses: weights sum {w}, lengths {[len(h.positions) for h in fc.hypotheses]}")
        # every forecast with steps, whatever its status: a stand-in (CV on these straight lines)
        # is what the planner gets and must be as accurate
        if self.t0 and fc.steps:
            for s in fc.steps:
                lead = (stamp_ns(s.stamp) - stamp_ns(fc.header.stamp)) / NS
                if abs(lead - 1.0) < 1e-6:
                    q = truth(fc.obstacle_id, (stamp_ns(s.stamp) - self.t0[0]) / NS)
                    o["err_1s"].append(math.dist((s.position.x, s.position.y, s.position.z), q))
        del bad[20:]

    def summary(self):
        out = {}
        for k, o in self.by_id.items():
            o = dict(o, n_problems=len(o["problems"]))
            e = o.pop("err_1s")
            o["err_1s_median"] = statistics.median(e) if e else None
            o["err_1s_n"] = len(e)
            out[k] = o
        return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--node", required=True)
    ap.add_argument("--consumer", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seconds", type=float, default=20.0)
    a = ap.parse_args()
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="29")
    w = a.work
    node_log = open(os.path.join(w, "node.log"), "w")
    cons_log = open(os.path.join(w, "consumer.log"), "w")
    result = {"truth": {"speed": SPEED, "ego": EGO, "ego_radius": EGO_RADIUS, "radii": RADII}}
    node_p = subprocess.Popen([a.node, "run", "--run-for", str(a.seconds + 40), "--summary",
                               os.path.join(w, "summary.json"), "--ros-args", "-p",
                               "obstacle_topics:=['/cross/pose', '/side/pose']", "-p",
                               "obstacle_radii:=[%s]" % ", ".join(f"'{k}={v}'" for k, v in RADII.items())],
                              stdout=node_log, stderr=subprocess.STDOUT)
    cons_p = subprocess.Popen([sys.executable, a.consumer, "--topic", "/cross/forecast", "--topic", "/side/forecast",
                               "--ego", EGO, "--ego-radius", str(EGO_RADIUS), "--quiet", "--out",
                               os.path.join(w, "consumer.json")], stdout=cons_log, stderr=subprocess.STDOUT)
    try:
        rclpy.init()
        n = rclpy.create_node("msgs_peer")
        t0 = []
        checker = Checker(t0)
        arrays = {"count": 0, "id_sets": [], "n_problems": 0, "problems": []}
        debug = {"count": 0, "ids": [], "n_problems": 0}

        def on_array(m):
            arrays["count"] += 1
            ids = sorted(fc.obstacle_id for fc in m.forecasts)
            if ids not in arrays["id_sets"]:
                arrays["id_sets"].append(ids)
            for fc in m.forecasts:
                if not all(math.isfinite(x) for x in numbers(fc)):
                    arrays["n_problems"] += 1

        def on_debug(m):
            debug["count"] += 1
            if m.obstacle_id not in debug["ids"]:
                debug["ids"].append(m.obstacle_id)
            if not all(math.isfinite(x) for x in (m.window_length, m.model_weight, m.tau, m.nu, m.fit_time)):
                debug["n_problems"] += 1

        qos = QoSProfile(depth=50)
        for name in ("cross", "side"):
            n.create_subscription(ObstacleForecast, f"/{name}/forecast", checker.add, qos)
        n.create_subscription(ObstacleForecastArray, "/obstacle_forecaster/forecasts", on_array, qos)
        n.create_subscription(ForecastDebug, "/obstacle_forecaster/debug", on_debug, qos)
        pubs = {name: n.create_publisher(PoseStamped, f"/{name}/pose", 10) for name in ("cross", "side")}
        end = time.monotonic() + 20
        while time.monotonic() < end and not all(p.get_subscription_count() > 0 for p in pubs.values()):
            rclpy.spin_once(n, timeout_sec=0.05)
        result["matched"] = all(p.get_subscription_count() > 0 for p in pubs.values())
        rng = random.Random(7)
        start = time.monotonic()
        next_t = start
        while result["matched"] and time.monotonic() - start < a.seconds:
            now_ns = time.time_ns()
            if not t0:
                t0.append(now_ns)
            t = (now_ns - t0[0]) / NS
            for name, pub in pubs.items():
                pub.publish(noisy_pose(PoseStamped(), now_ns, truth(name, t), rng, NOISE))
            next_t += 1.0 / HZ
            spin_until(rclpy, n, next_t)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(n, timeout_sec=0.05)
        result["t0_ns"] = t0[0] if t0 else None
        result["forecasts"] = checker.summary()
        result["arrays"] = arrays
        result["debug"] = debug
        n.destroy_node()
        rclpy.shutdown()
    finally:
        if cons_p.poll() is None:
            os.kill(cons_p.pid, signal.SIGINT)  # the consumer writes its summary on SIGINT
            try:
                cons_p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        result["consumer_exit"] = stop(cons_p)
        result["node_exit"] = stop(node_p)
        node_log.close()
        cons_log.close()
    try:
        with open(os.path.join(w, "consumer.json")) as f:
            cons = json.load(f)
    except (OSError, ValueError) as e:
        cons = {"error": str(e)}
    # The consumer's verdicts against the truth, from WARMUP_S on: for each check, the smallest true
    # gap between the ego's and the obstacle's bodies over the trajectory (0-2 s after the check); for
    # each conflict, the true gap at the flagged stamp and the width of the region that was hit.
    t0 = result.get("t0_ns")
    for name, s in cons.items():
        if not (isinstance(s, dict) and "checks" in s and t0):
            continue
        keep_out = EGO_RADIUS + RADII[name]
        after = {"checks": 0, "conflict": 0, "clear": 0, "unknown": 0, "true_conflicts": 0, "missed": 0,
                 "far_flagged": 0, "wide_flags": 0, "narrow_flags": 0, "narrow_gap_max_m": None,
                 "region_max_m": None}
        for now, res, lead, stamp, region in s.pop("checks"):
            t = (now - t0) / NS
            if t < WARMUP_S:
                continue
            after["checks"] += 1
            after[res] += 1
            true_min = min(math.dist(ego_at(tau), truth(name, t + tau)) for tau in np.arange(0.0, 2.001, 0.02))
            true_min -= keep_out
            if true_min < TRUE_CONFLICT_M:
                after["true_conflicts"] += 1
                after["missed"] += res != "conflict"
            if res != "conflict":
                continue
            after["far_flagged"] += true_min > TRUE_FAR_M
            after["region_max_m"] = max(after["region_max_m"] or 0.0, region)
            if region >= WIDE_M:
                after["wide_flags"] += 1
            else:
                after["narrow_flags"] += 1
                gap = math.dist(ego_at(lead), truth(name, (stamp - t0) / NS)) - keep_out
                after["narrow_gap_max_m"] = max(after["narrow_gap_max_m"] or -1e9, gap)
        s["after_warmup"] = after
    result["consumer"] = cons
    with open(os.path.join(w, "node.log")) as f:
        result["node_log_tail"] = f.read()[-3000:]
    with open(os.path.join(w, "consumer.log")) as f:
        result["consumer_log_tail"] = f.read()[-3000:]
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
