//! Plans answered in pieces. Every plan is planned first without its samples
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
use super::state::{AppState, Deadline};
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
    let mut p = crate::api::plan::prepare_plan(&state.robots(), req, limits.max_samples)?;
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
    /// The next part.
    Data(T),
    /// The samples could not be computed (an instant the trajectory cannot be evaluated at,
    /// an overloaded server): the stream ends with this error.
    Failed(ServiceError),
    /// Every sample was sent.
    End,
}

/// Encodes a chunk: (index of its first sample, the plan's sample count, the period, samples).
pub type Encode<T> = Arc<dyn Fn(usize, usize, f64, Vec<PlanSampleOut>) -> T + Send + Sync>;

/// Streams `first` (the header), then the samples of `cursor`, `chunk` at a time, each encoded
/// by `encode` on the worker that computed it. The receiver gets [`Piece::End`] after the last
/// chunk; it sees the channel close without it when the producer stopped: the client read
/// nothing for `limits.idle_timeout_ms`.
pub fn produce<T: Send + 'static>(
    state: AppState,
    mut cursor: SampleCursor,
    chunk: usize,
    first: T,
    encode: Encode<T>,
) -> mpsc::Receiver<Piece<T>> {
    let (tx, rx) = mpsc::channel(1);
    tokio::spawn(async move {
        let stall = Duration::from_millis(state.limits().idle_timeout_ms);
        let send = |piece: Piece<T>| {
            let tx = tx.clone();
            async move { matches!(tokio::time::timeout(stall, tx.send(piece)).await, Ok(Ok(()))) }
        };
        if !send(Piece::Data(first)).await {
            return;
        }
        while !cursor.is_done() {
            let encode = encode.clone();
            let job = state
                .run(state.deadline(), move |_, deadline| {
                    cursor.set_cancel(deadline.cancel().clone());
                    let first = cursor.position();
                    let samples = cursor.next_chunk(chunk)?;
                    let n = samples.len();
                    Ok((encode(first, cursor.count(), cursor.period(), samples), n, cursor))
                })
                .await;
            match job {
                Ok((data, n, c)) => {
                    cursor = c;
                    metrics::counter!("hexaslide_samples_total", "call" => "plan").increment(n as u64);
                    if !send(Piece::Data(data)).await {
                        tracing::info!(
                            sent = cursor.position(),
                            of = cursor.count(),
                            "streamed plan stopped: its client went away or read nothing for limits.idle_timeout_ms"
                        );
                        return;
                    }
                }
                Err(e) => {
                    let _ = send(Piece::Failed(e)).await;
                    return;
                }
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
}

impl StreamBody {
    /// The body of `rx`; `failed` gives the last line sent before the body is cut on an error.
    pub fn new(
        rx: mpsc::Receiver<Piece<bytes::Bytes>>,
        failed: Option<fn(&ServiceError) -> bytes::Bytes>,
    ) -> Self {
        Self { rx, failed, error: None, done: false }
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
        if let Some(e) = self.error.take() {
            self.done = true;
            return Poll::Ready(Some(Err(Cut(e.detail()))));
        }
        match self.rx.poll_recv(cx) {
            Poll::Pending => Poll::Pending,
            Poll::Ready(Some(Piece::Data(b))) => Poll::Ready(Some(Ok(http_body::Frame::data(b)))),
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
