"""Live checks of obstacles that come and go and of sharding, against rclpy (ROS 2 Jazzy wheels),
one case per run, inside a loopback-only network namespace (started by tests/node_dynamic.rs as
`unshare -n bash -c 'ip link set lo up; exec python dynamic_checks.py --case CASE ...'`). The node
processes, their stop by PID and the JSON result are live_checks.py's (`live_checks.main`).

Cases:
- `pattern`: one node (/fc_dyn) with `obstacle_topic_pattern: /*/pose` and no obstacle_topics. For
  5 s nothing is published; then this peer publishes circles (PoseStamped, 25 Hz) on /dyn_a/pose,
  /dyn_b/pose and /dyn_c/pose, plus two decoys: /deep/dyn_d/pose (two segments: no match) and
  /dyn_p/pose carrying nav_msgs/Path (no pose type). Once all three are forecast it destroys the
  /dyn_c/pose publisher and waits until the node's diagnostics no longer list dyn_c; then creates it
  again and waits for its forecasts to resume. Records the node's DiagnosticArray statuses, the paths
  per obstacle, and the graph's publishers of /dyn_*/forecast once all are forecast.
- `shard`: two nodes, /fc_s0 (shard 0 of 2, the 20 topics as obstacle_topics) and /fc_s1 (shard 1
  of 2, `obstacle_topic_pattern: /*/pose`); this peer publishes 20 circles on /s00/pose … /s19/pose
  (10 Hz each) until every obstacle is forecast and listed in a received diagnostics array, then
  records which node reports and publishes each (the graph's publishers once every /sNN/forecast
  has a named one, or after 10 s).
"""
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.qos import QoSProfile

import live_checks
from live_checks import pose_at, spin_for

DYN = ["dyn_a", "dyn_b", "dyn_c"]
SHARD_IDS = ["s%02d" % i for i in range(20)]


def diag_recorder(node, t0):
    """Records every DiagnosticArray as {t, statuses: [{name, message, values}]}."""
    out = []

    def on(m):
        out.append({"t": time.monotonic() - t0,
                    "statuses": [{"name": s.name, "message": s.message,
                                  "values": {kv.key: kv.value for kv in s.values}
                                  if ":" not in s.name else {}} for s in m.status]})

    node.create_subscription(DiagnosticArray, "/diagnostics", on, QoSProfile(depth=1000))
    return out


def path_counter(node, ids):
    counts = {i: 0 for i in ids}
    for i in ids:
        node.create_subscription(Path, f"/{i}/predicted_path",
                                 lambda m, i=i: counts.__setitem__(i, counts[i] + 1), QoSProfile(depth=100))
    return counts


def graph_publishers(node, topic):
    """Names of the nodes publishing `topic`, as rclpy's graph sees them."""
    return sorted(f"{p.node_namespace.rstrip('/')}/{p.node_name}" for p in node.get_publishers_info_by_topic(topic))


def named_publishers(node, ids, pubs, hz, extra=None, wait_s=10.0):
    """The graph's publishers of /<id>/forecast for each of `ids`, and the time waited for them, s.
    The graph is eventually consistent: a writer's node name arrives on /ros_discovery_info apart
    from the writer's own discovery, so this goes on publishing (as `run_publishing`) for at most
    `wait_s` until each topic has a publisher and every one is named."""
    def publishers():
        return {i: graph_publishers(node, f"/{i}/forecast") for i in ids}

    def settled():
        return all(p and not any("_UNKNOWN_" in n for n in p) for p in publishers().values())

    waited = 0.0 if settled() else run_publishing(node, pubs, wait_s, hz, until=settled, extra=extra)
    return publishers(), waited


def run_publishing(node, pubs, seconds, hz, until=None, extra=None):
    """Publishes a circling pose on every publisher of `pubs` at `hz`, spinning, for at most `seconds`
    or until `until()` is true; `extra()` runs each round. Returns the time taken, s."""
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < seconds:
        t = time.monotonic() - t0
        for j, (_, pub) in enumerate(sorted(pubs.items())):
            pub.publish(pose_at(t + j, "map", time.time_ns()))
        if extra:
            extra()
        k += 1
        end = t0 + k / hz
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=max(0.0, end - time.monotonic()))
        if until and until():
            break
    return time.monotonic() - t0


def latest_names(diags, node_name):
    """The obstacle names in `node_name`'s latest DiagnosticArray."""
    for d in reversed(diags):
        names = [s["name"] for s in d["statuses"]]
        if node_name in names:
            return names
    return None


def case_pattern(node, obs):
    t0 = time.monotonic()
    diags = diag_recorder(node, t0)
    paths = path_counter(node, DYN)
    spin_for(node, max(0.0, 5.0 - (time.monotonic() - t0)))
    obs["published_at_s"] = time.monotonic() - t0
    q = QoSProfile(depth=10)
    pubs = {i: node.create_publisher(PoseStamped, f"/{i}/pose", q) for i in DYN}
    pubs["deep"] = node.create_publisher(PoseStamped, "/deep/dyn_d/pose", q)
    decoy = node.create_publisher(Path, "/dyn_p/pose", q)

    def decoy_round():
        m = Path()
        m.header.frame_id = "map"
        decoy.publish(m)

    obs["up_s"] = run_publishing(node, pubs, 40.0, 25, until=lambda: all(paths[i] >= 5 for i in DYN),
                                 extra=decoy_round)
    obs["paths_up"] = dict(paths)
    obs["forecast_publishers_up"], obs["graph_wait_s"] = named_publishers(node, DYN, pubs, 25, extra=decoy_round)
    # dyn_c goes: its publisher is destroyed; the others keep publishing.
    node.destroy_publisher(pubs.pop("dyn_c"))
    obs["gone_at_s"] = time.monotonic() - t0

    def freed():
        names = latest_names(diags, "/fc_dyn")
        return names is not None and "/fc_dyn: dyn_c" not in names and time.monotonic() - t0 > obs["gone_at_s"] + 0.5

    obs["freed_after_s"] = run_publishing(node, pubs, 20.0, 25, until=freed, extra=decoy_round)
    obs["freed"] = freed()
    before = dict(paths)
    run_publishing(node, pubs, 2.0, 25, extra=decoy_round)
    obs["paths_after_free"] = {i: paths[i] - before[i] for i in DYN}
    # dyn_c comes back.
    pubs["dyn_c"] = node.create_publisher(PoseStamped, "/dyn_c/pose", q)
    obs["back_at_s"] = time.monotonic() - t0
    before = paths["dyn_c"]
    obs["back_s"] = run_publishing(node, pubs, 20.0, 25, until=lambda: paths["dyn_c"] >= before + 3,
                                   extra=decoy_round)
    obs["paths_back"] = paths["dyn_c"] - before
    spin_for(node, 1.0)
    obs["diagnostics"] = diags


def case_shard(node, obs):
    t0 = time.monotonic()
    diags = diag_recorder(node, t0)
    paths = path_counter(node, SHARD_IDS)
    q = QoSProfile(depth=10)
    pubs = {i: node.create_publisher(PoseStamped, f"/{i}/pose", q) for i in SHARD_IDS}
    def reported():
        """The obstacle names some node's diagnostics listed so far."""
        return {s["name"].partition(": ")[2] for d in diags for s in d["statuses"]}

    # every obstacle forecast, and listed in a received diagnostics array (a late match of the
    # /diagnostics writers would otherwise leave an owner unseen)
    obs["up_s"] = run_publishing(node, pubs, 60.0, 10, until=lambda: all(paths[i] >= 3 for i in SHARD_IDS)
                                 and reported().issuperset(SHARD_IDS))
    run_publishing(node, pubs, 2.0, 10)
    obs["paths"] = dict(paths)
    obs["forecast_publishers"], obs["graph_wait_s"] = named_publishers(node, SHARD_IDS, pubs, 10)
    obs["diagnostics"] = diags[-8:]
    # Every obstacle name either node reported, with the node that reported it.
    owners = {}
    for d in diags:
        for s in d["statuses"]:
            node_name, sep, oid = s["name"].partition(": ")
            if sep:
                owners.setdefault(oid, set()).add(node_name)
    obs["owners"] = {k: sorted(v) for k, v in owners.items()}


# name_check_wait 1 s (default 4 s): the pattern case counts diagnostics of an idle node before its
# topics appear at 5 s, which a loaded machine would otherwise squeeze into less than a second.
COMMON = ["-p", "diagnostics_period:=0.5", "-p", "prediction_period:=0.2", "-p", "horizon:=1.0",
          "-p", "name_check_wait:=1.0"]
TWENTY = "obstacle_topics:=[%s]" % ", ".join("'/%s/pose'" % i for i in SHARD_IDS)
CASES = {
    "pattern": (case_pattern, [
        ("dyn", ["-p", "obstacle_topic_pattern:=/*/pose", "-p", "obstacle_forget_after:=2.0",
                 "-p", "stale_timeout:=1.0", "-r", "__node:=fc_dyn"] + COMMON)]),
    "shard": (case_shard, [
        ("s0", ["-p", TWENTY, "-p", "shard_count:=2", "-p", "shard_index:=0", "-r", "__node:=fc_s0"] + COMMON),
        ("s1", ["-p", "obstacle_topic_pattern:=/*/pose", "-p", "shard_count:=2", "-p", "shard_index:=1",
                "-r", "__node:=fc_s1"] + COMMON)]),
}

if __name__ == "__main__":
    live_checks.main(CASES)
