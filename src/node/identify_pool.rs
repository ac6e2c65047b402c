//! The node's identification threads: where the obstacles' identifications run, off the
//! forecasts' path.
//!
//! A forecast is cheap once its models are identified (`engine::identify`): the obstacle's task
//! publishes it from the models installed last, and the identifications the driver asks for
//! between the forecasts ([`crate::driver::Action::Identify`]) queue here, at most one per
//! obstacle. The threads run under the idle scheduling policy (`SCHED_IDLE`; nice 19 where
//! that is refused): on a busy core every forecast, DDS read and write goes first, and
//! identification uses the time left. A thread woken for a sample preempts an identification at
//! once; at nice 19 alone it could wait for the identification's time slice (at 100 obstacles on
//! one core the sample-to-received-path median was about 15 % longer). When that time
//! is short (many obstacles on a slow core) the models age — they are re-anchored on the newest
//! samples at every forecast — instead of the forecasts arriving late.

use crate::pipeline::{Found, Identification};
use std::sync::{mpsc, Arc, Mutex};
use std::time::Instant;
use tokio::sync::oneshot;

/// What an identification found and the time it took to run, ms.
pub type Done = (Found, f64);

type Request = (Identification, oneshot::Sender<Done>);

/// A handle on the identification threads (cloned into every obstacle task). The threads end
/// when the last handle is dropped, after the job they are running.
#[derive(Clone)]
pub struct IdentifyPool {
    tx: mpsc::Sender<Request>,
}

impl IdentifyPool {
    /// Starts `threads` threads (at least one) under `SCHED_IDLE`. Errors: a thread could not be
    /// started.
    pub fn start(threads: usize) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel::<Request>();
        let rx = Arc::new(Mutex::new(rx));
        for i in 0..threads.max(1) {
            let rx = rx.clone();
            std::thread::Builder::new()
                .name(format!("identify-{i}"))
                .spawn(move || {
                    lower_priority();
                    loop {
                        // one thread waits in `recv`, the others for the lock
                        let next = match rx.lock() {
                            Ok(rx) => rx.recv(),
                            Err(_) => return,
                        };
                        let Ok((id, reply)) = next else { return };
                        let t0 = Instant::now();
                        let found = id.run();
                        let _ = reply.send((found, t0.elapsed().as_secs_f64() * 1e3));
                    }
                })?;
        }
        Ok(Self { tx })
    }

    /// Queues `id`. The receiver gets what it found, or an error when the threads are gone.
    pub fn submit(&self, id: Identification) -> oneshot::Receiver<Done> {
        let (reply, rx) = oneshot::channel();
        // a send error drops `reply`, which the receiver sees as an error
        let _ = self.tx.send((id, reply));
        rx
    }
}

/// Puts the calling thread at nice 19 and under `SCHED_IDLE` (Linux: `setpriority` on the
/// thread's id, then `sched_setscheduler` on the calling thread; elsewhere nothing). Lowering
/// needs no privilege; a failure leaves the step before it in place.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: plain system calls on the calling thread; `param` outlives the call that reads it.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 19);
        let param = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::config::EngineConfig;
    use crate::engine::{PredictorKind, PredictorSpec};
    use crate::input::InputSample;
    use crate::pipeline::{factory, Pipeline, PipelineSettings};

    #[test]
    fn an_identification_runs_on_a_pool_thread_under_sched_idle_and_installs() {
        let spec = PredictorSpec::new(PredictorKind::Wsindy, EngineConfig::default()).unwrap();
        let mut p = Pipeline::new("o1", PipelineSettings::default(), factory(spec));
        for k in 0..200i64 {
            let t = k as f64 * 0.02;
            p.offer(&InputSample {
                stamp_ns: 1_000_000_000 + k * 20_000_000,
                frame_id: "map".into(),
                p: [t.cos() * 3.0, t.sin() * 3.0, 1.0],
            });
        }
        let pool = IdentifyPool::start(1).unwrap();
        let id = p.identification().expect("wsindy identifies");
        let (found, ms) = pool.submit(id).blocking_recv().expect("the pool answers");
        assert!(ms > 0.0);
        p.install(found);
        let out = p.refit().expect("a forecast");
        assert_eq!(
            out.forecast.status_text, "ok",
            "the installed model is used"
        );
        // the threads' nice value and policy (fields 19 and 41 of /proc/<tid>/stat)
        let prio = std::fs::read_dir("/proc/self/task")
            .unwrap()
            .filter_map(|e| {
                let stat = std::fs::read_to_string(e.ok()?.path().join("stat")).ok()?;
                let rest = &stat[stat.rfind(')')? + 2..];
                let f: Vec<&str> = rest.split(' ').collect();
                (stat.contains("(identify-0)"))
                    .then(|| (f[16].parse::<i64>().unwrap(), f[38].parse::<i32>().unwrap()))
            })
            .next();
        assert_eq!(prio, Some((19, libc::SCHED_IDLE)));
    }
}
