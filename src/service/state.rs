//! The state both listeners share, and the bounded runner of CPU-bound work.
//!
//! Every computation runs on tokio's blocking pool behind a semaphore of `limits.workers`
//! permits, so the async threads only move bytes; the one exception is a tiny evaluate (at
//! most [`INLINE_SAMPLES`] samples, or an HTTP body of at most [`INLINE_BODY_BYTES`]), whose few
//! microseconds of work cost less than the hand-off to a worker and back, and which is
//! computed on the async thread that received it ([`AppState::run_small`]). Admission is bounded too
//! (`limits.max_pending`), and each request has a deadline that covers queueing and
//! computing; a long evaluate checks it between chunks of samples, so a timed-out request also
//! stops using its worker soon after. A long evaluate also borrows the workers that are idle
//! when it starts ([`AppState::lend_workers`]: their permits, held until it ends), and runs on
//! them too (`api::bulk`), so the threads at work never exceed `limits.workers`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use metrics_exporter_prometheus::PrometheusHandle;
use tokio::sync::Semaphore;

use super::config::Limits;
use super::error::ServiceError;
use super::guard::Guard;
use crate::api::{self, EvaluateRequest, EvaluateResponse, FkRequest, FkResponse, Robots};
use crate::cancel::Cancel;

/// An evaluate of at most this many samples is computed on the async thread (tens of
/// microseconds at most, exact model, friction and contributions included).
pub const INLINE_SAMPLES: usize = 8;

/// Idle workers lent to one request (`AppState::lend_workers`), returned when it drops.
#[derive(Debug)]
pub struct Loan {
    lent: usize,
    _permit: Option<tokio::sync::OwnedSemaphorePermit>,
}

impl Loan {
    /// No worker lent.
    fn none() -> Self {
        Loan { lent: 0, _permit: None }
    }

    /// The threads the request may run on: its own and the lent ones.
    pub fn threads(&self) -> usize {
        1 + self.lent
    }
}

impl Drop for Loan {
    fn drop(&mut self) {
        if self.lent > 0 {
            metrics::gauge!("hexaslide_busy_workers").decrement(self.lent as f64);
        }
    }
}

/// An HTTP evaluate body of at most this many bytes is computed on the async thread (it
/// cannot hold more than about ten samples).
pub const INLINE_BODY_BYTES: usize = 2048;

/// What every handler sees. Cheap to clone.
#[derive(Clone, Debug)]
pub struct AppState(Arc<Shared>);

/// The shared part of [`AppState`].
#[derive(Debug)]
pub struct Shared {
    /// Swapped whole when the robot directory is reloaded; a request keeps the set it started
    /// with.
    robots: std::sync::RwLock<Arc<Robots>>,
    limits: Limits,
    workers: Arc<Semaphore>,
    pending: Arc<Semaphore>,
    ready: AtomicBool,
    /// The deadlines of the computations running on the workers (one entry per running job).
    running: std::sync::Mutex<Vec<(u64, Instant)>>,
    /// Numbers the entries of `running`.
    job_ids: std::sync::atomic::AtomicU64,
    metrics: PrometheusHandle,
    guard: Guard,
    /// Tripped when the server stops: every request's token is its child.
    stopping: Cancel,
    /// The encoded answers waiting for their clients.
    memory: super::memory::AnswerMemory,
}

/// A request's time budget, and the token that stops its computation: it trips at the
/// deadline, when the request's client goes away (its handler is dropped before the work
/// ends, [`AppState::run`]) and when the server stops.
#[derive(Debug, Clone)]
pub struct Deadline {
    at: Instant,
    budget: Duration,
    cancel: Cancel,
    /// The server's token, the parent of `cancel`.
    parent: Cancel,
}

impl Deadline {
    /// A budget starting now (a token of its own: nothing but its deadline and
    /// [`Cancel::cancel`] trips it).
    pub fn after(budget: Duration) -> Self {
        Self::under(&Cancel::new(None), budget)
    }

    /// A budget starting now whose token is a child of `parent`.
    fn under(parent: &Cancel, budget: Duration) -> Self {
        let at = Instant::now() + budget;
        Self { at, budget, cancel: parent.child(Some(at)), parent: parent.clone() }
    }

    /// The shorter of this and `other` (a client's deadline), if any.
    pub fn min(self, other: Option<Duration>) -> Self {
        match other {
            Some(d) if Instant::now() + d < self.at => Self::under(&self.parent, d),
            _ => self,
        }
    }

    /// The token the computation asks ([`crate::cancel`]).
    pub fn cancel(&self) -> &Cancel {
        &self.cancel
    }

    /// An error once the budget is spent or the token has tripped.
    pub fn check(&self) -> Result<(), ServiceError> {
        if Instant::now() >= self.at || self.cancel.is_cancelled() {
            Err(ServiceError::Timeout(self.budget))
        } else {
            Ok(())
        }
    }

    /// The error of a computation that failed: the deadline's when its token has tripped
    /// (the computation stopped because of it), else `e`.
    pub fn or_cancelled(&self, e: impl Into<ServiceError>) -> ServiceError {
        if self.cancel.is_cancelled() { ServiceError::Timeout(self.budget) } else { e.into() }
    }
}

/// A computation past its deadline by this much while every worker is held so makes the
/// server not ready ([`AppState::is_stuck`]).
pub const STUCK_AFTER: Duration = Duration::from_secs(5);

/// A computation on a worker, listed in [`Shared::running`] while it lives.
struct Running {
    state: AppState,
    id: u64,
}

impl Running {
    fn new(state: &AppState, deadline: Instant) -> Self {
        let id = state.0.job_ids.fetch_add(1, Ordering::Relaxed);
        state.0.running.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push((id, deadline));
        Self { state: state.clone(), id }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        let mut running = self.state.0.running.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        running.retain(|&(id, _)| id != self.id);
    }
}

/// Trips a request's token when dropped before [`TripOnDrop::disarm`]: the handler's future
/// dropped (its client went away) or given up (the deadline).
struct TripOnDrop(Option<Cancel>);

impl TripOnDrop {
    fn disarm(&mut self) {
        self.0 = None;
    }
}

impl Drop for TripOnDrop {
    fn drop(&mut self) {
        if let Some(c) = self.0.take() {
            c.cancel();
        }
    }
}

impl AppState {
    /// State for these robots and limits, with no tokens and no rate limit.
    pub fn new(robots: Robots, limits: Limits) -> Self {
        let guard = Guard::open(limits.body_bytes);
        Self::with_guard(robots, limits, guard)
    }

    /// State for these robots and limits, requests checked by `guard`.
    pub fn with_guard(robots: Robots, limits: Limits, guard: Guard) -> Self {
        let workers = limits.worker_count();
        let pending = limits.max_pending;
        let memory = super::memory::AnswerMemory::new(limits.answer_memory_bytes);
        Self(Arc::new(Shared {
            robots: std::sync::RwLock::new(Arc::new(robots)),
            limits,
            workers: Arc::new(Semaphore::new(workers)),
            pending: Arc::new(Semaphore::new(pending)),
            ready: AtomicBool::new(true),
            running: std::sync::Mutex::new(Vec::new()),
            job_ids: std::sync::atomic::AtomicU64::new(0),
            metrics: super::telemetry::metrics_handle(),
            guard,
            stopping: Cancel::new(None),
            memory,
        }))
    }

    /// Stops the computation of every request (the server stops: after the drain, whatever
    /// still runs is cancelled, so that the process can end).
    pub fn cancel_all(&self) {
        self.0.stopping.cancel();
    }

    /// Room for `bytes` of an encoded answer (`limits.answer_memory_bytes`), waited for until
    /// `deadline`.
    pub async fn hold(&self, bytes: usize, deadline: &Deadline) -> Result<super::memory::Held, ServiceError> {
        let wait = deadline.at.saturating_duration_since(Instant::now());
        self.0.memory.hold(bytes, wait).await.map_err(|e| match e {
            ServiceError::Overloaded if Instant::now() >= deadline.at => {
                ServiceError::Timeout(deadline.budget)
            }
            e => e,
        })
    }

    /// The budget of encoded answers.
    pub fn memory(&self) -> &super::memory::AnswerMemory {
        &self.0.memory
    }

    /// Tokens, rate limit and body limit of every request.
    pub fn guard(&self) -> &Guard {
        &self.0.guard
    }

    /// The robots known by name (the set at this moment; see [`AppState::set_robots`]).
    pub fn robots(&self) -> Arc<Robots> {
        self.0.robots.read().unwrap_or_else(std::sync::PoisonError::into_inner).clone()
    }

    /// Replaces the robots known by name (a reload of the robot directory): requests that
    /// started keep the previous set.
    pub fn set_robots(&self, robots: Robots) {
        *self.0.robots.write().unwrap_or_else(std::sync::PoisonError::into_inner) = Arc::new(robots);
    }

    /// The request limits.
    pub fn limits(&self) -> &Limits {
        &self.0.limits
    }

    /// Whether the server takes new work (false while draining).
    pub fn is_ready(&self) -> bool {
        self.0.ready.load(Ordering::Relaxed)
    }

    /// Whether every worker runs a computation that is past its deadline by more than
    /// [`STUCK_AFTER`]: its cancellation has not stopped it, and no new request can be
    /// computed (readiness then fails, so a balancer sends the work elsewhere).
    pub fn is_stuck(&self) -> bool {
        let running = self.0.running.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let now = Instant::now();
        running.len() >= self.0.limits.worker_count() && running.iter().all(|&(_, d)| now > d + STUCK_AFTER)
    }

    /// Marks the server (not) ready.
    pub fn set_ready(&self, ready: bool) {
        self.0.ready.store(ready, Ordering::Relaxed);
    }

    /// Prometheus text of every metric.
    pub fn render_metrics(&self) -> String {
        self.0.metrics.run_upkeep();
        self.0.metrics.render()
    }

    /// The deadline of a request that starts now.
    pub fn deadline(&self) -> Deadline {
        Deadline::under(&self.0.stopping, Duration::from_millis(self.0.limits.timeout_ms))
    }

    /// Refuses more than `limits.max_samples` samples.
    pub fn check_samples(&self, n: usize) -> Result<(), ServiceError> {
        let max = self.0.limits.max_samples;
        if n > max {
            return Err(ServiceError::TooLarge {
                field: "samples".into(),
                message: format!("{n} samples exceed the server's limit of {max} per request"),
            });
        }
        Ok(())
    }

    /// Runs `f` on the blocking pool once a worker is free, within `deadline`. Refuses at once
    /// when `max_pending` requests are admitted already.
    pub async fn run<T, F>(&self, deadline: Deadline, f: F) -> Result<T, ServiceError>
    where
        T: Send + 'static,
        F: FnOnce(&AppState, &Deadline) -> Result<T, ServiceError> + Send + 'static,
    {
        let _admitted = self.0.pending.clone().try_acquire_owned().map_err(|_| ServiceError::Overloaded)?;
        // Dropped with this future before the work ends (the client went away, or the
        // deadline below gave up on it): the computation is told to stop.
        let mut trip = TripOnDrop(Some(deadline.cancel.clone()));
        let at = tokio::time::Instant::from_std(deadline.at);
        let permit = match tokio::time::timeout_at(at, self.0.workers.clone().acquire_owned()).await {
            Ok(Ok(p)) => p,
            Ok(Err(_)) => return Err(ServiceError::Internal("the worker semaphore is closed".into())),
            Err(_) => return Err(ServiceError::Timeout(deadline.budget)),
        };
        let state = self.clone();
        let budget = deadline.budget;
        let job = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let _running = Running::new(&state, deadline.at);
            let busy = metrics::gauge!("hexaslide_busy_workers");
            busy.increment(1.0);
            let r = deadline.check().and_then(|()| f(&state, &deadline));
            busy.decrement(1.0);
            r
        });
        match tokio::time::timeout_at(at, job).await {
            Ok(Ok(r)) => {
                trip.disarm();
                r
            }
            Ok(Err(e)) => Err(ServiceError::Internal(format!("computation failed: {e}"))),
            Err(_) => Err(ServiceError::Timeout(budget)),
        }
    }

    /// [`AppState::run`], or, when `small`, `f` at once on this thread (admission and the
    /// deadline still apply): for requests whose work is shorter than a worker hand-off.
    pub async fn run_small<T, F>(&self, small: bool, deadline: Deadline, f: F) -> Result<T, ServiceError>
    where
        T: Send + 'static,
        F: FnOnce(&AppState, &Deadline) -> Result<T, ServiceError> + Send + 'static,
    {
        if !small {
            return self.run(deadline, f).await;
        }
        let _admitted = self.0.pending.clone().try_acquire_owned().map_err(|_| ServiceError::Overloaded)?;
        deadline.check().and_then(|()| f(self, &deadline))
    }

    /// Idle workers lent to the long request running on this worker: up to `want` of them
    /// (none when every worker is busy or waited for), held until the returned loan drops.
    /// The request then runs on `threads()` threads, so that one request on an idle server
    /// uses its cores while the number of busy threads stays within `limits.workers`.
    pub fn lend_workers(&self, want: usize) -> Loan {
        for n in (1..=want.min(u32::MAX as usize)).rev() {
            if let Ok(permit) = self.0.workers.clone().try_acquire_many_owned(n as u32) {
                metrics::gauge!("hexaslide_busy_workers").increment(n as f64);
                return Loan { lent: n, _permit: Some(permit) };
            }
        }
        Loan::none()
    }

    /// [`AppState::lend_workers`] for a request of `size` (its samples or its body's bytes),
    /// when that is at least `parallel_from`: every idle worker.
    pub fn lend_for(&self, size: usize, parallel_from: usize) -> Loan {
        if size < parallel_from {
            return Loan::none();
        }
        self.lend_workers(self.0.limits.worker_count().saturating_sub(1))
    }

    /// `api::bulk::evaluate_parallel` on `threads` threads within the limits and the deadline
    /// (each sample is independent, so the numbers are those of one thread), the deadline
    /// checked by each thread before every `api::evaluate::CHUNK_SAMPLES` samples.
    pub fn evaluate(
        &self,
        req: EvaluateRequest,
        deadline: &Deadline,
        threads: usize,
    ) -> Result<EvaluateResponse, ServiceError> {
        self.check_samples(req.samples.len())?;
        let robots = &*self.robots();
        let max = self.0.limits.max_samples;
        let resp = api::bulk::evaluate_parallel(robots, &req, max, threads, || deadline.check())?;
        metrics::counter!("hexaslide_samples_total", "call" => "evaluate")
            .increment(resp.samples.len() as u64);
        count_violations(resp.samples.iter().flat_map(|s| s.violations.iter().flatten()).map(|v| &v.kind));
        Ok(resp)
    }

    /// `api::gcode::translate`.
    pub fn translate_gcode(
        &self,
        req: &api::gcode::TranslateRequest,
    ) -> Result<api::gcode::TranslateResponse, ServiceError> {
        Ok(api::gcode::translate(&self.robots(), req, Some(self.limits().max_moves))?)
    }

    /// `api::capacity::capacity`: the datasheet.
    pub fn capacity(
        &self,
        req: &api::capacity::CapacityRequest,
    ) -> Result<api::capacity::CapacityResponse, ServiceError> {
        let resp = api::capacity::capacity(&self.robots(), req)?;
        metrics::counter!("hexaslide_samples_total", "call" => "capacity").increment(1);
        Ok(resp)
    }

    /// `api::capacity::run_workspace` with the server's point limit (`limits.max_samples`,
    /// refused with 413 / RESOURCE_EXHAUSTED before any point is computed); the deadline is
    /// checked before the map starts.
    pub fn workspace(
        &self,
        req: &api::capacity::WorkspaceRequest,
        deadline: &Deadline,
    ) -> Result<api::capacity::WorkspaceResponse, ServiceError> {
        let max = self.0.limits.max_samples;
        let (_, grid) = api::capacity::workspace_grid(&self.robots(), req)?;
        if grid.len() > max {
            let e = api::capacity::too_many_points(&grid, max);
            return Err(ServiceError::TooLarge { field: e.field, message: e.message });
        }
        deadline.check()?;
        let threads = api::capacity::default_threads();
        let resp =
            api::capacity::run_workspace_cancellable(&self.robots(), req, max, threads, deadline.cancel())
                .map_err(|e| deadline.or_cancelled(e))?;
        metrics::counter!("hexaslide_samples_total", "call" => "workspace")
            .increment(resp.points.len() as u64);
        Ok(resp)
    }

    /// `api::calibration::calibrate`; the deadline's token is asked every iteration.
    pub fn calibrate(
        &self,
        req: &api::calibration::CalibrateRequest,
        deadline: &Deadline,
    ) -> Result<api::calibration::CalibrateResponse, ServiceError> {
        deadline.check()?;
        let resp = api::calibration::calibrate(&self.robots(), req, deadline.cancel())
            .map_err(|e| deadline.or_cancelled(e))?;
        metrics::counter!("hexaslide_samples_total", "call" => "calibrate")
            .increment(req.measurements.len() as u64);
        Ok(resp)
    }

    /// `api::calibration_poses::calibration_poses`; the token is asked at every step.
    pub fn calibration_poses(
        &self,
        req: &api::calibration_poses::PosesRequest,
        deadline: &Deadline,
    ) -> Result<api::calibration_poses::PosesResponse, ServiceError> {
        deadline.check()?;
        let resp = api::calibration_poses::calibration_poses(&self.robots(), req, deadline.cancel())
            .map_err(|e| deadline.or_cancelled(e))?;
        metrics::counter!("hexaslide_samples_total", "call" => "calibration_poses")
            .increment(req.count as u64);
        Ok(resp)
    }

    /// `api::forward`.
    pub fn forward(&self, req: &FkRequest) -> Result<FkResponse, ServiceError> {
        let resp = api::forward(&self.robots(), req)?;
        metrics::counter!("hexaslide_samples_total", "call" => "fk").increment(1);
        Ok(resp)
    }
}

/// Counts limit violations of the given kinds in `hexaslide_violations_total`.
pub fn count_violations<S: AsRef<str>>(kinds: impl IntoIterator<Item = S>) {
    for kind in kinds {
        metrics::counter!("hexaslide_violations_total", "kind" => kind.as_ref().to_owned()).increment(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A computation that ignores its cancellation and holds the only worker past its
    /// deadline by more than STUCK_AFTER makes the server stuck (not ready); when it ends the
    /// server is not stuck any more.
    #[test]
    fn a_worker_held_past_its_deadline_makes_the_server_stuck() {
        let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build().unwrap();
        let limits = Limits { workers: 1, ..Limits::default() };
        let state = AppState::new(Robots::builtin(), limits);
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let s = state.clone();
        let job = rt.spawn(async move {
            // Deadline 10 ms; the work waits for the test, whatever its token says.
            s.run(Deadline::after(Duration::from_millis(10)), move |_, _| {
                let _ = rx.recv();
                Ok(())
            })
            .await
        });
        std::thread::sleep(Duration::from_millis(200));
        assert!(!state.is_stuck(), "past its deadline by less than STUCK_AFTER");
        std::thread::sleep(STUCK_AFTER);
        assert!(state.is_stuck(), "the only worker is held past its deadline by more than STUCK_AFTER");
        tx.send(()).unwrap();
        let _ = rt.block_on(job);
        std::thread::sleep(Duration::from_millis(50));
        assert!(!state.is_stuck(), "the worker is free again");
    }

    #[test]
    fn a_loan_takes_the_idle_workers_and_gives_them_back() {
        let limits = Limits { workers: 3, ..Limits::default() };
        let state = AppState::new(Robots::builtin(), limits);
        // The request's own worker.
        let own = state.0.workers.clone().try_acquire_owned().expect("a worker");
        let small = state.lend_for(10, 512);
        assert_eq!(small.threads(), 1, "a short request borrows nothing");
        let first = state.lend_for(600, 512);
        assert_eq!(first.threads(), 3, "both idle workers");
        assert_eq!(state.lend_for(600, 512).threads(), 1, "none left");
        drop(first);
        let busy = state.0.workers.clone().try_acquire_owned().expect("a worker");
        assert_eq!(state.lend_for(600, 512).threads(), 2, "the one still idle");
        drop((busy, own));
        assert_eq!(state.0.workers.available_permits(), 3);
    }
}
