//! Missions: a sequence of segments (idle, takeoff, hover, go-to, circle, figure-eight, land)
//! turned into a reference trajectory — position, velocity, acceleration and jerk in `map`
//! (ENU, z up, m and s) — for the position controller.
//!
//! Each segment starts where the previous one's reference ended. Straight legs are flown at
//! constant speed, so the reference velocity jumps at each corner (that is what makes the
//! quadrotor overshoot and bank, as the fdcl-gwu flights of the seed data do). A circle or a
//! figure-eight begins with a straight approach from the current reference to its first point.

use super::SimError;

/// Height the landing reference descends to (below the ground, so contact is certain), m.
const LAND_TARGET_Z: f64 = -0.1;

/// One part of a mission. Positions are in `map` (ENU), m; speeds in m/s; times in s.
#[derive(Clone, Debug, PartialEq)]
pub enum Segment {
    /// Motors off, on the ground, for `duration_s`.
    Idle { duration_s: f64 },
    /// Climb vertically to `altitude_m` at `speed_mps`.
    Takeoff { altitude_m: f64, speed_mps: f64 },
    /// Hold the current reference position for `duration_s`.
    Hover { duration_s: f64 },
    /// Fly a straight line to `to` at constant `speed_mps`.
    GoTo { to: [f64; 3], speed_mps: f64 },
    /// Approach `centre + (radius, 0, 0)` in a straight line at `approach_speed_mps`, then circle
    /// counter-clockwise (seen from above) at `speed_mps` for `turns` turns (may be infinite).
    Circle {
        centre: [f64; 3],
        radius_m: f64,
        speed_mps: f64,
        turns: f64,
        approach_speed_mps: f64,
    },
    /// Approach `centre`, then fly the lemniscate of Gerono
    /// `centre + (a sin θ, (a/2) sin 2θ, 0)`, θ = 2π t / `period_s`, for `turns` periods.
    Figure8 {
        centre: [f64; 3],
        half_width_m: f64,
        period_s: f64,
        turns: f64,
        approach_speed_mps: f64,
    },
    /// Descend vertically at `speed_mps` until the ground; the motors stop on contact.
    Land { speed_mps: f64 },
}

/// What the controller is asked to do at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Desired position, m.
    pub p: [f64; 3],
    /// Desired velocity, m/s.
    pub v: [f64; 3],
    /// Desired acceleration, m/s².
    pub a: [f64; 3],
    /// Desired jerk, m/s³.
    pub j: [f64; 3],
    /// Desired heading (yaw from +x towards +y), rad.
    pub yaw: f64,
    /// Motors must be off (idle before takeoff, or landed).
    pub motors_off: bool,
    /// The vehicle is landing: on ground contact it stops its motors for good.
    pub landing: bool,
}

/// A primitive leg with a closed-form reference.
#[derive(Clone, Debug, PartialEq)]
enum Leg {
    Hold {
        p: [f64; 3],
        motors_off: bool,
    },
    Line {
        from: [f64; 3],
        dir: [f64; 3],
        speed: f64,
        landing: bool,
    },
    Circle {
        c: [f64; 3],
        r: f64,
        w: f64,
    },
    Lemniscate {
        c: [f64; 3],
        a: f64,
        w: f64,
    },
}

/// A mission compiled into timed legs.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// (start time s, duration s, leg); durations may be infinite for the last legs.
    legs: Vec<(f64, f64, Leg)>,
    end: [f64; 3],
    ends_landed: bool,
}

fn check(name: &'static str, v: f64, positive: bool) -> Result<(), SimError> {
    if !v.is_finite() || (positive && v <= 0.0) || v < 0.0 {
        return Err(SimError::InvalidMission(format!(
            "{name} must be finite and {}: {v}",
            if positive { "> 0" } else { ">= 0" }
        )));
    }
    Ok(())
}

fn finite3(name: &'static str, v: [f64; 3]) -> Result<(), SimError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(SimError::InvalidMission(format!(
            "{name} must be finite: {v:?}"
        )))
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl Mission {
    /// Compiles `segments` for a vehicle starting at `start` (m). Fails on non-finite or
    /// non-positive speeds, radii, periods or durations.
    pub fn new(start: [f64; 3], segments: &[Segment]) -> Result<Self, SimError> {
        let mut legs = Vec::new();
        let mut t: f64 = 0.0;
        let mut at = start;
        let push_line = |legs: &mut Vec<(f64, f64, Leg)>,
                         t: &mut f64,
                         at: &mut [f64; 3],
                         to: [f64; 3],
                         speed: f64,
                         landing: bool| {
            let d = sub(to, *at);
            let len = norm(d);
            if len > 1e-12 {
                let dir = [d[0] / len, d[1] / len, d[2] / len];
                let dur = len / speed;
                legs.push((
                    *t,
                    dur,
                    Leg::Line {
                        from: *at,
                        dir,
                        speed,
                        landing,
                    },
                ));
                *t += dur;
                *at = to;
            }
        };
        for seg in segments {
            if !t.is_finite() {
                return Err(SimError::InvalidMission(
                    "a segment follows one that never ends".into(),
                ));
            }
            match *seg {
                Segment::Idle { duration_s } => {
                    check("idle duration", duration_s, false)?;
                    legs.push((
                        t,
                        duration_s,
                        Leg::Hold {
                            p: at,
                            motors_off: true,
                        },
                    ));
                    t += duration_s;
                }
                Segment::Takeoff {
                    altitude_m,
                    speed_mps,
                } => {
                    check("takeoff altitude", altitude_m, true)?;
                    check("takeoff speed", speed_mps, true)?;
                    let to = [at[0], at[1], altitude_m];
                    push_line(&mut legs, &mut t, &mut at, to, speed_mps, false);
                }
                Segment::Hover { duration_s } => {
                    check("hover duration", duration_s, false)?;
                    legs.push((
                        t,
                        duration_s,
                        Leg::Hold {
                            p: at,
                            motors_off: false,
                        },
                    ));
                    t += duration_s;
                }
                Segment::GoTo { to, speed_mps } => {
                    check("go-to speed", speed_mps, true)?;
                    finite3("go-to target", to)?;
                    push_line(&mut legs, &mut t, &mut at, to, speed_mps, false);
                }
                Segment::Circle {
                    centre,
                    radius_m,
                    speed_mps,
                    turns,
                    approach_speed_mps,
                } => {
                    finite3("circle centre", centre)?;
                    check("circle radius", radius_m, true)?;
                    check("circle speed", speed_mps, true)?;
                    check("approach speed", approach_speed_mps, true)?;
                    if turns.is_nan() || turns < 0.0 {
                        return Err(SimError::InvalidMission(format!(
                            "circle turns must be >= 0: {turns}"
                        )));
                    }
                    let first = [centre[0] + radius_m, centre[1], centre[2]];
                    push_line(&mut legs, &mut t, &mut at, first, approach_speed_mps, false);
                    let w = speed_mps / radius_m;
                    let dur = turns * std::f64::consts::TAU / w;
                    legs.push((
                        t,
                        dur,
                        Leg::Circle {
                            c: centre,
                            r: radius_m,
                            w,
                        },
                    ));
                    t += dur;
                }
                Segment::Figure8 {
                    centre,
                    half_width_m,
                    period_s,
                    turns,
                    approach_speed_mps,
                } => {
                    finite3("figure-eight centre", centre)?;
                    check("figure-eight half width", half_width_m, true)?;
                    check("figure-eight period", period_s, true)?;
                    check("approach speed", approach_speed_mps, true)?;
                    if turns.is_nan() || turns < 0.0 {
                        return Err(SimError::InvalidMission(format!(
                            "figure-eight turns must be >= 0: {turns}"
                        )));
                    }
                    push_line(
                        &mut legs,
                        &mut t,
                        &mut at,
                        centre,
                        approach_speed_mps,
                        false,
                    );
                    let w = std::f64::consts::TAU / period_s;
                    let dur = turns * period_s;
                    legs.push((
                        t,
                        dur,
                        Leg::Lemniscate {
                            c: centre,
                            a: half_width_m,
                            w,
                        },
                    ));
                    t += dur;
                }
                Segment::Land { speed_mps } => {
                    check("landing speed", speed_mps, true)?;
                    let to = [at[0], at[1], LAND_TARGET_Z];
                    push_line(&mut legs, &mut t, &mut at, to, speed_mps, true);
                }
            }
            if let Some((_, _, leg)) = legs.last() {
                if t.is_finite() {
                    at = leg_end(leg, legs.last().map(|l| l.1).unwrap_or(0.0), at);
                }
            }
        }
        let ends_landed = matches!(
            segments.last(),
            Some(Segment::Land { .. }) | Some(Segment::Idle { .. }) | None
        );
        Ok(Self {
            legs,
            end: at,
            ends_landed,
        })
    }

    /// Total duration of the mission, s (infinite when a segment never ends).
    pub fn duration_s(&self) -> f64 {
        self.legs.last().map(|(t, d, _)| t + d).unwrap_or(0.0)
    }

    /// The reference at mission time `t` (s, from 0). After the last segment the reference holds
    /// its final position (motors off if the mission ended landed or idle).
    pub fn reference(&self, t: f64) -> Reference {
        let idx = self.legs.partition_point(|(t0, _, _)| *t0 <= t);
        if idx > 0 {
            let (t0, dur, leg) = &self.legs[idx - 1];
            if t - t0 < *dur || idx < self.legs.len() {
                return leg_reference(leg, (t - t0).min(*dur));
            }
        }
        if idx == 0 {
            if let Some((_, _, leg)) = self.legs.first() {
                return leg_reference(leg, 0.0);
            }
        }
        let mut r = hold(self.end, self.ends_landed);
        r.landing = self.ends_landed;
        r
    }
}

fn hold(p: [f64; 3], motors_off: bool) -> Reference {
    Reference {
        p,
        v: [0.0; 3],
        a: [0.0; 3],
        j: [0.0; 3],
        yaw: 0.0,
        motors_off,
        landing: false,
    }
}

/// Position at the end of a leg of duration `dur` (for chaining); `at` for holds.
fn leg_end(leg: &Leg, dur: f64, at: [f64; 3]) -> [f64; 3] {
    match leg {
        Leg::Hold { .. } | Leg::Line { .. } => at,
        _ => leg_reference(leg, dur).p,
    }
}

fn leg_reference(leg: &Leg, tau: f64) -> Reference {
    match *leg {
        Leg::Hold { p, motors_off } => hold(p, motors_off),
        Leg::Line {
            from,
            dir,
            speed,
            landing,
        } => {
            let p = [
                from[0] + dir[0] * speed * tau,
                from[1] + dir[1] * speed * tau,
                from[2] + dir[2] * speed * tau,
            ];
            let v = [dir[0] * speed, dir[1] * speed, dir[2] * speed];
            Reference {
                p,
                v,
                a: [0.0; 3],
                j: [0.0; 3],
                yaw: 0.0,
                motors_off: false,
                landing,
            }
        }
        Leg::Circle { c, r, w } => {
            let th = w * tau;
            let (s, co) = th.sin_cos();
            Reference {
                p: [c[0] + r * co, c[1] + r * s, c[2]],
                v: [-r * w * s, r * w * co, 0.0],
                a: [-r * w * w * co, -r * w * w * s, 0.0],
                j: [r * w * w * w * s, -r * w * w * w * co, 0.0],
                yaw: 0.0,
                motors_off: false,
                landing: false,
            }
        }
        Leg::Lemniscate { c, a, w } => {
            let th = w * tau;
            let (s1, c1) = th.sin_cos();
            let (s2, c2) = (2.0 * th).sin_cos();
            Reference {
                p: [c[0] + a * s1, c[1] + 0.5 * a * s2, c[2]],
                v: [a * w * c1, a * w * c2, 0.0],
                a: [-a * w * w * s1, -2.0 * a * w * w * s2, 0.0],
                j: [-a * w * w * w * c1, -4.0 * a * w * w * w * c2, 0.0],
                yaw: 0.0,
                motors_off: false,
                landing: false,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn takeoff_hover_circle_reference_is_continuous_in_position() {
        let m = Mission::new(
            [0.0; 3],
            &[
                Segment::Idle { duration_s: 1.0 },
                Segment::Takeoff {
                    altitude_m: 1.0,
                    speed_mps: 0.5,
                },
                Segment::Hover { duration_s: 1.0 },
                Segment::Circle {
                    centre: [0.0, 0.0, 1.0],
                    radius_m: 1.2,
                    speed_mps: 1.0,
                    turns: 1.0,
                    approach_speed_mps: 1.0,
                },
                Segment::Land { speed_mps: 0.5 },
            ],
        )
        .unwrap();
        // 1 idle + 2 climb + 1 hover + 1.2 approach + 2π·1.2 circle + 2.2 descent
        let want = 1.0 + 2.0 + 1.0 + 1.2 + std::f64::consts::TAU * 1.2 + 2.2;
        assert!((m.duration_s() - want).abs() < 1e-9, "{}", m.duration_s());
        assert!(m.reference(0.5).motors_off);
        assert!(!m.reference(2.0).motors_off);
        let mut prev = m.reference(0.0).p;
        let mut t = 0.0;
        while t < m.duration_s() + 1.0 {
            let p = m.reference(t).p;
            assert!(
                norm(sub(p, prev)) < 0.011,
                "jump at t = {t}: {prev:?} -> {p:?}"
            );
            prev = p;
            t += 0.01;
        }
        assert!((m.reference(3.5).p[2] - 1.0).abs() < 1e-12);
        assert!(m.reference(m.duration_s() + 5.0).motors_off);
    }

    #[test]
    fn circle_reference_derivatives_match_finite_differences() {
        let m = Mission::new(
            [1.2, 0.0, 1.0],
            &[Segment::Circle {
                centre: [0.0, 0.0, 1.0],
                radius_m: 1.2,
                speed_mps: 1.0,
                turns: 2.0,
                approach_speed_mps: 1.0,
            }],
        )
        .unwrap();
        let h = 1e-5;
        for &t in &[0.3, 2.0, 5.0] {
            let (a, b, c) = (m.reference(t - h), m.reference(t), m.reference(t + h));
            for i in 0..3 {
                assert!(((c.p[i] - a.p[i]) / (2.0 * h) - b.v[i]).abs() < 1e-6);
                assert!(((c.v[i] - a.v[i]) / (2.0 * h) - b.a[i]).abs() < 1e-6);
                assert!(((c.a[i] - a.a[i]) / (2.0 * h) - b.j[i]).abs() < 1e-6);
            }
            let r = ((b.p[0]).powi(2) + b.p[1].powi(2)).sqrt();
            assert!((r - 1.2).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_segments_are_errors() {
        assert!(Mission::new(
            [0.0; 3],
            &[Segment::Takeoff {
                altitude_m: 1.0,
                speed_mps: 0.0
            }]
        )
        .is_err());
        assert!(Mission::new(
            [0.0; 3],
            &[Segment::Hover {
                duration_s: f64::NAN
            }]
        )
        .is_err());
        assert!(Mission::new(
            [0.0; 3],
            &[
                Segment::Circle {
                    centre: [0.0; 3],
                    radius_m: 1.0,
                    speed_mps: 1.0,
                    turns: f64::INFINITY,
                    approach_speed_mps: 1.0
                },
                Segment::Hover { duration_s: 1.0 }
            ]
        )
        .is_err());
    }
}
