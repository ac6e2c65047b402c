#!/usr/bin/env python3
"""A planner-side consumer of obstacle_forecaster's forecasts (rclpy, ROS 2 Jazzy).

It subscribes to `/<id>/forecast` (obstacle_forecaster_msgs/msg/ObstacleForecast; `--topic`, repeatable)
and/or `~/forecasts` (ObstacleForecastArray; `--array-topic`), and checks one candidate ego trajectory
against every forecast it receives: it reports the first time at which the ego's body touches the
obstacle's keep-out region, or that the trajectory is clear. Needs the generated Python messages of
msg_schemas/ (see msg_schemas/README.md; `scripts/build_msgs.sh` builds them from PyPI wheels).

The ego trajectory is a list of waypoints `(t, x, y, z)` in the forecasts' frame (m), t in s from the
moment a forecast is checked (a candidate the planner would start now), linearly interpolated; plus
the ego's radius, m. `--ego "0,-2,0,1;2,2,0,1"` or `--ego-file FILE.yaml` (keys `radius`, `waypoints`).

The rule (`first_conflict`), for one forecast received at time `now` (this node's clock, ns):
- a step k is checked when its absolute stamp t_k is at or after `now` and within the trajectory's
  span: `now + t_first <= t_k <= now + t_last`. Steps stamped before `now` are in the past (the
  forecast was made at header.stamp, received later): indexing by the absolute stamps rather than by
  the step number is the delay compensation;
- the ego's centre e = ego(t_k - now); the obstacle's 90 % region at step k is the ellipsoid
  E = {p : (p - mu_k)^T C_k^-1 (p - mu_k) <= 6.251} (mu_k = steps[k].position, C_k =
  steps[k].position_covariance, 6.251 = the chi-square(3) 0.9 quantile; with `--planar` the x-y
  block of C_k and 4.605, the chi-square(2) 0.9 quantile);
- conflict at step k when the distance from e to E is at most `forecast.radius + ego radius`: some
  obstacle centre in E, with the obstacle's body, touches the ego's body. The distance is exact (the
  closest point of the ellipsoid, by bisection on its Lagrange multiplier); a degenerate covariance
  (a zero eigenvalue) is a flat ellipsoid, handled by the same formula;
- the first conflicting step is reported (its absolute stamp, the lead t_k - now, the index, the
  clearance, the ellipsoid's largest semi-axis); no conflict among the checked steps is "clear"; a forecast without steps (status
  stale / insufficient_data), with no step inside the trajectory's span, or with a non-finite number
  is "unknown": not evidence that the path is free.

Prints one JSON object per checked forecast; with `--out FILE`, writes a summary per obstacle there
when it stops (after `--duration` s, or on Ctrl-C / SIGTERM): counts, statuses and every check.
"""
import argparse
import bisect
import json
import math
import sys
import time

import numpy as np

CHI2_90 = {3: 6.251, 2: 4.605}  # chi-square 0.9 quantiles, 3 and 2 degrees of freedom
NS = 1_000_000_000


class EgoTrajectory:
    """Waypoints (t s, x, y, z m), t strictly increasing, and the ego's radius (m)."""

    def __init__(self, waypoints, radius):
        pts = [tuple(float(v) for v in w) for w in waypoints]
        if len(pts) < 1:
            raise ValueError("the ego trajectory needs at least one waypoint")
        for w in pts:
            if len(w) not in (3, 4):
                raise ValueError(f"waypoint {w}: expected t, x, y[, z]")
            if not all(math.isfinite(v) for v in w):
                raise ValueError(f"waypoint {w}: not finite")
        pts = [w if len(w) == 4 else w + (0.0,) for w in pts]
        if any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise ValueError("waypoint times must increase strictly")
        if not (math.isfinite(radius) and radius >= 0.0):
            raise ValueError(f"ego radius {radius}: expected a finite value >= 0")
        self.times = [w[0] for w in pts]
        self.points = np.array([w[1:] for w in pts])
        self.radius = float(radius)

    @property
    def span(self):
        """(first, last) waypoint time, s."""
        return self.times[0], self.times[-1]

    def at(self, t):
        """The ego's position at t s (linear between waypoints); t must be within `span`."""
        i = bisect.bisect_right(self.times, t) - 1
        if i >= len(self.times) - 1:
            return self.points[-1].copy()
        t0, t1 = self.times[i], self.times[i + 1]
        a = (t - t0) / (t1 - t0)
        return (1.0 - a) * self.points[i] + a * self.points[i + 1]

    @classmethod
    def parse(cls, text, radius):
        """From `"t,x,y[,z];t,x,y[,z];..."`."""
        return cls([[float(v) for v in w.split(",")] for w in text.split(";") if w.strip()], radius)

    @classmethod
    def load(cls, path, radius=None):
        """From a YAML file: `radius: R` and `waypoints: [[t, x, y, z], ...]`; `radius` overrides."""
        import yaml

        with open(path) as f:
            doc = yaml.safe_load(f) or {}
        r = radius if radius is not None else doc.get("radius", 0.5)
        return cls(doc.get("waypoints") or [], float(r))


def distance_to_ellipsoid(d, cov, chi2):
    """Distance (m) from the point at offset `d` (from the ellipsoid's centre, shape (n,)) to the
    ellipsoid {x : x^T cov^+ x <= chi2, x in the range of cov} (cov shape (n, n), symmetric positive
    semi-definite); 0 inside. In the ellipsoid's axes (q = the point, a_i^2 = chi2 * eigenvalue_i), the
    closest point is p_i = a_i^2 q_i / (a_i^2 + t) with t >= 0 the root of
    sum a_i^2 q_i^2 / (a_i^2 + t)^2 = 1 (found by bisection to 1e-12 relative); along an axis with a
    zero eigenvalue the ellipsoid is flat and p_i = 0."""
    cov = np.asarray(cov, float)
    lam, vec = np.linalg.eigh(0.5 * (cov + cov.T))
    a2 = chi2 * np.clip(lam, 0.0, None)  # squared semi-axes
    q = vec.T @ np.asarray(d, float)  # the point in the ellipsoid's axes
    flat = a2 <= 0.0
    off_plane2 = float(np.sum(q[flat] ** 2))
    a2, q = a2[~flat], q[~flat]
    if a2.size == 0 or float(np.sum(q * q / a2)) <= 1.0:
        return math.sqrt(off_plane2)

    def excess(t):  # decreasing in t; 0 at the closest point
        return float(np.sum(a2 * q * q / (a2 + t) ** 2)) - 1.0

    lo, hi = 0.0, math.sqrt(float(np.sum(a2 * q * q)))  # excess(hi) <= 0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if excess(mid) > 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    p = a2 * q / (a2 + hi)
    return math.sqrt(off_plane2 + float(np.sum((q - p) ** 2)))


def stamp_ns(t):
    return int(t.sec) * NS + int(t.nanosec)


def _finite(*vals):
    return all(math.isfinite(float(v)) for v in vals)


def first_conflict(fc, ego, now_ns, planar=False):
    """Checks the ego trajectory (started at `now_ns`) against one ObstacleForecast (the rule in the
    module's doc). Returns a dict: `result` ("conflict" | "clear" | "unknown"), `checked` (steps
    checked), and for a conflict `stamp_ns`, `lead_s` (from now), `step`, `clearance_m` (distance
    from the ego's centre to the 90 % ellipsoid minus both radii, <= 0) and `region_m` (the
    ellipsoid's largest semi-axis, m: how much of the keep-out is uncertainty)."""
    out = {"obstacle_id": fc.obstacle_id, "status": fc.status_text, "forecast_stamp_ns": stamp_ns(fc.header.stamp),
           "delay_s": (now_ns - stamp_ns(fc.header.stamp)) / NS, "checked": 0}
    if not _finite(fc.radius) or fc.radius < 0.0:
        return dict(out, result="unknown", reason="radius not finite or negative")
    keep_out = float(fc.radius) + ego.radius
    dims = 2 if planar else 3
    chi2 = CHI2_90[dims]
    t_first, t_last = ego.span
    for k, s in enumerate(fc.steps):
        tk = stamp_ns(s.stamp)
        lead = (tk - now_ns) / NS
        if tk < now_ns or lead < t_first:
            continue
        if lead > t_last:
            break
        mu = np.array([s.position.x, s.position.y, s.position.z])
        cov = np.asarray(s.position_covariance, float).reshape(3, 3)
        if not (np.all(np.isfinite(mu)) and np.all(np.isfinite(cov))):
            return dict(out, result="unknown", reason=f"step {k}: not finite")
        e = ego.at(lead)
        dist = distance_to_ellipsoid((e - mu)[:dims], cov[:dims, :dims], chi2)
        out["checked"] += 1
        if dist <= keep_out:
            region = math.sqrt(chi2 * max(float(np.linalg.eigvalsh(cov[:dims, :dims]).max()), 0.0))
            return dict(out, result="conflict", stamp_ns=tk, lead_s=lead, step=k, clearance_m=dist - keep_out,
                        region_m=region)
    if out["checked"] == 0:
        return dict(out, result="unknown", reason="no step inside the ego trajectory's span" if fc.steps
                    else "no steps (status %s)" % fc.status_text)
    return dict(out, result="clear")


class Summary:
    """Per obstacle: forecasts checked, conflicts, clears, unknowns, the statuses seen, and every
    check as `[now_ns, result, lead_s, stamp_ns, region_m]` (the last three None unless a conflict)."""

    def __init__(self):
        self.by_id = {}

    def add(self, r):
        s = self.by_id.setdefault(r["obstacle_id"], {"forecasts": 0, "conflict": 0, "clear": 0, "unknown": 0,
                                                     "statuses": {}, "checks": []})
        s["forecasts"] += 1
        s[r["result"]] += 1
        s["statuses"][r["status"]] = s["statuses"].get(r["status"], 0) + 1
        s["checks"].append([r["now_ns"], r["result"], r.get("lead_s"), r.get("stamp_ns"), r.get("region_m")])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--topic", action="append", default=[], help="an ObstacleForecast topic (repeatable)")
    ap.add_argument("--array-topic", action="append", default=[], help="an ObstacleForecastArray topic")
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--ego", help='waypoints "t,x,y[,z];..." (s from the check, m)')
    g.add_argument("--ego-file", help="YAML: radius, waypoints [[t, x, y, z], ...]")
    ap.add_argument("--ego-radius", type=float, default=None, help="m (default 0.5, or the file's)")
    ap.add_argument("--planar", action="store_true", help="check x-y only (ground robots)")
    ap.add_argument("--duration", type=float, default=None, help="stop after this many s")
    ap.add_argument("--out", help="write the per-obstacle summary (JSON) here on exit")
    ap.add_argument("--quiet", action="store_true", help="no line per forecast")
    a = ap.parse_args(argv)
    if not a.topic and not a.array_topic:
        ap.error("give at least one --topic or --array-topic")
    try:
        ego = (EgoTrajectory.parse(a.ego, 0.5 if a.ego_radius is None else a.ego_radius) if a.ego
               else EgoTrajectory.load(a.ego_file, a.ego_radius))
    except (ValueError, OSError) as e:
        ap.error(f"ego trajectory: {e}")

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile
    from obstacle_forecaster_msgs.msg import ObstacleForecast, ObstacleForecastArray

    rclpy.init()
    node = rclpy.create_node("forecast_consumer")
    summary = Summary()

    def check(fc):
        now = node.get_clock().now().nanoseconds
        r = first_conflict(fc, ego, now, a.planar)
        r["now_ns"] = now
        summary.add(r)
        if not a.quiet:
            print(json.dumps(r), flush=True)

    qos = QoSProfile(depth=10)  # reliable, volatile: matches the node's publishers
    for t in a.topic:
        node.create_subscription(ObstacleForecast, t, check, qos)
    for t in a.array_topic:
        node.create_subscription(ObstacleForecastArray, t, lambda m: [check(fc) for fc in m.forecasts], qos)
    end = None if a.duration is None else time.monotonic() + a.duration
    try:
        while rclpy.ok() and (end is None or time.monotonic() < end):
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # Ctrl-C / SIGINT / SIGTERM: write the summary and stop
    finally:
        if a.out:
            with open(a.out, "w") as f:
                json.dump(summary.by_id, f, indent=1)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
