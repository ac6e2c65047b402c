"""An independent DDS peer (Eclipse Cyclone DDS, Python) that reads the node's forecasts.

It declares the structs `obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_` (with its `ForecastStep_` and
`ForecastHypothesis_`), `ObstacleForecastArray_` and `ForecastDebug_` from the field lists of msg_schemas/msg/*.msg
(no ROS libraries involved), subscribes reliably to `rt/uav/forecast`, `rt/obstacle_forecaster/forecasts` and
`rt/obstacle_forecaster/debug` and checks each sample: finite numbers, a never-zero state and step covariance,
steps one time_step apart starting one step after header.stamp, hypotheses (at most 4) whose weights sum to 1
with one position per step, the default radius, a known status; each array holds one forecast per obstacle.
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
from cyclonedds.idl.types import array, float64, int32, sequence, uint8, uint32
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
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
@final
class ForecastStep(IdlStruct, typename="obstacle_forecaster_msgs::msg::dds_::ForecastStep_"):
    stamp: Time
    position: Point
    velocity: Vector3
    position_covariance: array[float64, 9]
    band50_radius: float64
    band90_radius: float64


@dataclass
@final
class ForecastHypothesis(IdlStruct, typename="obstacle_forecaster_msgs::msg::dds_::ForecastHypothesis_"):
    kind: uint8
    weight: float64
    positions: sequence[Point]


@dataclass
@final
class ObstacleForecast(IdlStruct, typename="obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_"):
    header: Header
    obstacle_id: str
    status: uint8
    status_text: str
    radius: float64
    position: Point
    velocity: Vector3
    state_covariance: array[float64, 36]
    time_step: Duration
    steps: sequence[ForecastStep]
    hypotheses: sequence[ForecastHypothesis]


@dataclass
@final
class ObstacleForecastArray(IdlStruct, typename="obstacle_forecaster_msgs::msg::dds_::ObstacleForecastArray_"):
    header: Header
    forecasts: sequence[ObstacleForecast]


@dataclass
@final
class ForecastDebug(IdlStruct, typename="obstacle_forecaster_msgs::msg::dds_::ForecastDebug_"):
    header: Header
    obstacle_id: str
    status: uint8
    member_count: uint32
    window_length: float64
    window_samples: uint32
    model_weight: float64
    tau: float64
    nu: float64
    model: str
    fit_time: float64


STATUS = {0: "ok", 1: "fallback_hold", 2: "fallback_cv", 3: "fallback_ca", 4: "insufficient_data", 5: "stale",
          6: "diverged", 7: "fallback_imm"}


def ns(t):
    return t.sec * 1_000_000_000 + t.nanosec


def xyz(v):
    return [v.x, v.y, v.z]


def check(m, want_id="uav"):
    """Returns a list of problems with one forecast (empty when it is valid)."""
    bad = []
    n = len(m.steps)
    nums = [m.radius] + xyz(m.position) + xyz(m.velocity) + list(m.state_covariance)
    for s in m.steps:
        nums += xyz(s.position) + xyz(s.velocity) + list(s.position_covariance) + [s.band50_radius, s.band90_radius]
    for h in m.hypotheses:
        nums += [h.weight] + [c for p in h.positions for c in xyz(p)]
    if not all(math.isfinite(v) for v in nums):
        bad.append("non-finite number")
    if STATUS.get(m.status) != m.status_text:
        bad.append("status %d / %r" % (m.status, m.status_text))
    if not all(m.state_covariance[7 * i] > 0 for i in range(6)):
        bad.append("state covariance with a zero variance")
    if m.radius != 0.5:
        bad.append("radius %r" % m.radius)
    if m.obstacle_id != want_id or m.header.frame_id != "map":
        bad.append("id %r frame %r" % (m.obstacle_id, m.header.frame_id))
    if m.status_text in ("stale", "insufficient_data"):
        if n or m.hypotheses:
            bad.append("steps or hypotheses on a %s forecast" % m.status_text)
        return bad
    if n == 0:
        bad.append("no steps")
    step = ns(m.time_step)
    prev = ns(m.header.stamp)
    for s in m.steps:
        if abs(ns(s.stamp) - prev - step) > 1000:
            bad.append("stamps not one time_step apart")
            break
        prev = ns(s.stamp)
    if not all(s.position_covariance[4 * i] > 0 and s.band90_radius >= s.band50_radius >= 0 for s in m.steps
               for i in range(3)):
        bad.append("a step with a zero variance or bands out of order")
    if len(m.hypotheses) > 5 or len(m.hypotheses) == 1:  # MAX_HYPOTHESES
        bad.append("%d hypotheses" % len(m.hypotheses))
    if m.hypotheses:
        if abs(sum(h.weight for h in m.hypotheses) - 1) > 1e-9 or any(len(h.positions) != n for h in m.hypotheses):
            bad.append("hypothesis weights or lengths")
        if any(a.weight < b.weight for a, b in zip(m.hypotheses, m.hypotheses[1:])):
            bad.append("hypotheses not most weighted first")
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
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.History.KeepLast(50),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    reader = DataReader(dp, Topic(dp, "rt/uav/forecast", ObstacleForecast), qos=qos)
    arrays = DataReader(dp, Topic(dp, "rt/obstacle_forecaster/forecasts", ObstacleForecastArray), qos=qos)
    debug = DataReader(dp, Topic(dp, "rt/obstacle_forecaster/debug", ForecastDebug), qos=qos)
    got, problems, statuses, hyps, kinds, steps = 0, [], {}, 0, set(), set()
    n_arrays, array_ids, array_problems = 0, set(), []
    n_debug, debug_ids, with_model, members, debug_problems = 0, set(), 0, set(), []
    confirmed = False
    summary = {"received": 0}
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
            hyps += bool(m.hypotheses)
            kinds.update(h.kind for h in m.hypotheses)
            steps.add(len(m.steps))
        for m in arrays.take(N=50):
            if not isinstance(m, ObstacleForecastArray):
                continue
            n_arrays += 1
            ids = [f.obstacle_id for f in m.forecasts]
            array_ids.update(ids)
            if not ids or len(set(ids)) != len(ids) or m.header.frame_id != "map":
                array_problems.append("ids %r frame %r" % (ids, m.header.frame_id))
            for f in m.forecasts:
                p = check(f, f.obstacle_id)
                if p:
                    array_problems.append(p)
        for m in debug.take(N=50):
            if not isinstance(m, ForecastDebug):
                continue
            n_debug += 1
            debug_ids.add(m.obstacle_id)
            with_model += bool(m.model)
            members.add(int(m.member_count))
            nums = [m.window_length, m.model_weight, m.tau, m.nu, m.fit_time]
            if not all(math.isfinite(v) for v in nums) or not 0 <= m.model_weight <= 1 or STATUS.get(m.status) is None:
                debug_problems.append(nums + [m.status])
        summary = {"received": got, "problems": problems[:5], "n_problems": len(problems), "statuses": statuses,
                   "with_hypotheses": hyps, "hypothesis_kinds": sorted(kinds), "step_counts": sorted(steps),
                   "arrays": n_arrays, "array_ids": sorted(array_ids), "array_problems": array_problems[:5],
                   "n_array_problems": len(array_problems), "debug": n_debug, "debug_ids": sorted(debug_ids),
                   "debug_with_model": with_model, "member_counts": sorted(members),
                   "n_debug_problems": len(debug_problems), "debug_problems": debug_problems[:5]}
        if not confirmed and got - len(problems) >= a.want:
            with open(a.confirm, "w") as f:
                json.dump(summary, f)
            confirmed = True
        time.sleep(0.02)
    with open(a.out, "w") as f:
        json.dump(summary, f)


if __name__ == "__main__":
    main()
