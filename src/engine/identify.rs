//! Identification apart from forecasting: a window's model is identified once
//! (`identify_window`) and simulated from the newest samples by every forecast after it
//! (`model_paths`).
//!
//! Identifying — the weak system, the (τ, ν) selection, the bragging ensemble, the guards and the
//! refinement — is most of a refit's work. Simulating an identified model from a later newest
//! sample is a small part: its initial state refitted on that window (the model's own origin
//! kept), its median and members integrated. A [`Job`] holds the windows of one identification
//! as owned data, so a front can run it on another thread while forecasts go on from the models
//! installed before (`Forecaster::install`); [`crate::engine::Predictor::forecast`] is a job run
//! at once, installed, and a forecast from it.

use super::config::{EngineConfig, SelectionScore};
use super::ensemble::{self, EnsembleSettings};
use super::forecaster::{steps, summary, Method, ModelOutcome, ModelPaths, SelectedGrid};
use super::integrate::{self, Axis, Limits};
use super::library::Library;
use super::motion::{self, PolyState};
use super::select;
use super::weak::{self, WeakSettings};
use super::{ForecastRequest, ModelSummary, Sample};
use nalgebra::DMatrix;

/// A window's samples as the fits see them.
#[derive(Clone, Debug)]
pub(crate) struct WindowData {
    /// The kept samples (outliers left out), oldest first.
    pub kept: Vec<Sample>,
    /// Samples left out as outliers.
    pub n_outliers: usize,
    /// The window's newest stamp (also when that sample is an outlier), s.
    pub t_ref: f64,
    /// The newest kept position (the origin without samples), m.
    pub p_last: [f64; 3],
    /// The kept samples' mean position, m: the fits' origin (it decorrelates the constant and
    /// position columns, and a circle's centre then needs almost no constant term).
    pub p_ref: [f64; 3],
    /// Kept stamps relative to `t_ref`, s.
    pub tl: Vec<f64>,
    /// Kept positions relative to `p_ref`, m.
    pub pl: Vec<[f64; 3]>,
}

impl WindowData {
    /// The window of `samples` with their outlier flags (one per sample).
    pub fn new(samples: &[Sample], flags: &[bool]) -> Self {
        let t_ref = samples.last().map(|s| s.t).unwrap_or(0.0);
        let n_outliers = flags.iter().filter(|&&f| f).count();
        let kept: Vec<Sample> = if n_outliers > 0 {
            samples
                .iter()
                .zip(flags)
                .filter(|(_, &f)| !f)
                .map(|(s, _)| *s)
                .collect()
        } else {
            samples.to_vec()
        };
        let n = kept.len();
        let p_last = kept.last().map(|s| s.p).unwrap_or([0.0; 3]);
        let p_ref: [f64; 3] = if n > 0 {
            std::array::from_fn(|i| {
                p_last[i] + kept.iter().map(|s| s.p[i] - p_last[i]).sum::<f64>() / n as f64
            })
        } else {
            p_last
        };
        let tl = kept.iter().map(|s| s.t - t_ref).collect();
        let pl = kept
            .iter()
            .map(|s| std::array::from_fn(|i| s.p[i] - p_ref[i]))
            .collect();
        Self {
            kept,
            n_outliers,
            t_ref,
            p_last,
            p_ref,
            tl,
            pl,
        }
    }

    /// Kept positions relative to `origin`, m.
    fn rel(&self, origin: [f64; 3]) -> Vec<[f64; 3]> {
        self.kept
            .iter()
            .map(|s| std::array::from_fn(|i| s.p[i] - origin[i]))
            .collect()
    }

    /// What identifies the window's samples: the newest stamp, the first and last kept stamps and
    /// the kept count (a forecast from the samples of its identification reuses its initial state).
    fn key(&self) -> WindowKey {
        let bits = |s: Option<&Sample>| s.map_or(u64::MAX, |s| s.t.to_bits());
        (
            self.t_ref.to_bits(),
            bits(self.kept.first()),
            bits(self.kept.last()),
            self.kept.len(),
        )
    }
}

type WindowKey = (u64, u64, u64, usize);

/// How one window is identified.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan {
    /// With the bragging ensemble (else one fit on all rows).
    pub ensemble: bool,
    /// Search only these (τ, ν) (a warm start from the previous fit of the same rung) instead of
    /// the configured grid.
    pub grid: Option<SelectedGrid>,
}

/// A window's identified model, ready to be simulated from a later newest sample.
#[derive(Clone, Debug)]
pub(crate) struct FittedModel {
    /// Median coefficients after the refinement (3 × n_cols, relative to `p_ref`).
    coef: DMatrix<f64>,
    /// The coefficients the initial-state fit uses: the median before the refinement.
    ic_coef: DMatrix<f64>,
    /// The refinement's axes (axis, refined model — zero where the refinement failed —, whether
    /// the refined model replaced the median's on that axis): their state at the newest stamp is
    /// refitted with the refined model.
    restate: Vec<(usize, Axis, bool)>,
    /// The ensemble's members that passed the guards (3 × n_cols each).
    members: Vec<DMatrix<f64>>,
    /// The origin of the coefficients, m.
    p_ref: [f64; 3],
    /// The printable median model.
    summary: std::sync::Arc<ModelSummary>,
    /// The initial state (relative p, v) at the identification's newest stamp, with its window.
    x0_at: (WindowKey, [f64; 6]),
}

/// What the identification of one window found.
#[derive(Clone, Debug)]
pub(crate) struct RungFit {
    /// What became of the model (`Ok` with `model`).
    pub outcome: ModelOutcome,
    /// The model when it passed the guards.
    pub model: Option<FittedModel>,
    /// Hindcast RMSE (m) of model, CV, CA and still on the window's held-out tail.
    pub hindcast: Option<[f64; 4]>,
    /// The (τ, ν) the selection picked per axis.
    pub selected: Option<SelectedGrid>,
}

impl RungFit {
    const ABSENT: RungFit = RungFit {
        outcome: ModelOutcome::Absent,
        model: None,
        hindcast: None,
        selected: None,
    };
}

/// Identifies the model of window `wd` (at least `min_samples` kept samples, else
/// [`ModelOutcome::Absent`]): the weak (or finite-difference) system, the (τ, ν) selection, the
/// ensemble, the guards (empty, non-finite, growing too fast), the initial state at the newest
/// stamp and, for axis-decoupled models with `refine`, the refinement of each axis' model.
pub(crate) fn identify_window(
    wd: &WindowData,
    cfg: &EngineConfig,
    lib: &Library,
    method: Method,
    plan: Plan,
) -> RungFit {
    let (tl, pl) = (&wd.tl, &wd.pl);
    if wd.kept.len() < cfg.min_samples {
        return RungFit::ABSENT;
    }
    let sys = match method {
        Method::Weak => weak::build(&wd.kept, wd.p_ref, lib, &WeakSettings::from_config(cfg)),
        Method::FiniteDiff | Method::FiniteDiffEnsemble => {
            super::fd::build(&wd.kept, wd.p_ref, lib, 6)
        }
    };
    let Ok(sys) = sys else {
        return RungFit::ABSENT;
    };
    let sel = match (cfg.selection_score, plan.grid) {
        (SelectionScore::Simulation, None) => select::select_sim(&sys, tl, pl, lib, cfg),
        (SelectionScore::Simulation, Some(g)) => {
            select::select_sim_on(&sys, tl, pl, lib, cfg, &g.taus(), &g.nus())
        }
        (SelectionScore::WeakResidual, _) => None,
    }
    .unwrap_or_else(|| select::select(&sys, lib, cfg));
    let mut out = RungFit {
        hindcast: sel.hindcast,
        selected: Some(SelectedGrid {
            tau: sel.tau_axes,
            nu: sel.nu_axes,
        }),
        ..RungFit::ABSENT
    };
    let members = if method == Method::FiniteDiff || !plan.ensemble {
        1
    } else {
        cfg.ensemble_members
    };
    let es = EnsembleSettings::from_selection(&sel, &sys, cfg, members);
    let ens = ensemble::fit(&sys, lib, &es);
    let mut coef = ens.median;
    // an axis-decoupled model whose axis grows too fast loses that axis' terms (constant velocity
    // on that axis) instead of the whole model
    if integrate::is_axis_decoupled(&coef, lib) {
        for e in 0..3 {
            let ax = Axis::of(&coef, lib, e);
            if !(ax.growth_rate() <= cfg.max_growth_rate_per_s) {
                for c in 0..lib.n_cols() {
                    coef[(e, c)] = 0.0;
                }
            }
        }
    }
    if coef.iter().all(|&c| c == 0.0) {
        out.outcome = ModelOutcome::Empty;
        return out;
    }
    if !coef.iter().all(|c| c.is_finite()) {
        out.outcome = ModelOutcome::Diverged;
        return out;
    }
    let rate = integrate::growth_rate(&coef, lib);
    if !(rate <= cfg.max_growth_rate_per_s) {
        out.outcome = ModelOutcome::Rejected(rate);
        return out;
    }
    let ic_coef = coef.clone();
    let Some((x0, restate)) = refined_state(&mut coef, wd, cfg, lib) else {
        return out;
    };
    let members = ens
        .members
        .into_iter()
        .filter(|m| {
            m.iter().all(|c| c.is_finite())
                && integrate::growth_rate(m, lib) <= cfg.max_growth_rate_per_s
        })
        .collect();
    out.model = Some(FittedModel {
        summary: std::sync::Arc::new(summary(&coef, lib, wd.p_ref, sel.tau, sel.nu)),
        coef,
        ic_coef,
        restate,
        members,
        p_ref: wd.p_ref,
        x0_at: (wd.key(), x0),
    });
    out.outcome = ModelOutcome::Ok;
    out
}

/// The initial state at the window's newest stamp and, with `refine` on an axis-decoupled model,
/// the refinement: each axis' (a, b, c) refitted to its samples (`integrate::refine_axes`, weights
/// `refine_weight_tau_s`), taken into `coef` with the state it gives when it grows within the
/// limit. Returns the state (relative p, v) and the refined axes for [`FittedModel::restate`];
/// `None` without an initial state.
fn refined_state(
    coef: &mut DMatrix<f64>,
    wd: &WindowData,
    cfg: &EngineConfig,
    lib: &Library,
) -> Option<([f64; 6], Vec<(usize, Axis, bool)>)> {
    let (tl, pl) = (&wd.tl, &wd.pl);
    let w = integrate::recency_weights(tl, 0.0, cfg.ic_weight_tau_s);
    let mut x = initial_state_fit(coef, lib, tl, pl, &w)?;
    let mut restate = Vec::new();
    if !(cfg.refine && integrate::is_axis_decoupled(coef, lib)) {
        return Some((x, restate));
    }
    let wr = integrate::recency_weights(tl, 0.0, cfg.refine_weight_tau_s);
    let first = wr.iter().position(|&v| v > 0.0).unwrap_or(0);
    let same = cfg.refine_weight_tau_s == cfg.ic_weight_tau_s;
    // the axes with a model: (axis index, its model)
    let active: Vec<(usize, Axis)> = (0..3)
        .map(|e| (e, Axis::of(coef, lib, e)))
        .filter(|(_, ax)| !(ax.a == 0.0 && ax.b == 0.0 && ax.c == 0.0))
        .collect();
    let axes: Vec<usize> = active.iter().map(|&(e, _)| e).collect();
    let pa: Vec<Vec<f64>> = axes
        .iter()
        .map(|&e| pl[first..].iter().map(|q| q[e]).collect())
        .collect();
    let jobs: Vec<(Axis, &[f64])> = active
        .iter()
        .zip(&pa)
        .map(|(&(_, ax), p)| (ax, p.as_slice()))
        .collect();
    // all axes in lockstep (one batch of propagations per step of the refinement)
    let refined = integrate::refine_axes(&jobs, &tl[first..], &wr[first..]);
    const ZERO: Axis = Axis {
        a: 0.0,
        b: 0.0,
        c: 0.0,
    };
    let ok: Vec<Axis> = refined.iter().map(|r| r.map_or(ZERO, |r| r.0)).collect();
    // the state at the newest stamp with the initial-state weights (one batch)
    let restated: Vec<Option<(f64, f64)>> = if same {
        Vec::new()
    } else {
        restated_axes(&ok, tl, pl, &axes, &w)
    };
    for (k, (&e, refined)) in axes.iter().zip(refined).enumerate() {
        let refined = refined.and_then(|(r, p0, v0)| {
            if same {
                return Some((r, p0, v0));
            }
            let (p0, v0) = restated.get(k).copied().flatten()?;
            Some((r, p0, v0))
        });
        let mut accepted = false;
        if let Some((r, p0, v0)) = refined {
            if r.growth_rate() <= cfg.max_growth_rate_per_s && p0.is_finite() && v0.is_finite() {
                coef[(e, 0)] = r.a;
                coef[(e, lib.pos_col(e))] = r.b;
                coef[(e, lib.vel_col(e))] = r.c;
                x[e] = p0;
                x[3 + e] = v0;
                accepted = true;
            }
        }
        restate.push((e, ok[k], accepted));
    }
    Some((x, restate))
}

/// The state (p, v) at the newest stamp of each axis `axes[k]` under model `models[k]`, fitted to
/// its positions with weights `w` (from the first positive weight on; one batch).
fn restated_axes(
    models: &[Axis],
    tl: &[f64],
    pl: &[[f64; 3]],
    axes: &[usize],
    w: &[f64],
) -> Vec<Option<(f64, f64)>> {
    let fw = w.iter().position(|&v| v > 0.0).unwrap_or(0);
    let pw: Vec<Vec<f64>> = axes
        .iter()
        .map(|&e| pl[fw..].iter().map(|q| q[e]).collect())
        .collect();
    let pr: Vec<&[f64]> = pw.iter().map(|v| v.as_slice()).collect();
    integrate::axis_states(models, &tl[fw..], &pr, &w[fw..])
}

/// The state whose trajectory under `coef` best fits the samples (affine models), else a weighted
/// quadratic fit's.
fn initial_state_fit(
    coef: &DMatrix<f64>,
    lib: &Library,
    tl: &[f64],
    pl: &[[f64; 3]],
    w: &[f64],
) -> Option<[f64; 6]> {
    integrate::fit_initial_state(coef, lib, tl, pl, w).or_else(|| {
        motion::poly_fit(tl, pl, w, 2)
            .map(|s: PolyState| [s.p[0], s.p[1], s.p[2], s.v[0], s.v[1], s.v[2]])
    })
}

impl FittedModel {
    /// The initial state (relative p, v) at the newest stamp of window `wd`, whose positions
    /// relative to the model's origin are `pl`: the identification's own state for the samples it
    /// was identified on, else refitted as [`refined_state`] did (the refined axes with their
    /// refined models).
    fn initial_state(
        &self,
        wd: &WindowData,
        pl: &[[f64; 3]],
        cfg: &EngineConfig,
        lib: &Library,
    ) -> Option<[f64; 6]> {
        if self.x0_at.0 == wd.key() {
            return Some(self.x0_at.1);
        }
        let w = integrate::recency_weights(&wd.tl, 0.0, cfg.ic_weight_tau_s);
        let mut x = initial_state_fit(&self.ic_coef, lib, &wd.tl, pl, &w)?;
        if !self.restate.is_empty() {
            let models: Vec<Axis> = self.restate.iter().map(|r| r.1).collect();
            let axes: Vec<usize> = self.restate.iter().map(|r| r.0).collect();
            let st = restated_axes(&models, &wd.tl, pl, &axes, &w);
            for (&(e, _, accepted), s) in self.restate.iter().zip(st) {
                if let (true, Some((p0, v0))) = (accepted, s) {
                    x[e] = p0;
                    x[3 + e] = v0;
                }
            }
        }
        Some(x)
    }
}

/// The forecast of model `m` from the newest sample of window `wd`: the median's path and every
/// member's that stays within the limits (absolute m, at the request's steps). Errors:
/// [`ModelOutcome::Absent`] without an initial state, [`ModelOutcome::Diverged`] when the median
/// blows up.
pub(crate) fn model_paths(
    m: &FittedModel,
    wd: &WindowData,
    cfg: &EngineConfig,
    lib: &Library,
    req: &ForecastRequest,
) -> Result<ModelPaths, ModelOutcome> {
    let n_out = steps(req);
    let rel;
    let pl: &[[f64; 3]] = if m.p_ref == wd.p_ref {
        &wd.pl
    } else {
        rel = wd.rel(m.p_ref);
        &rel
    };
    let x0 = m
        .initial_state(wd, pl, cfg, lib)
        .ok_or(ModelOutcome::Absent)?;
    let lim = Limits {
        max_speed: cfg.max_speed_mps,
        max_accel: cfg.max_accel_mps2,
    };
    let p_ref = m.p_ref;
    let to_abs = |xs: &[[f64; 6]]| -> Vec<[f64; 3]> {
        xs.iter()
            .map(|x| std::array::from_fn(|i| x[i] + p_ref[i]))
            .collect()
    };
    let med = integrate::simulate(&m.coef, lib, x0, req.dt_s, n_out, &lim)
        .map_err(|_| ModelOutcome::Diverged)?;
    let members = m
        .members
        .iter()
        .filter_map(|c| integrate::simulate(c, lib, x0, req.dt_s, n_out, &lim).ok())
        .map(|xs| to_abs(&xs))
        .collect();
    Ok(ModelPaths {
        median: to_abs(&med),
        members,
        summary: m.summary.clone(),
        coef: m.coef.clone(),
        x0,
    })
}

/// One identification: the windows to identify (rung index, window, plan), as owned data.
#[derive(Clone, Debug)]
pub struct Job {
    pub(crate) epoch: u64,
    pub(crate) preferred: usize,
    pub(crate) cfg: EngineConfig,
    pub(crate) lib: Library,
    pub(crate) method: Method,
    pub(crate) windows: Vec<(usize, WindowData, Plan)>,
}

impl Job {
    /// Identifies every window of the job.
    pub fn run(self) -> Identified {
        let fits = self
            .windows
            .iter()
            .map(|(k, wd, plan)| InstalledFit {
                rung: *k,
                fit: identify_window(wd, &self.cfg, &self.lib, self.method, *plan),
                full_grid: plan.grid.is_none(),
            })
            .collect();
        Identified {
            epoch: self.epoch,
            preferred: self.preferred,
            fits,
        }
    }

    /// Windows to identify.
    pub fn len(&self) -> usize {
        self.windows.len()
    }

    /// True when the job has no window to identify.
    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }
}

/// One window's identification, as installed.
#[derive(Clone, Debug)]
pub(crate) struct InstalledFit {
    /// The ladder rung (0 for the elastic window).
    pub rung: usize,
    pub fit: RungFit,
    /// The selection searched the whole (τ, ν) grid (its picks become the rung's warm start).
    pub full_grid: bool,
}

/// What a [`Job`] found, for `Forecaster::install`.
#[derive(Clone, Debug)]
pub struct Identified {
    pub(crate) epoch: u64,
    /// The rung the identification preferred (the one fitted with the ensemble).
    pub(crate) preferred: usize,
    pub(crate) fits: Vec<InstalledFit>,
}

impl Identified {
    /// The installed fit of rung `k`.
    pub(crate) fn fit(&self, k: usize) -> Option<&RungFit> {
        self.fits.iter().find(|f| f.rung == k).map(|f| &f.fit)
    }
}

/// When a front identifies between its forecasts — one rule for eval, replay and the node, so
/// that the three make the same forecasts from the same samples. After each sample it takes
/// ([`Ahead::sample`], with the time of the next forecast), it identifies once per period as soon
/// as the next sample is expected at or after that forecast (`t + (t − t_prev) ≥ next`): the
/// forecast then simulates a model of the samples up to the one before its own (or up to its own,
/// when the forecast starts from the sample before its time, as eval's instants do). A forecast
/// whose period had no such identification (the samples came in a burst, with jitter, or slower
/// than the forecasts) is followed by one at once ([`Ahead::forecast`]), on the samples it started
/// from.
#[derive(Clone, Copy, Debug, Default)]
pub struct Ahead {
    last_t: Option<f64>,
    /// This period identified ahead.
    done: bool,
    /// The newest sample the last identification included.
    included: Option<f64>,
}

impl Ahead {
    /// A sample was taken at `t` (s on the front's clock), the next forecast is due at `next`
    /// (`None`: not known yet). True: identify now.
    pub fn sample(&mut self, t: f64, next: Option<f64>) -> bool {
        let prev = self.last_t.replace(t);
        if self.done || self.included == Some(t) {
            return false;
        }
        let (Some(prev), Some(next)) = (prev, next) else {
            return false;
        };
        self.done = t + (t - prev) >= next;
        if self.done {
            self.included = Some(t);
        }
        self.done
    }

    /// A forecast was made from the sample taken at `t_last`. True: nothing was identified ahead
    /// of it; identify now (for the next forecast).
    pub fn forecast(&mut self, t_last: f64) -> bool {
        let catch_up = !std::mem::take(&mut self.done);
        if catch_up {
            self.included = Some(t_last);
        }
        catch_up
    }

    /// The time of the last sample [`Ahead::sample`] was given (`None` since a reset).
    pub fn last_sample(&self) -> Option<f64> {
        self.last_t
    }

    /// The history was reset: the next sample has no predecessor.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ahead_identifies_once_on_the_last_sample_before_the_forecast_or_after_it() {
        let mut a = Ahead::default();
        // 50 Hz samples, a forecast due at 0.1 s: the sample at 0.08 s expects the next at 0.10
        for t in [0.0, 0.02, 0.04, 0.06] {
            assert!(!a.sample(t, Some(0.1)), "{t}");
        }
        assert!(a.sample(0.08, Some(0.1)));
        // once per period
        assert!(!a.sample(0.09, Some(0.1)));
        assert!(!a.forecast(0.101), "identified ahead: no catch-up");
        // a period that missed it (jitter) catches up after its forecast, and the next period
        // identifies ahead again
        let mut j = Ahead::default();
        assert!(!j.sample(0.0, Some(0.1)));
        assert!(!j.sample(0.04, Some(0.1)));
        assert!(!j.sample(0.05, Some(0.1)), "0.05 + 0.01 < 0.1");
        assert!(j.forecast(0.11), "missed: identify after the forecast");
        assert!(
            !j.sample(0.11, Some(0.2)),
            "that sample is already included"
        );
        assert!(
            j.sample(0.19, Some(0.2)),
            "the next period identifies ahead"
        );
        // 10 Hz samples, one per period, each forecast from the sample at its time (the node's
        // slots): every forecast is followed by one identification, including its sample
        let mut b = Ahead::default();
        for k in 0..5 {
            let t = k as f64 * 0.1;
            assert!(b.forecast(t), "{k}");
            assert!(!b.sample(t, Some(t + 0.1)), "{k}: included by the catch-up");
        }
        b.reset();
        assert!(!b.sample(5.0, Some(5.05)), "no predecessor after a reset");
    }
}
