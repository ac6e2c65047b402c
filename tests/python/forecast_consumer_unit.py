"""Unit tests of examples/forecast_consumer.py against synthetic forecasts built with the generated
Python type obstacle_forecaster_msgs.msg.ObstacleForecast (run by tests/rosidl_msgs.rs with the
environment of scripts/build_msgs.sh: `python -m unittest forecast_consumer_unit`)."""
import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples"))

import forecast_consumer as fcm  # noqa: E402
from obstacle_forecaster_msgs.msg import ForecastStep, ObstacleForecast  # noqa: E402

NS = 1_000_000_000
T0 = 1_700_000_000 * NS  # header.stamp of the synthetic forecasts
DT = NS // 10  # 0.1 s steps


def set_stamp(st, ns):
    st.sec, st.nanosec = ns // NS, ns % NS


def forecast(path, cov=None, radius=0.5, stamp=T0, n=20, status="ok"):
    """An ObstacleForecast whose step k (stamp + (k+1) DT) is at path((k+1) DT / NS) with covariance
    `cov` (3x3; default 1 cm^2 isotropic)."""
    m = ObstacleForecast()
    set_stamp(m.header.stamp, stamp)
    m.header.frame_id = "map"
    m.obstacle_id = "obs"
    m.status = ObstacleForecast.STATUS_OK
    m.status_text = status
    m.radius = radius
    m.time_step.nanosec = DT
    c = np.eye(3) * 1e-4 if cov is None else np.asarray(cov, float)
    for k in range(n):
        s = ForecastStep()
        t = (k + 1) * DT
        set_stamp(s.stamp, stamp + t)
        s.position.x, s.position.y, s.position.z = (float(v) for v in path(t / NS))
        s.position_covariance = c.reshape(9).tolist()
        s.band50_radius, s.band90_radius = 0.01, 0.02
        m.steps.append(s)
    return m


# The ego crosses from (-2, 0, 1) to (2, 0, 1) in 2 s (2 m/s along x), radius 0.5 m.
EGO = fcm.EgoTrajectory([(0.0, -2.0, 0.0, 1.0), (2.0, 2.0, 0.0, 1.0)], 0.5)


class EgoTrajectoryTest(unittest.TestCase):
    def test_interpolates_linearly_and_holds_the_last_waypoint_at_the_end(self):
        e = fcm.EgoTrajectory([(0, 0, 0, 0), (1, 1, 0, 0), (3, 1, 2, 0)], 0.3)
        np.testing.assert_allclose(e.at(0.5), [0.5, 0, 0])
        np.testing.assert_allclose(e.at(2.0), [1, 1, 0])
        np.testing.assert_allclose(e.at(3.0), [1, 2, 0])
        self.assertEqual(e.span, (0.0, 3.0))

    def test_parses_text_with_or_without_z(self):
        e = fcm.EgoTrajectory.parse("0,1,2;1,3,4,5", 0.2)
        np.testing.assert_allclose(e.points, [[1, 2, 0], [3, 4, 5]])

    def test_refuses_bad_waypoints_with_a_message(self):
        for bad in ([], [(0, 1)], [(0, 0, 0), (0, 1, 1)], [(0, float("nan"), 0)]):
            with self.assertRaises(ValueError):
                fcm.EgoTrajectory(bad, 0.5)
        with self.assertRaises(ValueError):
            fcm.EgoTrajectory([(0, 0, 0)], -1.0)


class DistanceTest(unittest.TestCase):
    def test_matches_a_dense_sampling_of_the_surface(self):
        rng = np.random.default_rng(3)
        for _ in range(20):
            a = rng.normal(size=(3, 3))
            c = a @ a.T + 1e-3 * np.eye(3)
            d = rng.normal(size=3) * 4
            got = fcm.distance_to_ellipsoid(d, c, 6.251)
            u = rng.normal(size=(200_000, 3))
            u /= np.linalg.norm(u, axis=1)[:, None]
            surface = u @ np.linalg.cholesky(6.251 * c).T
            inside = d @ np.linalg.solve(c, d) <= 6.251
            want = 0.0 if inside else np.min(np.linalg.norm(surface - d, axis=1))
            self.assertAlmostEqual(got, want, delta=2e-3 * (1 + want))
            self.assertGreaterEqual(got, 0.0)

    def test_axis_aligned_and_flat_ellipsoids(self):
        c = np.diag([1.0, 4.0, 0.0])  # semi-axes 1, 2, 0 at chi2 = 1
        self.assertEqual(fcm.distance_to_ellipsoid([0.5, 1.0, 0.0], c, 1.0), 0.0)
        self.assertAlmostEqual(fcm.distance_to_ellipsoid([3.0, 0.0, 0.0], c, 1.0), 2.0, places=9)
        self.assertAlmostEqual(fcm.distance_to_ellipsoid([0.0, 0.0, 2.0], c, 1.0), 2.0, places=9)
        self.assertAlmostEqual(fcm.distance_to_ellipsoid([1.0, 0.0, 2.0], c, 1.0), 2.0, places=9)
        self.assertAlmostEqual(fcm.distance_to_ellipsoid([3.0, 4.0, 0.0], np.zeros((3, 3)), 6.251), 5.0)


class FirstConflictTest(unittest.TestCase):
    def test_an_obstacle_crossing_the_path_is_flagged_at_the_first_touching_step(self):
        # Down the y axis at 1 m/s, at the origin at t = 1 s: where the ego is at t = 1 s.
        fc = forecast(lambda t: (0.0, 1.0 - t, 1.0))
        r = fcm.first_conflict(fc, EGO, T0)
        self.assertEqual(r["result"], "conflict", r)
        # Centres are sqrt(4 (t-1)^2 + (t-1)^2) = sqrt(5)|t-1| apart; keep-out 1 m (+ 2.5 cm of the
        # ellipsoid): first at |t-1| <= 1.025/sqrt(5) = 0.458 s, i.e. the step at t = 0.6 s.
        self.assertAlmostEqual(r["lead_s"], 0.6, places=9)
        self.assertEqual(r["step"], 5)
        self.assertEqual(r["stamp_ns"], T0 + 6 * DT)
        self.assertLessEqual(r["clearance_m"], 0.0)

    def test_an_obstacle_passing_two_metres_outside_the_path_is_clear(self):
        # Parallel to the ego, 2 m to its side: the keep-out (radii 1 m + the 90 % ellipsoid) never
        # reaches the ego.
        fc = forecast(lambda t: (-2.0 + 2.0 * t, 2.0, 1.0), cov=np.eye(3) * 0.01)
        r = fcm.first_conflict(fc, EGO, T0)
        self.assertEqual(r["result"], "clear", r)
        self.assertEqual(r["checked"], 20)

    def test_the_90_percent_region_counts_beside_the_radius(self):
        # 1.5 m to the side: clear with 1 cm^2, in conflict when sigma = 0.3 m (90 % semi-axis
        # sqrt(6.251) * 0.3 = 0.75 m > 0.5 m left after the radii).
        side = lambda t: (-2.0 + 2.0 * t, 1.5, 1.0)  # noqa: E731
        self.assertEqual(fcm.first_conflict(forecast(side), EGO, T0)["result"], "clear")
        r = fcm.first_conflict(forecast(side, cov=np.eye(3) * 0.09), EGO, T0)
        self.assertEqual(r["result"], "conflict")
        self.assertAlmostEqual(r["clearance_m"], 1.5 - 0.3 * math.sqrt(6.251) - 1.0, places=6)
        # An elongated covariance along x only does not reach 1.5 m across.
        r = fcm.first_conflict(forecast(side, cov=np.diag([1.0, 1e-4, 1e-4])), EGO, T0)
        self.assertEqual(r["result"], "clear")

    def test_the_radius_of_the_message_is_used(self):
        side = lambda t: (-2.0 + 2.0 * t, 1.5, 1.0)  # noqa: E731
        self.assertEqual(fcm.first_conflict(forecast(side, radius=1.1), EGO, T0)["result"], "conflict")

    def test_delay_is_compensated_from_the_absolute_stamps(self):
        # A stationary obstacle at x = 0: the ego reaches it 0.75 s after starting (keep-out 1 m
        # + 2.5 cm ellipsoid: x = -1.025, t = 0.4875 s -> the step at or after it).
        still = lambda t: (0.0, 0.0, 1.0)  # noqa: E731
        for delay_ms in (0, 300, 700):
            now = T0 + delay_ms * 1_000_000
            r = fcm.first_conflict(forecast(still, n=40), EGO, now)
            self.assertEqual(r["result"], "conflict", r)
            # The steps before `now` are skipped; the ego starts at `now`, so the conflict is at the
            # first step with lead >= 0.4875 s, whatever the delay.
            self.assertGreaterEqual(r["lead_s"], 0.4875)
            self.assertLess(r["lead_s"], 0.4875 + 0.1)
            self.assertAlmostEqual(r["delay_s"], delay_ms / 1000)
        # Received after the forecast's last step: nothing to check.
        r = fcm.first_conflict(forecast(still, n=5), EGO, T0 + 2 * NS)
        self.assertEqual(r["result"], "unknown")

    def test_planar_mode_ignores_height(self):
        above = lambda t: (0.0, 0.0, 4.0)  # noqa: E731
        self.assertEqual(fcm.first_conflict(forecast(above), EGO, T0)["result"], "clear")
        self.assertEqual(fcm.first_conflict(forecast(above), EGO, T0, planar=True)["result"], "conflict")

    def test_no_steps_or_bad_numbers_are_unknown_not_clear(self):
        stale = forecast(lambda t: (0, 0, 0), n=0, status="stale")
        r = fcm.first_conflict(stale, EGO, T0)
        self.assertEqual((r["result"], r["checked"]), ("unknown", 0))
        bad = forecast(lambda t: (5.0, 5.0, 5.0))
        bad.steps[3].position_covariance = [float("nan")] * 9
        self.assertEqual(fcm.first_conflict(bad, EGO, T0)["result"], "unknown")


if __name__ == "__main__":
    unittest.main()
