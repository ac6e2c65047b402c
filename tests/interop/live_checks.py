"""Live checks of the node's runtime against rclpy (ROS 2 Jazzy wheels), one case per run, inside a
loopback-only network namespace (started by tests/node_live.rs as
`unshare -n bash -c 'ip link set lo up; exec python live_checks.py --case CASE ...'`).

Cases:
- `sim_time`: the node runs with use_sim_time; this peer publishes /clock (rosgraph_msgs/Clock) at
  0.25x real time from 100 s, with a circling PoseStamped stamped in simulation time at 50 Hz (sim),
  then pauses the clock (still publishing the same time, no poses, as a paused `ros2 bag play
  --clock`) for 3 s of wall time, then resumes. Records every predicted path and diagnostics stamp.
- `rosout`: the node runs as /live/fc_rosout; the peer's poses switch frame_id from `map` to `odom`
  half-way; records every rcl_interfaces/Log on /rosout.
- `two_names`: two nodes (/fc_a and /fc_b) forecast the same /uav/pose; records the
  DiagnosticArray statuses on /diagnostics.
- `same_name`: an rclpy node named /obstacle_forecaster is in the graph when the node starts with
  that name; then two of our nodes are started as /live/fc_dup, 4 s apart. Records the exit codes,
  how long the refused starts took, and the logs.

- `clock_loop`: as `ros2 bag play --loop --clock`: /clock from 100 s at real time with the circling
  PoseStamped stamped on it at 50 Hz for 4 s, then the clock and the stamps start again at 100 s for
  a second lap of 4 s. Records every predicted path with the lap it arrived in.
- `replay_live`: the peer records a bag with `obstacle_forecaster simulate` (uav_takeoff_circle, 12 s,
  50 Hz, 1 cm noise) into the work directory and plays it into the node (use_sim_time) as `ros2 bag
  play --clock` would: before each message, /clock at its log time, then the recorded CDR bytes on
  their topic at the bag's rate; after the last one the clock runs on at real time for 2 s.
  Records every path on /uav/predicted_path (stamp, positions) and the node's published topics;
  tests/node_live.rs replays the same bag with the same parameters and compares.

Every process this script starts it stops by its PID (`run_interop.stop`: SIGTERM, then SIGKILL).
Writes one JSON object to --out: the peer's observations, each node's exit code, summary and log tail.
"""
import argparse
import json
import math
import os
import subprocess
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import Log
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from run_interop import stop

NS = 1_000_000_000
ARGS = None  # the parsed command line (cases that start nodes of their own use it)


def stamp_ns(st):
    return st.sec * NS + st.nanosec


def level(v):
    """DiagnosticStatus.level (a `byte`: bytes of length 1 in rclpy) as an int."""
    return v[0] if isinstance(v, (bytes, bytearray)) else int(v)


def set_stamp(st, ns):
    st.sec, st.nanosec = ns // NS, ns % NS


def pose_at(t_s, frame, ns):
    msg = PoseStamped()
    set_stamp(msg.header.stamp, ns)
    msg.header.frame_id = frame
    msg.pose.position.x = 2.0 * math.cos(0.8 * t_s)
    msg.pose.position.y = 2.0 * math.sin(0.8 * t_s)
    msg.pose.position.z = 1.0 + 0.1 * t_s
    msg.pose.orientation.w = 1.0
    return msg


def wait_matched(node, pubs, timeout):
    """Spins until every publisher has a subscriber (or timeout); returns True when matched."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(p.get_subscription_count() > 0 for p in pubs):
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return False


def spin_for(node, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)


def record(node, msg_type, topic, convert):
    """Subscribes to `topic` (reliable, depth 1000); returns the list that collects `convert(msg)`."""
    out = []
    node.create_subscription(msg_type, topic, lambda m: out.append(convert(m)), QoSProfile(depth=1000))
    return out


def publish_poses(node, pub, seconds, frame_of):
    """Publishes the circling pose at 50 Hz, stamped on the host clock, for `seconds`, spinning in
    between; `frame_of(t)` gives the frame_id at t s. Returns the set of frames sent."""
    t0 = time.monotonic()
    k = 0
    frames = set()
    while time.monotonic() - t0 < seconds:
        t = time.monotonic() - t0
        frames.add(frame_of(t))
        pub.publish(pose_at(t, frame_of(t), time.time_ns()))
        k += 1
        end = t0 + k * 0.02
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=max(0.0, end - time.monotonic()))
    return frames


def case_sim_time(node, obs):
    clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    pose_pub = node.create_publisher(PoseStamped, "/sim/pose", QoSProfile(depth=10))
    phase = ["run"]
    paths = record(node, Path, "/sim/predicted_path",
                   lambda m: {"stamp": stamp_ns(m.header.stamp), "wall": time.monotonic(), "phase": phase[0],
                              "n": len(m.poses)})
    diags = record(node, DiagnosticArray, "/diagnostics",
                   lambda m: {"stamp": stamp_ns(m.header.stamp), "phase": phase[0],
                              "levels": [level(s.level) for s in m.status], "names": [s.name for s in m.status]})
    obs["matched"] = wait_matched(node, [pose_pub], 20)
    obs["clock_matched"] = wait_matched(node, [clock_pub], 2)
    speed, start_ns = 0.25, 100 * NS
    sim_ns = start_ns
    next_pose = sim_ns
    pose_every = NS // 50

    def run(wall_s, publish_poses):
        nonlocal sim_ns, next_pose
        t0, sim0 = time.monotonic(), sim_ns
        while time.monotonic() - t0 < wall_s:
            if publish_poses:
                sim_ns = sim0 + int((time.monotonic() - t0) * speed * NS)
            c = Clock()
            set_stamp(c.clock, sim_ns)
            clock_pub.publish(c)
            while publish_poses and next_pose <= sim_ns:
                pose_pub.publish(pose_at((next_pose - start_ns) / NS, "map", next_pose))
                next_pose += pose_every
            rclpy.spin_once(node, timeout_sec=0.01)

    run(10.0, True)
    obs["pause_start_sim_ns"] = sim_ns
    phase[0] = "pause"
    run(3.0, False)
    phase[0] = "resumed"
    obs["resume_sim_ns"] = sim_ns
    run(8.0, True)
    obs["end_sim_ns"] = sim_ns
    phase[0] = "after"
    spin_for(node, 0.5)
    obs["paths"] = paths
    obs["diagnostics"] = diags


def case_rosout(node, obs):
    pose_pub = node.create_publisher(PoseStamped, "/fr/pose", QoSProfile(depth=10))
    logs = record(node, Log, "/rosout",
                  lambda m: {"level": m.level, "name": m.name, "msg": m.msg, "file": m.file,
                             "function": m.function, "line": m.line, "stamp": stamp_ns(m.stamp)})
    obs["matched"] = wait_matched(node, [pose_pub], 20)
    frames = publish_poses(node, pose_pub, 8.0, lambda t: "map" if t < 4.0 else "odom")
    spin_for(node, 1.0)
    obs["switched"] = frames == {"map", "odom"}
    obs["logs"] = logs


def case_two_names(node, obs):
    pose_pub = node.create_publisher(PoseStamped, "/uav/pose", QoSProfile(depth=10))
    arrays = record(node, DiagnosticArray, "/diagnostics",
                    lambda m: [{"name": s.name, "level": level(s.level), "message": s.message,
                                "hardware_id": s.hardware_id} for s in m.status])
    obs["matched"] = wait_matched(node, [pose_pub], 20)
    publish_poses(node, pose_pub, 8.0, lambda t: "map")
    spin_for(node, 1.5)
    obs["arrays"] = arrays


def case_clock_loop(node, obs):
    clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    pose_pub = node.create_publisher(PoseStamped, "/loop/pose", QoSProfile(depth=10))
    lap = [0]
    paths = record(node, Path, "/loop/predicted_path",
                   lambda m: {"stamp": stamp_ns(m.header.stamp), "lap": lap[0]})
    obs["matched"] = wait_matched(node, [pose_pub, clock_pub], 20)
    start_ns = 100 * NS
    for k in (1, 2):
        lap[0] = k
        t0, next_pose = time.monotonic(), start_ns
        while time.monotonic() - t0 < 4.0:
            sim_ns = start_ns + int((time.monotonic() - t0) * NS)
            c = Clock()
            set_stamp(c.clock, sim_ns)
            clock_pub.publish(c)
            while next_pose <= sim_ns:
                pose_pub.publish(pose_at((next_pose - start_ns) / NS, "map", next_pose))
                next_pose += NS // 50
            rclpy.spin_once(node, timeout_sec=0.005)
    lap[0] = 3
    spin_for(node, 0.5)
    obs["paths"] = paths


REPLAY_LIVE_PARAMS = ["-p", "obstacle_topics:=['/uav/pose']", "-p", "use_sim_time:=true",
                      "-p", "prediction_period:=0.1", "-p", "stale_timeout:=1.0", "-p", "horizon:=2.0"]


def case_replay_live(node, obs):
    from mcap.reader import make_reader

    bag = os.path.join(ARGS.work, "bag")
    sim = subprocess.run([ARGS.node, "simulate", "--scenario", "uav_takeoff_circle", "--out", bag,
                          "--duration", "12", "--rate", "50", "--noise", "0.01", "--seed", "7"],
                         capture_output=True, text=True, timeout=60)
    obs["simulate_exit"] = sim.returncode
    obs["simulate_err"] = sim.stderr[-1000:]
    files = [f for f in os.listdir(bag) if f.endswith(".mcap")]
    with open(os.path.join(bag, files[0]), "rb") as f:
        msgs = [(m.log_time, c.topic, bytes(m.data)) for _, c, m in make_reader(f).iter_messages(log_time_order=True)
                if c.topic == "/uav/pose"]
    obs["bag_messages"] = len(msgs)
    obs["params"] = REPLAY_LIVE_PARAMS
    clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    pose_pub = node.create_publisher(PoseStamped, "/uav/pose", QoSProfile(depth=100))
    paths = record(node, Path, "/uav/predicted_path",
                   lambda m: {"stamp": stamp_ns(m.header.stamp),
                              "p": [[q.pose.position.x, q.pose.position.y, q.pose.position.z] for q in m.poses]})
    obs["matched"] = wait_matched(node, [pose_pub, clock_pub], 20)

    def clock(ns):
        c = Clock()
        set_stamp(c.clock, ns)
        clock_pub.publish(c)

    first = msgs[0][0]
    clock(first - NS // 2)
    spin_for(node, 0.5)
    t0 = time.monotonic()
    for log_ns, _, data in msgs:
        due = t0 + (log_ns - first) / NS
        while time.monotonic() < due:
            rclpy.spin_once(node, timeout_sec=max(0.0, min(0.005, due - time.monotonic())))
        clock(log_ns)
        # Let the /clock sample reach the node before the message it stamps.
        time.sleep(0.004)
        pose_pub.publish(data)
    last = msgs[-1][0]
    t1 = time.monotonic()
    while time.monotonic() - t1 < 2.0:
        clock(last + int((time.monotonic() - t1) * NS))
        spin_for(node, 0.01)
    spin_for(node, 0.5)
    obs["paths"] = paths
    obs["topics"] = sorted([t, ty] for t, tys in node.get_topic_names_and_types() for ty in tys
                           if any(n == "obstacle_forecaster" for n in
                                  [i.node_name for i in node.get_publishers_info_by_topic(t)]))


def start_node(name, ros_args):
    """Starts one more node process (its log in the work directory); `stop` it by PID."""
    log = open(os.path.join(ARGS.work, f"node_{name}.log"), "w")
    p = subprocess.Popen([ARGS.node, "run", "--run-for", str(ARGS.timeout), "--ros-args"] + ros_args,
                         stdout=log, stderr=subprocess.STDOUT)
    log.close()
    return p


def wait_exit(node, p, seconds):
    """Spins until process `p` ends (its exit code) or `seconds` pass (None)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end and p.poll() is None:
        rclpy.spin_once(node, timeout_sec=0.05)
    return p.poll()


def log_of(name):
    with open(os.path.join(ARGS.work, f"node_{name}.log")) as f:
        return f.read()[-2000:]


def case_same_name(node, obs):
    procs = []
    try:
        # An rclpy node already holds the default name: the node must not start.
        dup = rclpy.create_node("obstacle_forecaster")
        spin_for(node, 1.0)
        t = time.monotonic()
        p = start_node("vs_rclpy", ["-p", "obstacle_topics:=['/d/pose']"])
        procs.append(p)
        obs["vs_rclpy_exit"] = wait_exit(node, p, 20)
        obs["vs_rclpy_s"] = time.monotonic() - t
        obs["vs_rclpy_log"] = log_of("vs_rclpy")
        dup.destroy_node()
        # Two of ours: the second refuses, the first keeps running.
        args = ["-p", "obstacle_topics:=['/d/pose']", "-r", "__node:=fc_dup", "-r", "__ns:=/live"]
        first = start_node("first", args)
        procs.append(first)
        spin_for(node, 4.0)
        second = start_node("second", args)
        procs.append(second)
        obs["second_exit"] = wait_exit(node, second, 20)
        obs["second_log"] = log_of("second")
        obs["first_running"] = first.poll() is None
        obs["first_exit"] = stop(first)
        obs["first_log"] = log_of("first")
    finally:
        for p in procs:
            stop(p, grace=3)


CASES = {
    "sim_time": (case_sim_time, [
        ("sim", ["-p", "obstacle_topics:=['/sim/pose']", "-p", "use_sim_time:=true", "-p", "stale_timeout:=1.0",
                 "-p", "prediction_period:=0.1", "-p", "diagnostics_period:=0.5", "-p", "horizon:=1.0"])]),
    "rosout": (case_rosout, [
        ("rosout", ["-p", "obstacle_topics:=['/fr/pose']", "-r", "__node:=fc_rosout", "-r", "__ns:=/live"])]),
    "same_name": (case_same_name, []),
    "clock_loop": (case_clock_loop, [
        ("loop", ["-p", "obstacle_topics:=['/loop/pose']", "-p", "use_sim_time:=true", "-p", "stale_timeout:=1.0",
                  "-p", "prediction_period:=0.1"])]),
    "replay_live": (case_replay_live, [("replay", REPLAY_LIVE_PARAMS)]),
    "two_names": (case_two_names, [
        ("a", ["-p", "obstacle_topics:=['/uav/pose']", "-p", "diagnostics_period:=0.5", "-p", "stale_timeout:=5.0", "-r", "__node:=fc_a"]),
        ("b", ["-p", "obstacle_topics:=['/uav/pose']", "-p", "diagnostics_period:=0.5", "-p", "stale_timeout:=5.0", "-r", "__node:=fc_b"])]),
}


def main(cases=None):
    """Runs one case of `cases` (default: this module's) as the command line says."""
    cases = cases or CASES
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", required=True, choices=sorted(cases))
    ap.add_argument("--node", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--timeout", type=float, default=90)
    a = ap.parse_args()
    global ARGS
    ARGS = a
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="19")
    case, nodes = cases[a.case]
    procs, logs = {}, {}
    result = {"case": a.case}
    try:
        for name, ros_args in nodes:
            logs[name] = open(os.path.join(a.work, f"node_{name}.log"), "w")
            procs[name] = subprocess.Popen(
                [a.node, "run", "--summary", os.path.join(a.work, f"summary_{name}.json"), "--run-for",
                 str(a.timeout), "--ros-args"] + ros_args,
                stdout=logs[name], stderr=subprocess.STDOUT)
        rclpy.init()
        peer = rclpy.create_node("live_peer")
        obs = {}
        try:
            case(peer, obs)
        finally:
            result["peer"] = obs
            peer.destroy_node()
            rclpy.shutdown()
        for name, p in procs.items():
            result[f"exit_{name}"] = stop(p)
    finally:
        for p in procs.values():
            stop(p, grace=3)
        for f in logs.values():
            f.close()
    for name in procs:
        try:
            with open(os.path.join(a.work, f"summary_{name}.json")) as f:
                result[f"summary_{name}"] = json.load(f)
        except (OSError, ValueError) as e:
            result[f"summary_{name}"] = {"error": str(e)}
        with open(os.path.join(a.work, f"node_{name}.log")) as f:
            result[f"log_{name}"] = f.read()[-4000:]
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
