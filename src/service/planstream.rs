//! Answers sent in pieces as they are computed: streamed plans, and long evaluate answers
//! ([`EvaluateChunks`]), through one producer ([`produce`]) and one HTTP body ([`StreamBody`]).
//!
//! Every plan is planned first without its samples
//! ([`plan_unsampled`]: the trajectory and its checks, so an error is a status, never a partial
//! answer, and the sample count is the plan's own); then its samples are computed from the
//! cursor: all at once for a whole answer (at most `limits.max_samples`), or, for a streamed
//! one (at most `limits.max_stream_samples`), a chunk at a time by [`produce`] as the client
//! reads: each chunk is computed on a worker (the worker is free between chunks), and the
//! producer waits while the chunk before it is still unsent (a channel of one), so a streamed
//! answer holds about three chunks in memory however long it is, and stops when its client
//! goes away or reads nothing for `limits.idle_timeout_ms`.

use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::sync::mpsc;

use super::error::ServiceError;
use super::memory::Held;
use super::state::{AppState, Deadline};
use crate::api::bulk::EvaluateCursor;
use crate::api::plan::{PlanRequest, PlanResponse, PlanSampleOut};
use crate::api::stream::SampleCursor;

/// Samples per chunk of a streamed HTTP answer (about 430 kB of CSV with the pose state).
pub const HTTP_CHUNK_SAMPLES: usize = 500;

/// Whether the answer is whole (one body or message: `limits.max_samples`) or streamed
/// (`limits.max_stream_samples`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// One JSON body, SVG figure or gRPC `Plan` message.
    Whole,
    /// CSV or NDJSON over HTTP, gRPC `PlanStream`.
    Streamed,
}

/// A coarser period that fits `duration` in `max` samples, rounded up to three digits.
fn fitting_period(duration: f64, max: usize) -> String {
    let p = duration / (max.saturating_sub(1).max(1)) as f64;
    if !(p.is_finite() && p > 0.0) {
        return format!("{p}");
    }
    let digits = 2 - p.log10().floor() as i32;
    let scale = 10f64.powi(digits);
    let up = (p * scale).ceil() / scale;
    format!("{:.*}", digits.max(0) as usize, up)
}

/// The 413 of a plan over its cap: which limit, its value, what the plan has, the ways out.
fn too_many(header: &PlanResponse, delivery: Delivery, limit: usize) -> ServiceError {
    let n = header.sample_count;
    let has = format!(
        "the plan has {n} samples ({} s at a sample_period of {} s)",
        header.duration, header.sample_period
    );
    let message = match delivery {
        Delivery::Whole => format!(
            "{has}, over the server's limit limits.max_samples = {limit} for a whole answer; ask for a coarser \
             sample_period (at least {} s fits), or for a streamed answer, which that limit does not cap: \
             over HTTP with Accept: text/csv or application/x-ndjson, over gRPC with PlanStream",
            fitting_period(header.duration, limit)
        ),
        Delivery::Streamed => format!(
            "{has}, over the server's limit limits.max_stream_samples = {limit} for a streamed answer; ask for \
             a coarser sample_period (at least {} s fits), or plan the program in parts",
            fitting_period(header.duration, limit)
        ),
    };
    ServiceError::TooLarge { field: "sample_period".into(), message }
}

/// Plans `req` on this worker without sampling it: the answer without its samples (with the
/// plan's exact `sample_count`) and the cursor of its samples, the count checked against the
/// cap of `delivery` (413 / RESOURCE_EXHAUSTED naming it).
pub fn plan_unsampled(
    state: &AppState,
    req: &PlanRequest,
    deadline: &Deadline,
    delivery: Delivery,
) -> Result<(PlanResponse, SampleCursor), ServiceError> {
    deadline.check()?;
    let limits = state.limits();
    let mut p =
        crate::api::plan::prepare_plan(&state.robots(), req, limits.max_samples, Some(limits.max_moves))?;
    let (moves, max_moves) = (p.input.waypoints.len().saturating_sub(1), limits.max_moves);
    if moves > max_moves {
        let (field, what) =
            if p.gcode.is_some() { ("gcode", "the program's moves") } else { ("waypoints", "moves") };
        return Err(ServiceError::TooLarge {
            field: field.into(),
            message: format!(
                "{moves} {what} exceed the server's limit of {max_moves} per request (limits.max_moves): split the program into several plans"
            ),
        });
    }
    // The planner asks the request's token (its deadline, its client, the server stopping).
    p.opts.cancel = deadline.cancel().clone();
    let (header, cursor) = p.plan_unsampled().map_err(|e| deadline.or_cancelled(e))?;
    let limit = match delivery {
        Delivery::Whole => limits.max_samples,
        Delivery::Streamed => limits.max_stream_samples,
    };
    if header.sample_count > limit {
        return Err(too_many(&header, delivery, limit));
    }
    for v in &header.checks.violations {
        metrics::counter!("hexaslide_violations_total", "kind" => v.kind.clone()).increment(1);
    }
    Ok((header, cursor))
}

/// The whole answer of `req` (samples included), the deadline checked between chunks.
pub fn plan_whole(
    state: &AppState,
    req: &PlanRequest,
    deadline: &Deadline,
) -> Result<PlanResponse, ServiceError> {
    let (mut header, mut cursor) = plan_unsampled(state, req, deadline, Delivery::Whole)?;
    let mut samples = Vec::with_capacity(cursor.count());
    while !cursor.is_done() {
        deadline.check()?;
        samples.extend(
            cursor.next_chunk(crate::api::evaluate::CHUNK_SAMPLES).map_err(|e| deadline.or_cancelled(e))?,
        );
    }
    metrics::counter!("hexaslide_samples_total", "call" => "plan").increment(samples.len() as u64);
    header.samples = samples;
    Ok(header)
}

/// One piece of a streamed answer.
#[derive(Debug)]
pub enum Piece<T> {
    /// The next part, and its room in the answer memory (`limits.answer_memory_bytes`),
    /// held until the transport is done with it.
    Data(T, Held),
    /// The samples could not be computed (an instant the trajectory cannot be evaluated at,
    /// a bad evaluate sample, an overloaded server): the stream ends with this error.
    Failed(ServiceError),
    /// Every sample was sent.
    End,
}

/// Encodes a chunk: (index of its first sample, the plan's sample count, the period, samples).
pub type Encode<T> = Arc<dyn Fn(usize, usize, f64, Vec<PlanSampleOut>) -> T + Send + Sync>;

/// What a streamed answer is computed from, a chunk at a time on a worker.
pub trait Chunks: Send + 'static {
    /// A chunk as the transport takes it.
    type Out: Send + 'static;
    /// The call, for the samples metric and the log: "plan" or "evaluate".
    const CALL: &'static str;
    /// Whether every chunk was produced.
    fn is_done(&self) -> bool;
    /// (samples produced, samples in all), for the log.
    fn progress(&self) -> (usize, usize);
    /// The next chunk and its samples, computed on this worker within `deadline`.
    fn next(&mut self, state: &AppState, deadline: &Deadline) -> Result<(Self::Out, usize), ServiceError>;
    /// The piece after the last chunk, if any (computed on the async thread: small).
    fn last(&mut self) -> Result<Option<Self::Out>, ServiceError> {
        Ok(None)
    }
    /// The bytes `out` holds, for the answer memory.
    fn size(&self, out: &Self::Out) -> usize;
    /// The time budget of the next chunk: a chunk's own (`limits.timeout_ms`) by default, as
    /// for a streamed plan, whose samples come at the client's pace.
    fn deadline(&self, state: &AppState) -> Deadline {
        state.deadline()
    }
}

/// A plan's samples, encoded by `encode`.
pub struct PlanSamples<T> {
    cursor: SampleCursor,
    chunk: usize,
    encode: Encode<T>,
    size: fn(&T) -> usize,
}

impl<T> PlanSamples<T> {
    /// The samples of `cursor`, `chunk` at a time, each chunk encoded by `encode` and `size`
    /// bytes large.
    pub fn new(cursor: SampleCursor, chunk: usize, encode: Encode<T>, size: fn(&T) -> usize) -> Self {
        Self { cursor, chunk, encode, size }
    }
}

impl<T: Send + 'static> Chunks for PlanSamples<T> {
    type Out = T;
    const CALL: &'static str = "plan";

    fn is_done(&self) -> bool {
        self.cursor.is_done()
    }

    fn progress(&self) -> (usize, usize) {
        (self.cursor.position(), self.cursor.count())
    }

    fn next(&mut self, _: &AppState, deadline: &Deadline) -> Result<(T, usize), ServiceError> {
        self.cursor.set_cancel(deadline.cancel().clone());
        let first = self.cursor.position();
        let samples = self.cursor.next_chunk(self.chunk)?;
        let n = samples.len();
        Ok(((self.encode)(first, self.cursor.count(), self.cursor.period(), samples), n))
    }

    fn size(&self, out: &T) -> usize {
        (self.size)(out)
    }
}

/// Samples per chunk of an evaluate answer sent as it is computed (2 to 7 MB of JSON, by the
/// groups asked for).
pub const EVALUATE_CHUNK_SAMPLES: usize = 2048;

/// An evaluate answer's samples ([`EvaluateCursor`]), then its last fields, all within the
/// request's deadline (an evaluate is one computation, sent as it goes).
pub struct EvaluateChunks {
    cursor: EvaluateCursor,
    tail: bool,
    deadline: Deadline,
}

impl EvaluateChunks {
    /// The samples of `cursor`, [`EVALUATE_CHUNK_SAMPLES`] at a time, within `deadline`.
    pub fn new(cursor: EvaluateCursor, deadline: Deadline) -> Self {
        Self { cursor, tail: false, deadline }
    }
}

impl Chunks for EvaluateChunks {
    type Out = bytes::Bytes;
    const CALL: &'static str = "evaluate";

    fn is_done(&self) -> bool {
        self.cursor.is_done()
    }

    fn progress(&self) -> (usize, usize) {
        (self.cursor.position(), self.cursor.count())
    }

    fn next(&mut self, state: &AppState, deadline: &Deadline) -> Result<(bytes::Bytes, usize), ServiceError> {
        let loan = state.lend_for(EVALUATE_CHUNK_SAMPLES, crate::api::bulk::PARALLEL_SAMPLES);
        let before = self.cursor.position();
        let chunk = self
            .cursor
            .next_chunk(EVALUATE_CHUNK_SAMPLES, loan.threads(), || deadline.check())
            .map_err(|e: ServiceError| deadline.or_cancelled(e))?;
        super::state::count_violations(self.cursor.take_violation_kinds());
        Ok((chunk.into(), self.cursor.position() - before))
    }

    fn last(&mut self) -> Result<Option<bytes::Bytes>, ServiceError> {
        if std::mem::replace(&mut self.tail, true) {
            return Ok(None);
        }
        let tail =
            self.cursor.tail().map_err(|e| ServiceError::Internal(format!("encoding the answer: {e}")))?;
        Ok(Some(tail.into()))
    }

    fn size(&self, out: &bytes::Bytes) -> usize {
        out.len()
    }

    fn deadline(&self, _: &AppState) -> Deadline {
        self.deadline.clone()
    }
}

/// Streams `first` (the header), then the chunks of `source`, each computed on a worker (the
/// worker free between chunks) and given room in the answer memory before it is sent. The
/// receiver gets [`Piece::End`] after the last chunk; it sees the channel close without it
/// when the producer stopped: the client read nothing for `limits.idle_timeout_ms` (or went
/// away), or no room was made in the answer memory for as long.
pub fn produce<C: Chunks>(state: AppState, mut source: C, first: C::Out) -> mpsc::Receiver<Piece<C::Out>> {
    let (tx, rx) = mpsc::channel(1);
    tokio::spawn(async move {
        let stall = Duration::from_millis(state.limits().idle_timeout_ms);
        let send = |piece: Piece<C::Out>| {
            let tx = tx.clone();
            async move { matches!(tokio::time::timeout(stall, tx.send(piece)).await, Ok(Ok(()))) }
        };
        let stopped = |source: &C| {
            let (sent, of) = source.progress();
            tracing::info!(
                call = C::CALL,
                sent,
                of,
                "streamed answer stopped: its client went away or read nothing for limits.idle_timeout_ms"
            );
        };
        let room = |bytes: usize| state.memory().hold(bytes, stall);
        let Ok(held) = room(source.size(&first)).await else { return };
        if !send(Piece::Data(first, held)).await {
            return;
        }
        while !source.is_done() {
            let job = state
                .run(source.deadline(&state), move |state, deadline| {
                    let r = source.next(state, deadline);
                    Ok((r, source))
                })
                .await;
            let (data, n) = match job {
                Ok((Ok(chunk), s)) => {
                    source = s;
                    chunk
                }
                Ok((Err(e), _)) | Err(e) => {
                    let _ = send(Piece::Failed(e)).await;
                    return;
                }
            };
            metrics::counter!("hexaslide_samples_total", "call" => C::CALL).increment(n as u64);
            let held = match room(source.size(&data)).await {
                Ok(h) => h,
                Err(e) => {
                    let _ = send(Piece::Failed(e)).await;
                    return;
                }
            };
            if !send(Piece::Data(data, held)).await {
                stopped(&source);
                return;
            }
        }
        match source.last() {
            Ok(Some(last)) => {
                let Ok(held) = room(source.size(&last)).await else { return };
                if !send(Piece::Data(last, held)).await {
                    return;
                }
            }
            Ok(None) => {}
            Err(e) => {
                let _ = send(Piece::Failed(e)).await;
                return;
            }
        }
        let _ = send(Piece::End).await;
    });
    rx
}

/// The HTTP body of a streamed answer: the pieces of [`produce`] as they come; an error (the
/// body cut, so that the client never takes a partial answer for a whole one) when the samples
/// fail (after `failed`'s last words, the NDJSON error line) or the producer stopped.
pub struct StreamBody {
    rx: mpsc::Receiver<Piece<bytes::Bytes>>,
    failed: Option<fn(&ServiceError) -> bytes::Bytes>,
    error: Option<ServiceError>,
    done: bool,
    /// Pieces received before the body was made, sent first.
    ahead: std::collections::VecDeque<bytes::Bytes>,
}

impl StreamBody {
    /// The body of `rx`; `failed` gives the last line sent before the body is cut on an error.
    pub fn new(
        rx: mpsc::Receiver<Piece<bytes::Bytes>>,
        failed: Option<fn(&ServiceError) -> bytes::Bytes>,
    ) -> Self {
        Self { rx, failed, error: None, done: false, ahead: Default::default() }
    }

    /// The body of `rx` after `ahead`, pieces already received from it.
    pub fn after(ahead: Vec<bytes::Bytes>, rx: mpsc::Receiver<Piece<bytes::Bytes>>) -> Self {
        Self { ahead: ahead.into(), ..Self::new(rx, None) }
    }
}

/// Why a streamed body was cut.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Cut(String);

impl http_body::Body for StreamBody {
    type Data = bytes::Bytes;
    type Error = Cut;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<bytes::Bytes>, Cut>>> {
        if self.done {
            return Poll::Ready(None);
        }
        if let Some(b) = self.ahead.pop_front() {
            return Poll::Ready(Some(Ok(http_body::Frame::data(b))));
        }
        if let Some(e) = self.error.take() {
            self.done = true;
            return Poll::Ready(Some(Err(Cut(e.detail()))));
        }
        match self.rx.poll_recv(cx) {
            Poll::Pending => Poll::Pending,
            Poll::Ready(Some(Piece::Data(b, held))) => {
                Poll::Ready(Some(Ok(http_body::Frame::data(super::memory::attach(b, held)))))
            }
            Poll::Ready(Some(Piece::End)) => {
                self.done = true;
                Poll::Ready(None)
            }
            Poll::Ready(Some(Piece::Failed(e))) => match self.failed {
                Some(f) => {
                    let line = f(&e);
                    self.error = Some(e);
                    Poll::Ready(Some(Ok(http_body::Frame::data(line))))
                }
                None => {
                    self.done = true;
                    Poll::Ready(Some(Err(Cut(e.detail()))))
                }
            },
            Poll::Ready(None) => {
                self.done = true;
                Poll::Ready(Some(Err(Cut("the streamed plan was stopped".into()))))
            }
        }
    }

    fn is_end_stream(&self) -> bool {
        self.done
    }
}
