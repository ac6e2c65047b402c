//! One obstacle's forecasting loop, I/O-free: timestamped events in, actions out.
//!
//! The live node and `replay` both drive an obstacle's [`Pipeline`] through a [`Driver`]: they
//! [`push`](Driver::push) what happened (a sample arrived, the timer ticked, the parameters
//! changed), each with the time on *their* clock, and [`poll`](Driver::poll) for what to do (a
//! sample was taken, a warning, the obstacle went stale, a refit is due, identify). The refit
//! itself is [`Driver::fit`], called by the front where it likes (the node: on its fit pool;
//! replay: inline): a forecast from the models installed last. Identifications come between the
//! refits ([`Action::Identify`], when [`crate::engine::identify::Ahead`] says so): the front runs
//! [`Driver::identification`] where it likes (the node: on its `SCHED_IDLE` identification threads;
//! replay: inline, before the next message) and hands the result to [`Driver::install`].
//! Nothing here reads a clock, sleeps or does I/O, so the host clock, `/clock`
//! simulation time and a bag's log time are the same code path: a bag replayed with the clock
//! it was recorded on reproduces, refit for refit, what the live node published.
//!
//! Two refit schedules ([`Schedule`]):
//! - [`Schedule::Slots`] (the node's): each obstacle refits on its own phase of
//!   `prediction_period` ([`crate::node::schedule`]; [`Event::Stagger`] spreads the phases of the
//!   obstacles tracked together), on the first sample at or after the slot
//!   (with the samples that arrived with it), or on a tick when the input paused for a period;
//!   after `stale_timeout` without a sample it goes stale. Times are the front's clock. While
//!   samples flow only samples trigger refits, so which refits happen depends on the samples'
//!   arrival times alone, not on the phase of the front's timer.
//! - [`Schedule::Instants`] (eval's horizon protocol, `replay --eval-schedule`): refits at
//!   `t₀ + 1 s + j·prediction_period` on the samples' own stamps (`t₀` the first finite one),
//!   each with the samples stamped at or before it, skipped when nothing new arrived; no staleness.

use crate::engine::identify::Ahead;
use crate::eval::protocol::HORIZON_WARMUP_S;
use crate::input::InputSample;
use crate::node::clock::elapsed_more_than;
use crate::node::schedule;
use crate::pipeline::{
    Found, Identification, Outputs, Pipeline, PipelineSettings, PredictorFactory, StaleOutputs,
};
use std::collections::VecDeque;

/// When an obstacle refits (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Schedule {
    /// The node's: staggered slots of `prediction_period` on the front's clock.
    Slots,
    /// Eval's horizon protocol: instants on the samples' stamps after a 1 s warm-up.
    Instants,
}

/// The settings a driver follows (they may change at run time, [`Event::Settings`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DriverSettings {
    /// The pipeline's settings.
    pub pipeline: PipelineSettings,
    /// `prediction_period`, ns (> 0).
    pub period_ns: i64,
    /// `stale_timeout`, ns (> 0).
    pub stale_timeout_ns: i64,
}

impl DriverSettings {
    /// The period the front's timer should tick at, ns: the refit period, or a quarter of the
    /// stale timeout when that is shorter (staleness is noticed within a quarter of it).
    pub fn tick_ns(&self) -> i64 {
        self.period_ns.min(self.stale_timeout_ns / 4).max(100_000)
    }
}

/// What happened, with the time it happened on the front's clock (ns; `None` while simulation
/// time is unknown).
#[derive(Clone)]
pub enum Event<T> {
    /// A sample arrived; `tag` comes back in [`Action::Accepted`].
    Sample {
        sample: InputSample,
        now_ns: Option<i64>,
        tag: T,
    },
    /// The front's timer ticked.
    Tick { now_ns: Option<i64> },
    /// New settings, and a new predictor factory when the engine's parameters changed.
    Settings {
        settings: DriverSettings,
        factory: Option<PredictorFactory>,
    },
    /// The obstacle is ranked `rank` of `of` tracked together: its refit phase becomes
    /// [`schedule::staggered_phase_ns`] (from the next refit on).
    Stagger { rank: usize, of: usize },
    /// The input ended (a bag's last message): [`Schedule::Instants`] fits at the instants up to
    /// the last sample; nothing for [`Schedule::Slots`] (push ticks instead, as time passes).
    End,
}

/// What the front should do.
#[derive(Debug)]
pub enum Action<T> {
    /// The sample pushed with `tag` was taken into the history.
    Accepted(T),
    /// A sample deserves a warning: `kind` is a rate limiter's key.
    Warn { kind: &'static str, message: String },
    /// Samples arrive again after the obstacle went stale.
    Receiving,
    /// The input stopped for `stale_timeout`: publish the `stale` outputs (`why` says so).
    Stale { outputs: StaleOutputs, why: String },
    /// A refit is due: call [`Driver::fit`] before polling again.
    Fit,
    /// Identify now ([`crate::engine::identify::Ahead`]): take [`Driver::identification`], run
    /// it where you like (the node: on its identification threads; replay: inline) and hand
    /// what it found to [`Driver::install`]. Forecasts due meanwhile use the models installed
    /// before; no other identification is asked for while one is out.
    Identify,
}

/// One obstacle's loop (see the module doc). `T` is the front's tag on samples (arrival
/// instants, for latency).
pub struct Driver<T = ()> {
    pipeline: Pipeline,
    settings: DriverSettings,
    schedule: Schedule,
    events: VecDeque<Event<T>>,
    actions: VecDeque<Action<T>>,
    /// The front's newest clock reading, ns.
    now_ns: Option<i64>,
    /// This obstacle's phase of the period, ns.
    phase_ns: i64,
    /// Its rank among the obstacles tracked together, and their number ([`Event::Stagger`]).
    stagger: Option<(usize, usize)>,
    /// The next refit slot ([`Schedule::Slots`]).
    slot: Option<i64>,
    /// The newest accepted sample's arrival, ns.
    last_accept: Option<i64>,
    /// Samples were taken since the last refit decision.
    decide: bool,
    stale: bool,
    /// The first accepted sample's time, pipeline s (the warm-up's start).
    t0: Option<f64>,
    /// [`Schedule::Instants`]: the next instant's index.
    k: u64,
    /// The newest accepted sample's time, pipeline s.
    last_t: Option<f64>,
    /// A [`Action::Fit`] was handed out and [`Driver::fit`] not called yet.
    fit_owed: bool,
    /// When to identify between the refits.
    ahead: Ahead,
    /// The newest taken sample's time for [`Ahead::sample`] (the front's clock, ns, with
    /// [`Schedule::Slots`]; its stamp, pipeline s, with [`Schedule::Instants`]), until checked.
    ahead_t: Option<f64>,
    /// An identification is out (handed out, not installed yet).
    identifying: bool,
}

impl<T> Driver<T> {
    /// A driver for `pipeline` (its settings replaced by `settings.pipeline`).
    pub fn new(mut pipeline: Pipeline, settings: DriverSettings, schedule: Schedule) -> Self {
        pipeline.set_settings(settings.pipeline.clone());
        Self {
            phase_ns: schedule::phase_ns(pipeline.id(), settings.period_ns),
            stagger: None,
            pipeline,
            settings,
            schedule,
            events: VecDeque::new(),
            actions: VecDeque::new(),
            now_ns: None,
            slot: None,
            last_accept: None,
            decide: false,
            stale: false,
            t0: None,
            k: 0,
            last_t: None,
            fit_owed: false,
            ahead: Ahead::default(),
            ahead_t: None,
            identifying: false,
        }
    }

    /// The pipeline (counters, diagnostics, frame).
    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }

    /// The pipeline, mutably (stamp conversions of a front that scores).
    pub fn pipeline_mut(&mut self) -> &mut Pipeline {
        &mut self.pipeline
    }

    /// The current settings.
    pub fn settings(&self) -> &DriverSettings {
        &self.settings
    }

    /// The refit schedule.
    pub fn schedule(&self) -> Schedule {
        self.schedule
    }

    /// The first accepted sample's time, pipeline s (the warm-up's start).
    pub fn first_t(&self) -> Option<f64> {
        self.t0
    }

    /// True once the input went stale (until a sample arrives).
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    /// Queues an event; [`Driver::poll`] handles it.
    pub fn push(&mut self, ev: Event<T>) {
        self.events.push_back(ev);
    }

    /// The next action, after handling the queued events in order (`None`: nothing to do until
    /// the next event). [`Schedule::Slots`] decides whether a refit is due after the samples
    /// queued together, as the node takes a burst that arrived during a fit.
    pub fn poll(&mut self) -> Option<Action<T>> {
        debug_assert!(
            !self.fit_owed,
            "Action::Fit handed out but Driver::fit not called"
        );
        loop {
            if let Some(a) = self.actions.pop_front() {
                if matches!(a, Action::Fit) {
                    self.fit_owed = true;
                }
                return Some(a);
            }
            match self.events.pop_front() {
                Some(ev) => self.handle(ev),
                None => {
                    if std::mem::take(&mut self.decide) && self.slot_due() {
                        self.start_fit();
                        continue;
                    }
                    // after the refit a sample may have made due: the next refit's time
                    let Some(t) = self.ahead_t.take() else {
                        return None;
                    };
                    if self.ahead.sample(t, self.next_refit()) {
                        self.ask_identify();
                    }
                }
            }
        }
    }

    /// Whether a sample taken at `now_ns` (the front's clock) would be refitted on at once: on the
    /// slot schedule, its slot has come. A front with many obstacles on one thread takes the
    /// samples that will be forecast first (the node's obstacle tasks: [`crate::node::runner`]).
    pub fn refit_due_at(&self, now_ns: Option<i64>) -> bool {
        self.schedule == Schedule::Slots
            && schedule::due(self.slot, now_ns, self.settings.period_ns)
    }

    /// Runs the refit [`Action::Fit`] asked for: the outputs to publish (`None` before any
    /// sample).
    pub fn fit(&mut self) -> Option<Outputs> {
        self.fit_owed = false;
        let out = self.pipeline.refit();
        // the newest taken sample: not checked yet, or the last one checked
        let newest = self.ahead_t.or(self.ahead.last_sample());
        if newest.is_some_and(|t| self.ahead.forecast(t)) {
            self.ask_identify();
        }
        out
    }

    /// The identification [`Action::Identify`] asked for (`None`: nothing to identify).
    pub fn identification(&mut self) -> Option<Identification> {
        let id = self.pipeline.identification();
        self.identifying = id.is_some();
        id
    }

    /// Installs what the identification found (see [`Pipeline::install`]).
    pub fn install(&mut self, found: Found) {
        self.identifying = false;
        self.pipeline.install(found);
    }

    /// The identification handed out will not come back (the front lost it): the driver may
    /// ask for another.
    pub fn identification_lost(&mut self) {
        self.identifying = false;
    }

    /// Queues [`Action::Identify`] unless an identification is out.
    fn ask_identify(&mut self) {
        if !self.identifying {
            self.actions.push_back(Action::Identify);
        }
    }

    /// The time of the next refit, in [`Driver::ahead_t`]'s unit: the next slot, or the next
    /// instant.
    fn next_refit(&self) -> Option<f64> {
        match self.schedule {
            Schedule::Slots => self.slot.map(|s| s as f64),
            Schedule::Instants => self.t0.map(|_| self.instant(self.k)),
        }
    }

    /// The earliest time on the front's clock at which a tick can do anything (refit the last
    /// samples of a paused input, or go stale); `None`: no tick matters until the next sample.
    /// Lets a front that simulates the timer (replay) skip the ticks of a long gap.
    pub fn next_wake_ns(&self) -> Option<i64> {
        if self.schedule != Schedule::Slots || self.stale {
            return None;
        }
        let last = self.last_accept?;
        let stale_at = last.saturating_add(self.settings.stale_timeout_ns);
        if !self.pipeline.has_new_samples() {
            return Some(stale_at);
        }
        let pause = last.saturating_add(self.settings.period_ns);
        let refit_at = self.slot.map_or(pause, |s| s.max(pause));
        Some(refit_at.min(stale_at))
    }

    fn handle(&mut self, ev: Event<T>) {
        match ev {
            Event::Sample {
                sample,
                now_ns,
                tag,
            } => {
                self.observe_clock(now_ns);
                if self.schedule == Schedule::Instants && self.instant_before(&sample) {
                    // Fit first; the sample is handled after the fit.
                    self.events.push_front(Event::Sample {
                        sample,
                        now_ns,
                        tag,
                    });
                    self.start_fit();
                    return;
                }
                self.take(sample, now_ns, tag);
            }
            Event::Tick { now_ns } => {
                self.observe_clock(now_ns);
                self.on_tick();
            }
            Event::Settings { settings, factory } => self.apply(settings, factory),
            Event::Stagger { rank, of } => {
                self.stagger = Some((rank, of));
                self.phase_ns = self.phase();
            }
            Event::End => {
                if self.schedule == Schedule::Instants {
                    self.instants_to_the_end();
                }
            }
        }
    }

    /// Takes the front's clock reading. [`Schedule::Slots`]: a clock that went back by more than
    /// a period (a bag played in a loop with `--clock`, a stepped host clock) leaves the history
    /// in another time, where the new samples would be dropped as backwards: the obstacle goes
    /// stale (its history reset) and its slots restart.
    fn observe_clock(&mut self, now_ns: Option<i64>) {
        self.now_ns = now_ns.or(self.now_ns);
        let (Some(last), Some(now)) = (self.last_accept, now_ns) else {
            return;
        };
        if self.schedule != Schedule::Slots || now >= last.saturating_sub(self.settings.period_ns) {
            return;
        }
        self.last_accept = None;
        self.slot = None;
        if !self.stale {
            self.stale = true;
            self.ahead.reset();
            if let Some(outputs) = self.pipeline.stale() {
                let back = last.saturating_sub(now) as f64 * 1e-9;
                let why = format!("the clock went back by {back:.3} s");
                self.actions.push_back(Action::Stale { outputs, why });
            }
        }
    }

    /// Offers a sample; queues what became of it.
    fn take(&mut self, sample: InputSample, now_ns: Option<i64>, tag: T) {
        let offer = self.pipeline.offer_at(&sample, now_ns);
        if let Some((kind, message)) = offer.warning(&sample) {
            self.actions.push_back(Action::Warn { kind, message });
        }
        if !offer.accepted() {
            return;
        }
        let t = self.pipeline.to_secs(sample.stamp_ns);
        self.t0.get_or_insert(t);
        self.last_t = Some(self.last_t.map_or(t, |l: f64| l.max(t)));
        self.last_accept = now_ns;
        self.decide = true;
        self.ahead_t = match self.schedule {
            Schedule::Slots => now_ns.map(|n| n as f64),
            Schedule::Instants => Some(t),
        };
        if self.stale {
            self.stale = false;
            self.actions.push_back(Action::Receiving);
        }
        self.actions.push_back(Action::Accepted(tag));
    }

    /// The timer: goes stale after `stale_timeout` without a sample; refits the last samples
    /// of an input that paused for a period, when due.
    fn on_tick(&mut self) {
        if self.schedule != Schedule::Slots {
            return;
        }
        let now = self.now_ns;
        let timeout = self.settings.stale_timeout_ns;
        if !self.stale && elapsed_more_than(self.last_accept, now, timeout) {
            self.stale = true;
            self.ahead.reset();
            if let Some(outputs) = self.pipeline.stale() {
                let why = format!("no sample for {} s", timeout as f64 * 1e-9);
                self.actions.push_back(Action::Stale { outputs, why });
            }
        }
        // While samples flow the next one triggers the refit, so that a forecast never starts
        // from a sample held since before the slot.
        let paused = elapsed_more_than(self.last_accept, now, self.settings.period_ns);
        if paused && self.slot_due() {
            self.decide = false;
            self.start_fit();
        }
    }

    /// Whether the slot schedule has a refit due now.
    fn slot_due(&self) -> bool {
        self.schedule == Schedule::Slots
            && self.pipeline.has_new_samples()
            && schedule::due(self.slot, self.now_ns, self.settings.period_ns)
    }

    /// Queues a refit; the slot schedule moves to the first slot after now.
    fn start_fit(&mut self) {
        if self.schedule == Schedule::Slots {
            self.slot = Some(schedule::next_slot(
                self.now_ns.unwrap_or(0),
                self.phase_ns,
                self.settings.period_ns,
            ));
        }
        self.actions.push_back(Action::Fit);
    }

    fn apply(&mut self, settings: DriverSettings, factory: Option<PredictorFactory>) {
        if let Some(f) = factory {
            self.pipeline.set_factory(f);
        }
        self.pipeline.set_settings(settings.pipeline.clone());
        self.settings = settings;
        self.phase_ns = self.phase();
    }

    /// This obstacle's phase of the period, ns: staggered once ranked, else its id's hash.
    fn phase(&self) -> i64 {
        let period = self.settings.period_ns;
        match self.stagger {
            Some((rank, of)) => schedule::staggered_phase_ns(rank, of, period),
            None => schedule::phase_ns(self.pipeline.id(), period),
        }
    }

    /// The period, s.
    fn period_s(&self) -> f64 {
        self.settings.period_ns as f64 * 1e-9
    }

    /// [`Schedule::Instants`]: the k-th refit instant, pipeline s.
    fn instant(&self, k: u64) -> f64 {
        self.t0.unwrap_or(0.0) + HORIZON_WARMUP_S + k as f64 * self.period_s()
    }

    /// [`Schedule::Instants`]: whether a refit is due at an instant before `s`'s stamp (then
    /// the instant is used); instants with nothing new are jumped over in O(1).
    fn instant_before(&mut self, s: &InputSample) -> bool {
        if self.t0.is_none() || !s.p.iter().all(|v| v.is_finite()) {
            return false;
        }
        let t = self.pipeline.to_secs(s.stamp_ns);
        if self.instant(self.k) >= t {
            return false;
        }
        if !self.pipeline.has_new_samples() {
            self.k = self.first_instant_at_or_after(t);
            return false;
        }
        self.k += 1;
        true
    }

    /// [`Schedule::Instants`]: the smallest `k ≥ self.k` whose instant is at or after `t`.
    fn first_instant_at_or_after(&self, t: f64) -> u64 {
        let base = self.instant(0);
        let guess = ((t - base) / self.period_s()).floor();
        let mut k = if guess.is_finite() && guess > 0.0 {
            (guess as u64).max(self.k)
        } else {
            self.k
        };
        while k > self.k && self.instant(k - 1) >= t {
            k -= 1;
        }
        while self.instant(k) < t {
            k += 1;
        }
        k
    }

    /// [`Schedule::Instants`] at the end of the input: the instant at or after the last sample
    /// still fits it (nothing is held back).
    fn instants_to_the_end(&mut self) {
        let Some(t_end) = self.last_t else { return };
        if self.pipeline.has_new_samples() && self.instant(self.k) <= t_end + 1e-12 {
            self.k += 1;
            self.start_fit();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::baselines::{Hold, HoldConfig};
    use crate::engine::Predictor;

    const MS: i64 = 1_000_000;

    fn settings(period_ms: i64, stale_ms: i64) -> DriverSettings {
        DriverSettings {
            pipeline: PipelineSettings::default(),
            period_ns: period_ms * MS,
            stale_timeout_ns: stale_ms * MS,
        }
    }

    fn driver(schedule: Schedule) -> Driver<u32> {
        let f: PredictorFactory = std::sync::Arc::new(|| {
            Box::new(Hold::new(HoldConfig::default())) as Box<dyn Predictor>
        });
        Driver::new(
            Pipeline::new("o1", PipelineSettings::default(), f),
            settings(100, 1000),
            schedule,
        )
    }

    fn sample(t_ms: i64) -> InputSample {
        InputSample {
            stamp_ns: 1_000_000_000_000 + t_ms * MS,
            frame_id: "map".into(),
            p: [t_ms as f64 * 1e-3, 0.0, 0.0],
        }
    }

    /// Pushes a sample at its own stamp on the clock, polls everything; returns the stamps
    /// (ms) of the forecasts fitted and whether a stale was published.
    fn run(d: &mut Driver<u32>, ev: Event<u32>, fits: &mut Vec<i64>, stale: &mut usize) {
        d.push(ev);
        while let Some(a) = d.poll() {
            match a {
                Action::Fit => {
                    if let Some(o) = d.fit() {
                        fits.push((o.forecast.header.stamp.to_nanos() - 1_000_000_000_000) / MS);
                    }
                }
                Action::Stale { .. } => *stale += 1,
                _ => {}
            }
        }
    }

    fn at(t_ms: i64) -> Event<u32> {
        Event::Sample {
            sample: sample(t_ms),
            now_ns: Some(sample(t_ms).stamp_ns),
            tag: 0,
        }
    }

    #[test]
    fn slots_refit_once_per_period_on_the_sample_after_the_slot() {
        let mut d = driver(Schedule::Slots);
        let (mut fits, mut stale) = (vec![], 0);
        for t in (0..1000).step_by(20) {
            run(&mut d, at(t), &mut fits, &mut stale);
        }
        // The first sample fits; then one fit per 100 ms period, each on a sample of its own
        // period (whatever the phase).
        assert_eq!(fits[0], 0);
        assert!((9..=11).contains(&fits.len()), "{fits:?}");
        for w in fits.windows(2).skip(1) {
            assert!((80..=120).contains(&(w[1] - w[0])), "{fits:?}");
        }
        assert_eq!(stale, 0);
    }

    #[test]
    fn refit_due_at_names_the_samples_that_are_refitted_on() {
        let mut d = driver(Schedule::Slots);
        let (mut fits, mut stale) = (vec![], 0);
        let mut said = vec![];
        for t in (0..1000).step_by(20) {
            if d.refit_due_at(Some(sample(t).stamp_ns)) {
                said.push(t);
            }
            run(&mut d, at(t), &mut fits, &mut stale);
        }
        assert!(fits.len() >= 9, "{fits:?}");
        assert_eq!(said, fits);
        // eval's instants are not slots: never
        let d = driver(Schedule::Instants);
        assert!(!d.refit_due_at(Some(sample(0).stamp_ns)));
    }

    #[test]
    fn a_stagger_moves_the_refit_phase() {
        let mut d = driver(Schedule::Slots);
        // Alone: rank 0 of 1, the middle of the period (50 ms of 100).
        d.push(Event::Stagger { rank: 0, of: 1 });
        let (mut fits, mut stale) = (vec![], 0);
        for t in (0..400).step_by(20) {
            run(&mut d, at(t), &mut fits, &mut stale);
        }
        assert_eq!(fits, [0, 60, 160, 260, 360]);
        // Ranked 3 of 4: slots at 87.5 ms of each period, from the next refit on.
        d.push(Event::Stagger { rank: 3, of: 4 });
        for t in (400..700).step_by(20) {
            run(&mut d, at(t), &mut fits, &mut stale);
        }
        assert_eq!(&fits[5..], [460, 500, 600]);
    }

    #[test]
    fn ticks_refit_a_paused_input_then_go_stale_and_it_comes_back() {
        let mut d = driver(Schedule::Slots);
        let (mut fits, mut stale) = (vec![], 0);
        run(&mut d, at(0), &mut fits, &mut stale);
        run(&mut d, at(20), &mut fits, &mut stale);
        assert_eq!(fits, [0]);
        let t0 = sample(0).stamp_ns;
        // Ticks every 100 ms: the paused input's last sample is fitted once, and the obstacle
        // goes stale after 1 s without a sample, once.
        for k in 1..20 {
            let now_ns = Some(t0 + k * 100 * MS);
            run(&mut d, Event::Tick { now_ns }, &mut fits, &mut stale);
        }
        assert_eq!(fits, [0, 20]);
        assert_eq!(stale, 1);
        assert!(d.is_stale());
        assert_eq!(d.next_wake_ns(), None);
        d.push(at(2500));
        let mut back = false;
        while let Some(a) = d.poll() {
            back |= matches!(a, Action::Receiving);
            if matches!(a, Action::Fit) {
                d.fit();
            }
        }
        assert!(back && !d.is_stale());
    }

    #[test]
    fn a_paused_clock_stops_staleness() {
        let mut d = driver(Schedule::Slots);
        let (mut fits, mut stale) = (vec![], 0);
        run(&mut d, at(0), &mut fits, &mut stale);
        // Simulation time paused: ticks keep coming with the same time.
        for _ in 0..100 {
            let now_ns = Some(sample(0).stamp_ns);
            run(&mut d, Event::Tick { now_ns }, &mut fits, &mut stale);
        }
        assert_eq!(stale, 0);
        // Before any clock (None), nothing goes stale either.
        let mut d = driver(Schedule::Slots);
        d.push(Event::Sample {
            sample: sample(0),
            now_ns: None,
            tag: 0,
        });
        while let Some(a) = d.poll() {
            if matches!(a, Action::Fit) {
                d.fit();
            }
        }
        run(&mut d, Event::Tick { now_ns: None }, &mut fits, &mut stale);
        assert_eq!(stale, 0);
    }

    #[test]
    fn a_clock_that_jumps_back_resets_the_history_once_and_refits_again() {
        // A bag played in a loop with `--clock`: the stamps and the clock restart.
        let mut d = driver(Schedule::Slots);
        let (mut fits, mut stale) = (vec![], 0);
        for lap in 0..2 {
            for t in (0..1000).step_by(20) {
                run(&mut d, at(t), &mut fits, &mut stale);
                let now_ns = Some(sample(t + 10).stamp_ns);
                run(&mut d, Event::Tick { now_ns }, &mut fits, &mut stale);
            }
            assert!(fits.len() >= 9 * (lap + 1), "{fits:?}");
        }
        // The jump back: one stale notice (the history reset), then the second lap refits.
        assert_eq!(stale, 1);
        assert_eq!(fits.iter().filter(|&&t| t == 0).count(), 2, "{fits:?}");
    }

    #[test]
    fn a_burst_is_taken_whole_before_the_refit() {
        let mut d = driver(Schedule::Slots);
        for t in [0, 20, 40] {
            d.push(at(t));
        }
        let (mut accepted, mut fitted_at) = (0, None);
        while let Some(a) = d.poll() {
            match a {
                Action::Accepted(_) => accepted += 1,
                Action::Fit => {
                    fitted_at = Some(accepted);
                    d.fit();
                }
                _ => {}
            }
        }
        assert_eq!((accepted, fitted_at), (3, Some(3)));
    }

    #[test]
    fn instants_follow_eval_s_horizon_schedule() {
        let mut d = driver(Schedule::Instants);
        let (mut fits, mut stale) = (vec![], 0);
        for t in (0..=1500).step_by(20) {
            run(&mut d, at(t), &mut fits, &mut stale);
        }
        // Instants at 1.0, 1.1, … s, each fitted with the samples stamped at or before it.
        assert_eq!(fits, [1000, 1100, 1200, 1300, 1400]);
        // The last sample is at the 1.5 s instant: fitted at the end.
        run(&mut d, Event::End, &mut fits, &mut stale);
        assert_eq!(fits.last(), Some(&1500));
        // No staleness on this schedule.
        let now_ns = Some(sample(9000).stamp_ns);
        run(&mut d, Event::Tick { now_ns }, &mut fits, &mut stale);
        assert_eq!(stale, 0);
    }

    #[test]
    fn next_wake_skips_to_the_tick_that_matters() {
        let mut d = driver(Schedule::Slots);
        let (mut fits, mut stale) = (vec![], 0);
        run(&mut d, at(0), &mut fits, &mut stale);
        let t0 = sample(0).stamp_ns;
        // Nothing new since the fit: only staleness is ahead.
        assert_eq!(d.next_wake_ns(), Some(t0 + 1000 * MS));
        run(&mut d, at(20), &mut fits, &mut stale);
        let w = d.next_wake_ns().unwrap();
        assert!(
            w >= sample(20).stamp_ns + 100 * MS && w <= t0 + 1020 * MS,
            "{w}"
        );
    }
}
