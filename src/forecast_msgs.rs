//! An engine [`Forecast`] as the messages a planner reads: [`ObstacleForecast`] and
//! [`ForecastDebug`] (used by [`crate::pipeline`], so the live node and replay publish the same).
//!
//! - State: [`Forecast::state`] (position, velocity, 6×6 covariance) at `header.stamp`.
//! - Steps (none for `insufficient_data`): the median position, the velocity by central
//!   differences of the path `state position, p₀, p₁, …` over their times (one-sided at the last
//!   step), the per-step 3×3 covariance and the 50 % / 90 % band radii.
//! - Hypotheses: the engine's candidate paths sorted by weight (heaviest first, stable), at most
//!   [`ObstacleForecast::MAX_HYPOTHESES`], their weights renormalised to sum to 1; none when the
//!   forecast is a single path.
//! - Every number is finite: anything that is not (against the engine's contract) is written as 0,
//!   a covariance that is not finite or zero is floored ([`crate::engine::state`]).

use crate::engine::state::{floor_cov3, StateEstimate};
use crate::engine::{Forecast, HypothesisKind, Status};
use crate::msgs::builtin_interfaces::{Duration, Time};
use crate::msgs::geometry_msgs::{Point, Vector3};
use crate::msgs::obstacle_forecast::{
    ForecastDebug, ForecastHypothesis, ForecastStep, ObstacleForecast,
};
use crate::msgs::std_msgs::Header;

/// What a forecast message needs besides the forecast.
#[derive(Clone, Debug)]
pub struct MsgContext<'a> {
    /// Stamp (the state's time, i.e. the newest sample's) and frame.
    pub header: &'a Header,
    /// Obstacle id.
    pub id: &'a str,
    /// Body radius, m.
    pub radius: f64,
    /// Step between forecast steps, s.
    pub time_step_s: f64,
    /// Time of the state in the forecast's time base (engine seconds).
    pub state_t: f64,
    /// The absolute stamp of each forecast step.
    pub stamps: &'a [Time],
}

fn fin(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

fn point(p: &[f64; 3]) -> Point {
    Point {
        x: fin(p[0]),
        y: fin(p[1]),
        z: fin(p[2]),
    }
}

/// `(code, name)` of an engine status (see [`crate::pipeline::status_code`]).
fn status_of(s: Status) -> (u8, &'static str) {
    crate::pipeline::status_code(s)
}

/// The state fields of a message: position, velocity and the row-major 6×6 covariance.
pub fn state_fields(s: &StateEstimate) -> (Point, Vector3, [f64; 36]) {
    let s = s.floored();
    let mut cov = [0.0; 36];
    for (i, row) in s.cov.iter().enumerate() {
        for (j, c) in row.iter().enumerate() {
            cov[6 * i + j] = *c;
        }
    }
    let v = Vector3 {
        x: fin(s.v[0]),
        y: fin(s.v[1]),
        z: fin(s.v[2]),
    };
    (point(&s.p), v, cov)
}

/// Velocities of the path `(t0, p0), (t[k], path[k])…` at each `t[k]`, m/s: central differences,
/// one-sided at the last point; 0 where two times coincide.
pub fn velocities(t0: f64, p0: [f64; 3], t: &[f64], path: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let n = t.len().min(path.len());
    let at = |k: isize| -> (f64, [f64; 3]) {
        if k < 0 {
            (t0, p0)
        } else {
            (t[k as usize], path[k as usize])
        }
    };
    (0..n as isize)
        .map(|k| {
            let (a, b) = if k + 1 < n as isize {
                (at(k - 1), at(k + 1))
            } else {
                (at(k - 1), at(k))
            };
            let dt = b.0 - a.0;
            std::array::from_fn(|i| {
                let v = (b.1[i] - a.1[i]) / dt;
                if dt > 0.0 && v.is_finite() {
                    v
                } else {
                    0.0
                }
            })
        })
        .collect()
}

fn kind_code(k: HypothesisKind) -> u8 {
    match k {
        HypothesisKind::Model => ForecastHypothesis::KIND_MODEL,
        HypothesisKind::ConstantVelocity => ForecastHypothesis::KIND_CONSTANT_VELOCITY,
        HypothesisKind::ConstantAcceleration => ForecastHypothesis::KIND_CONSTANT_ACCELERATION,
        HypothesisKind::Still => ForecastHypothesis::KIND_STILL,
        HypothesisKind::Imm => ForecastHypothesis::KIND_IMM,
    }
}

/// The forecast's hypotheses as messages (see the module doc), with `n` positions each.
pub fn hypotheses(f: &Forecast, n: usize) -> Vec<ForecastHypothesis> {
    let mut hs: Vec<_> = f
        .hypotheses
        .iter()
        .filter(|h| h.path.len() >= n && h.weight.is_finite() && h.weight > 0.0)
        .collect();
    if hs.len() < 2 {
        return Vec::new();
    }
    hs.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    hs.truncate(ObstacleForecast::MAX_HYPOTHESES);
    let total: f64 = hs.iter().map(|h| h.weight).sum();
    hs.into_iter()
        .map(|h| ForecastHypothesis {
            kind: kind_code(h.kind),
            weight: fin(h.weight / total),
            positions: h.path[..n].iter().map(point).collect(),
        })
        .collect()
}

/// The [`ObstacleForecast`] of `f` (see the module doc).
pub fn forecast_msg(f: &Forecast, ctx: &MsgContext) -> ObstacleForecast {
    let (status, status_text) = status_of(f.status);
    let (position, velocity, state_covariance) = state_fields(&f.state);
    let with_steps = f.status != Status::InsufficientData;
    let n = if with_steps {
        [
            f.t.len(),
            f.median.len(),
            f.cov.len(),
            f.band50.len(),
            f.band90.len(),
            ctx.stamps.len(),
        ]
        .into_iter()
        .min()
        .unwrap_or(0)
    } else {
        0
    };
    let vel = velocities(ctx.state_t, f.state.p, &f.t[..n], &f.median[..n]);
    let steps = (0..n)
        .map(|k| {
            let mut c = f.cov[k];
            floor_cov3(&mut c);
            let mut position_covariance = [0.0; 9];
            for i in 0..3 {
                for j in 0..3 {
                    position_covariance[3 * i + j] = c[i][j];
                }
            }
            ForecastStep {
                stamp: ctx.stamps[k],
                position: point(&f.median[k]),
                velocity: Vector3 {
                    x: vel[k][0],
                    y: vel[k][1],
                    z: vel[k][2],
                },
                position_covariance,
                band50_radius: fin(f.band50[k]).max(0.0),
                band90_radius: fin(f.band90[k]).max(0.0),
            }
        })
        .collect();
    ObstacleForecast {
        header: ctx.header.clone(),
        obstacle_id: ctx.id.to_string(),
        status,
        status_text: status_text.to_string(),
        radius: fin(ctx.radius),
        position,
        velocity,
        state_covariance,
        time_step: Duration::from_secs_f64(ctx.time_step_s),
        steps,
        hypotheses: if with_steps {
            hypotheses(f, n)
        } else {
            Vec::new()
        },
    }
}

/// `s` cut to at most `max` bytes, at a character boundary.
pub fn truncate_str(mut s: String, max: usize) -> String {
    if s.len() > max {
        let mut cut = max;
        while !s.is_char_boundary(cut) {
            cut -= 1;
        }
        s.truncate(cut);
    }
    s
}

/// The [`ForecastDebug`] of `f`, made in `fit_time_s` (wall time, s).
pub fn debug_msg(f: &Forecast, header: &Header, id: &str, fit_time_s: f64) -> ForecastDebug {
    let model = f
        .model
        .as_ref()
        .map(|m| truncate_str(m.equations(), ForecastDebug::MAX_MODEL_BYTES))
        .unwrap_or_default();
    let of_model =
        |g: fn(&crate::engine::ModelSummary) -> f64| f.model.as_ref().map(g).map_or(0.0, fin);
    ForecastDebug {
        header: header.clone(),
        obstacle_id: id.to_string(),
        status: status_of(f.status).0,
        member_count: f.members.min(u32::MAX as usize) as u32,
        window_length: fin(f.window_s),
        window_samples: f.window_samples.min(u32::MAX as usize) as u32,
        model_weight: fin(f.model_weight()).clamp(0.0, 1.0),
        tau: of_model(|m| m.tau),
        nu: of_model(|m| m.nu),
        model,
        fit_time: fin(fit_time_s).max(0.0),
    }
}

/// The `stale` notice of an obstacle: status stale, no steps, the last known `state`.
pub fn stale_msgs(
    header: &Header,
    id: &str,
    radius: f64,
    time_step_s: f64,
    state: &StateEstimate,
) -> (ObstacleForecast, ForecastDebug) {
    let (position, velocity, state_covariance) = state_fields(state);
    let fc = ObstacleForecast {
        header: header.clone(),
        obstacle_id: id.to_string(),
        status: ObstacleForecast::STATUS_STALE,
        status_text: "stale".into(),
        radius: fin(radius),
        position,
        velocity,
        state_covariance,
        time_step: Duration::from_secs_f64(time_step_s),
        ..Default::default()
    };
    let dbg = ForecastDebug {
        header: header.clone(),
        obstacle_id: id.to_string(),
        status: ObstacleForecast::STATUS_STALE,
        ..Default::default()
    };
    (fc, dbg)
}

/// True when every number of `m` is finite.
pub fn forecast_is_finite(m: &ObstacleForecast) -> bool {
    let p = |p: &Point| p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
    let v = |v: &Vector3| v.x.is_finite() && v.y.is_finite() && v.z.is_finite();
    m.radius.is_finite()
        && p(&m.position)
        && v(&m.velocity)
        && m.state_covariance.iter().all(|x| x.is_finite())
        && m.steps.iter().all(|s| {
            p(&s.position)
                && v(&s.velocity)
                && s.position_covariance.iter().all(|x| x.is_finite())
                && s.band50_radius.is_finite()
                && s.band90_radius.is_finite()
        })
        && m.hypotheses
            .iter()
            .all(|h| h.weight.is_finite() && h.positions.iter().all(p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::baselines::hold_forecast;
    use crate::engine::{ForecastRequest, Hypothesis};

    fn req() -> ForecastRequest {
        ForecastRequest {
            horizon_s: 0.5,
            dt_s: 0.1,
        }
    }

    #[test]
    fn velocities_are_central_differences_from_the_state() {
        // x = 2 t: the state at t = 1 is x = 2; steps at 1.1 … 1.5
        let t: Vec<f64> = (1..=5).map(|k| 1.0 + 0.1 * k as f64).collect();
        let path: Vec<[f64; 3]> = t.iter().map(|&s| [2.0 * s, 0.0, -s * s]).collect();
        let v = velocities(1.0, [2.0, 0.0, -1.0], &t, &path);
        assert!(v.iter().all(|v| (v[0] - 2.0).abs() < 1e-9), "{v:?}");
        // central differences are exact for a quadratic, one-sided at the end
        assert!((v[0][2] + 2.0 * 1.1).abs() < 1e-9 && (v[3][2] + 2.0 * 1.4).abs() < 1e-9);
        assert!((v[4][2] + (1.5f64.powi(2) - 1.4f64.powi(2)) / 0.1).abs() < 1e-9);
        let one = velocities(0.0, [0.0; 3], &[0.5], &[[1.0, 0.0, 0.0]]);
        assert_eq!(one, vec![[2.0, 0.0, 0.0]]);
        assert_eq!(
            velocities(1.0, [0.0; 3], &[1.0], &[[1.0; 3]]),
            vec![[0.0; 3]]
        );
    }

    fn ctx<'a>(h: &'a Header, stamps: &'a [Time]) -> MsgContext<'a> {
        MsgContext {
            header: h,
            id: "uav",
            radius: 0.4,
            time_step_s: 0.1,
            state_t: 1.0,
            stamps,
        }
    }

    #[test]
    fn hypotheses_are_sorted_capped_and_renormalised() {
        let mut f = hold_forecast(1.0, [1.0, 2.0, 3.0], &req(), Status::Ok);
        let path = vec![[0.0; 3]; 5];
        let h = |kind, weight| Hypothesis {
            kind,
            weight,
            path: path.clone(),
        };
        f.hypotheses = vec![
            h(HypothesisKind::Still, 0.1),
            h(HypothesisKind::Model, 0.35),
            h(HypothesisKind::ConstantVelocity, 0.3),
            h(HypothesisKind::Imm, 0.06),
            h(HypothesisKind::ConstantAcceleration, 0.15),
            h(HypothesisKind::ConstantVelocity, 0.04),
        ];
        let hs = hypotheses(&f, 5);
        let kinds: Vec<u8> = hs.iter().map(|h| h.kind).collect();
        assert_eq!(kinds, [0, 1, 2, 3, 4]);
        let sum: f64 = hs.iter().map(|h| h.weight).sum();
        assert!((sum - 1.0).abs() < 1e-12 && hs[0].weight > hs[1].weight);
        assert!(hs.iter().all(|h| h.positions.len() == 5));
        f.hypotheses.truncate(1);
        assert!(hypotheses(&f, 5).is_empty(), "a single path has none");
    }

    #[test]
    fn the_message_holds_state_steps_and_radius_all_finite() {
        let mut f = hold_forecast(1.0, [1.0, 2.0, 3.0], &req(), Status::Ok);
        f.median[2][0] = f64::NAN;
        f.cov[1] = [[0.0; 3]; 3];
        let h = Header::new(Time::from_nanos(1_000_000_000), "map");
        let stamps: Vec<Time> = f.t.iter().map(|&t| Time::from_secs_f64(t)).collect();
        let m = forecast_msg(&f, &ctx(&h, &stamps));
        assert_eq!(m.steps.len(), 5);
        assert_eq!((m.radius, m.obstacle_id.as_str()), (0.4, "uav"));
        assert_eq!(
            m.position,
            Point {
                x: 1.0,
                y: 2.0,
                z: 3.0
            }
        );
        assert!(forecast_is_finite(&m));
        assert!(m.steps.iter().all(|s| s.position_covariance[0] > 0.0));
        assert!((0..6).all(|i| m.state_covariance[7 * i] > 0.0));
        assert_eq!(m.steps[4].stamp, Time::from_secs_f64(1.5));
        // insufficient data: the state, no steps
        f.status = Status::InsufficientData;
        let m = forecast_msg(&f, &ctx(&h, &stamps));
        assert!(m.steps.is_empty() && m.status == ObstacleForecast::STATUS_INSUFFICIENT_DATA);
        let d = debug_msg(&f, &h, "uav", f64::NAN);
        assert_eq!((d.fit_time, d.model_weight, d.member_count), (0.0, 0.0, 1));
    }
}
