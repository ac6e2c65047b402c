"""An independent DDS peer (Eclipse Cyclone DDS, Python) that reads /uav/forecast.

It declares the struct `obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_` from the field list of
msg_schemas/msg/ObstacleForecast.msg (no ROS libraries involved), subscribes reliably to `rt/uav/forecast`
and checks each sample: finite numbers, consistent lengths (stamps = poses, 9 covariance values per pose),
stamps one time_step apart starting one step after header.stamp, a known status.
When it has seen `--want` valid forecasts it writes them (summary) to `--confirm FILE`, then keeps
listening until `--until FILE` exists or `--timeout` s pass, and writes the final summary there.
"""
import argparse
import json
import math
import os
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, sequence, uint8, uint32
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
@final
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
@final
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: int32
    nanosec: uint32


@dataclass
@final
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
@final
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
@final
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
@final
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
@final
class ObstacleForecast(IdlStruct, typename="obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_"):
    header: Header
    obstacle_id: str
    status: uint8
    status_text: str
    time_step: Duration
    stamps: sequence[Time]
    poses: sequence[Pose]
    position_covariance: sequence[float64]
    band50_radius: sequence[float64]
    band90_radius: sequence[float64]
    member_count: uint32
    window_length: float64
    window_samples: uint32
    tau: float64
    nu: float64
    model: str
    fit_time: float64


STATUS = {0: "ok", 1: "fallback_hold", 2: "fallback_cv", 3: "fallback_ca", 4: "insufficient_data", 5: "stale",
          6: "diverged"}


def ns(t):
    return t.sec * 1_000_000_000 + t.nanosec


def check(m):
    """Returns a list of problems with one forecast (empty when it is valid)."""
    bad = []
    n = len(m.poses)
    nums = [m.window_length, m.tau, m.nu, m.fit_time] + list(m.position_covariance) + list(m.band50_radius) \
        + list(m.band90_radius)
    for p in m.poses:
        nums += [p.position.x, p.position.y, p.position.z, p.orientation.w]
    if not all(math.isfinite(v) for v in nums):
        bad.append("non-finite number")
    if STATUS.get(m.status) != m.status_text:
        bad.append("status %d / %r" % (m.status, m.status_text))
    if m.status_text == "stale":
        return bad
    if n == 0 or len(m.stamps) != n or len(m.position_covariance) != 9 * n or len(m.band90_radius) != n:
        bad.append("lengths poses %d stamps %d cov %d" % (n, len(m.stamps), len(m.position_covariance)))
    step = ns(m.time_step)
    prev = ns(m.header.stamp)
    for s in m.stamps:
        if abs(ns(s) - prev - step) > 1000:
            bad.append("stamps not one time_step apart")
            break
        prev = ns(s)
    if m.obstacle_id != "uav" or m.header.frame_id != "map":
        bad.append("id %r frame %r" % (m.obstacle_id, m.header.frame_id))
    if m.member_count < 1:
        bad.append("member_count 0")
    return bad


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--want", type=int, default=10)
    ap.add_argument("--confirm", required=True)
    ap.add_argument("--until", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--timeout", type=float, default=60)
    a = ap.parse_args()
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    topic = Topic(dp, "rt/uav/forecast", ObstacleForecast)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.History.KeepLast(50),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    reader = DataReader(dp, topic, qos=qos)
    got, problems, statuses, models, members = 0, [], {}, 0, set()
    confirmed = False
    t0 = time.time()
    while time.time() - t0 < a.timeout and not os.path.exists(a.until):
        for m in reader.take(N=50):
            if not isinstance(m, ObstacleForecast):
                continue
            got += 1
            p = check(m)
            if p:
                problems.append(p)
            statuses[m.status_text] = statuses.get(m.status_text, 0) + 1
            models += bool(m.model)
            members.add(int(m.member_count))
        summary = {"received": got, "problems": problems[:5], "n_problems": len(problems), "statuses": statuses,
                   "with_model": models, "member_counts": sorted(members)}
        if not confirmed and got - len(problems) >= a.want:
            with open(a.confirm, "w") as f:
                json.dump(summary, f)
            confirmed = True
        time.sleep(0.02)
    with open(a.out, "w") as f:
        json.dump(summary if got else {"received": 0}, f)


if __name__ == "__main__":
    main()
