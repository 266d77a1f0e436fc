//! The HTTP/JSON API: [`router`] and its handlers. Handlers are adapters: read the body, run
//! the library call on the worker pool, write the same JSON as the CLI (`hexaslide evaluate`,
//! `hexaslide fk`, `hexaslide plan`, `hexaslide robot --format json`), byte for byte; plan and
//! evaluate answer the CLI's `--svg` figure instead when the client accepts `image/svg+xml`.

use std::sync::{Arc, OnceLock};
use std::time::Instant;

use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{DefaultBodyLimit, Path, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{MethodRouter, get, post};

use super::error::ServiceError;
use super::guard::TokenName;
use super::state::{AppState, INLINE_BODY_BYTES};
use super::telemetry;
use crate::api::{self, ApiError, FkRequest, RobotFile};
use crate::plot::{self, PlotLimits};

pub use super::routes::ROUTES;
use super::routes::route_label;

/// The number of samples an answer carries, for the request's log line.
#[derive(Debug, Clone, Copy)]
struct SampleCount(usize);

/// The HTTP API on `state`.
pub fn router(state: AppState) -> Router {
    let body_limit = state.limits().body_bytes;
    let mut router = Router::new();
    for &(method, path) in ROUTES {
        router = router.route(path, handler(method, path));
    }
    router
        .fallback(no_route)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(middleware::from_fn_with_state(state.guard().clone(), super::guard::http_guard))
        .layer(middleware::from_fn(observe))
        .with_state(state)
}

fn handler(method: &str, path: &str) -> MethodRouter<AppState> {
    match (method, path) {
        ("POST", "/v1/evaluate") => post(evaluate),
        ("POST", "/v1/fk") => post(fk),
        ("POST", "/v1/plan") => post(plan),
        ("POST", "/v1/gcode/translate") => post(translate_gcode),
        ("POST", "/v1/capacity") => post(capacity),
        ("POST", "/v1/workspace") => post(workspace),
        ("POST", "/v1/calibrate") => post(calibrate),
        ("POST", "/v1/calibration/poses") => post(calibration_poses),
        ("GET", "/v1/robots") => get(list_robots),
        ("GET", "/v1/robots/{name}") => get(get_robot),
        ("GET", "/openapi.json") => get(openapi),
        ("GET", "/healthz") => get(healthz),
        ("GET", "/readyz") => get(readyz),
        ("GET", "/metrics") => get(metrics),
        ("GET", "/") => get(|h: HeaderMap| async move { super::page::asset("/", &h) }),
        ("GET", "/app.js") => get(|h: HeaderMap| async move { super::page::asset("/app.js", &h) }),
        ("GET", "/app.css") => get(|h: HeaderMap| async move { super::page::asset("/app.css", &h) }),
        _ => unreachable!("ROUTES lists {method} {path} but no handler serves it"),
    }
}

/// Request id, one log line, metrics.
async fn observe(req: Request, next: Next) -> Response {
    let start = Instant::now();
    let id = telemetry::request_id(req.headers().get("x-request-id"));
    let method = req.method().clone();
    let route = route_label(req.uri().path());
    let mut res = next.run(req).await;
    if let Ok(v) = HeaderValue::from_str(&id) {
        res.headers_mut().insert("x-request-id", v);
    }
    if let Some(v) = telemetry::instance() {
        res.headers_mut().insert(telemetry::INSTANCE_HEADER, v.clone());
    }
    // Whatever a browser would render (the page, an SVG figure) cannot be framed or load
    // anything from elsewhere.
    let rendered = res.headers().get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).is_some_and(|t| {
        let t = t.trim_start().to_ascii_lowercase();
        t.starts_with("text/html") || t.starts_with(SVG)
    });
    if rendered {
        super::page::protect(res.headers_mut());
    }
    let seconds = start.elapsed().as_secs_f64();
    let status = res.status();
    let token = res.extensions().get::<TokenName>().map(|t| t.0.clone());
    let token = token.as_deref().unwrap_or("-");
    telemetry::record_request("http", route, status.as_str(), token, seconds);
    let samples = res.extensions().get::<SampleCount>().map(|s| s.0);
    let quiet = telemetry::quiet_probe(route, status.is_success());
    telemetry::request_line!(
        quiet,
        transport = "http",
        request_id = %id,
        method = %method,
        route,
        status = status.as_u16(),
        token,
        duration_ms = seconds * 1e3,
        samples,
        "request"
    );
    res
}

/// A body that could not be read: over the limit (413) or broken (400).
fn body_error(e: BytesRejection, limit: usize) -> ServiceError {
    if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ServiceError::TooLarge {
            field: String::new(),
            message: format!("the body exceeds the limit of {limit} bytes"),
        }
    } else {
        ApiError::invalid("", e.body_text()).into()
    }
}

/// Parses a JSON body exactly as the CLI does (same messages, same field paths).
fn parse<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, ServiceError> {
    Ok(api::from_json(body_text(body)?)?)
}

/// The body as text, or the error naming it not UTF-8.
fn body_text(body: &[u8]) -> Result<&str, ApiError> {
    std::str::from_utf8(body).map_err(|e| ApiError::invalid("", format!("the body is not UTF-8: {e}")))
}

/// The CLI's output: compact JSON and a newline (`pretty` as `--pretty` / `robot --format json`).
fn to_json<T: serde::Serialize>(value: &T, pretty: bool) -> Result<Vec<u8>, ServiceError> {
    let mut out = Vec::with_capacity(128);
    if pretty {
        serde_json::to_writer_pretty(&mut out, value)
    } else {
        serde_json::to_writer(&mut out, value)
    }
    .map_err(encoding_error)?;
    out.push(b'\n');
    Ok(out)
}

/// An answer that could not be encoded.
fn encoding_error(e: serde_json::Error) -> ServiceError {
    ServiceError::Internal(format!("encoding the answer: {e}"))
}

fn json_response(body: impl IntoResponse, samples: Option<usize>) -> Response {
    let mut res = ([(header::CONTENT_TYPE, "application/json")], body).into_response();
    if let Some(n) = samples {
        res.extensions_mut().insert(SampleCount(n));
    }
    res
}

/// POST /v1/evaluate: the `hexaslide evaluate` JSON, or with `Accept: image/svg+xml` its
/// figure (the `evaluate --svg` file). An answer of more than
/// [`super::planstream::EVALUATE_CHUNK_SAMPLES`] samples is computed a chunk at a time as the
/// client reads ([`super::planstream::EvaluateChunks`]); its first [`HOLD_BYTES`] are held
/// back, so that an answer of at most that size is sent whole (with its length, or as an
/// error status when a sample fails), and a longer one streams, cut (the body ends early, not
/// valid JSON) if a later sample fails.
async fn evaluate(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    use super::planstream::{EVALUATE_CHUNK_SAMPLES, EvaluateChunks, Piece, StreamBody, produce};
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let svg = wants_svg(&headers);
    let small = body.len() <= INLINE_BODY_BYTES;
    let deadline = state.deadline();
    let answer = state
        .run_small(small, deadline.clone(), move |state, deadline| {
            let loan = state.lend_for(body.len(), api::bulk::PARALLEL_BYTES);
            let threads = loan.threads();
            let req = api::bulk::parse_evaluate(body_text(&body)?, threads)?;
            if svg {
                let robot = req.robot.clone();
                let resp = state.evaluate(req, deadline, threads)?;
                let robot = state.robots().resolve(&robot)?;
                let n = resp.samples.len();
                return Ok(Evaluated::Whole(
                    Answer::Svg(plot::evaluate_svg(&resp, &PlotLimits::of(&robot))),
                    n,
                ));
            }
            state.check_samples(req.samples.len())?;
            let mut cursor =
                api::bulk::EvaluateCursor::new(&state.robots(), req, state.limits().max_samples)?;
            let n = cursor.count();
            let head = cursor.head()?;
            if n > EVALUATE_CHUNK_SAMPLES {
                return Ok(Evaluated::Streamed(head, Box::new(cursor)));
            }
            let samples =
                cursor.next_chunk(n, threads, || deadline.check()).map_err(|e| deadline.or_cancelled(e))?;
            metrics::counter!("hexaslide_samples_total", "call" => "evaluate").increment(n as u64);
            super::state::count_violations(cursor.take_violation_kinds());
            let pieces = vec![head, samples, cursor.tail()?];
            Ok(Evaluated::Whole(Answer::Pieces(pieces.into_iter().map(Bytes::from).collect()), n))
        })
        .await;
    let (head, cursor) = match answer {
        Ok(Evaluated::Whole(out, n)) => return out.held(&state, &deadline, Some(n)).await,
        Ok(Evaluated::Streamed(head, cursor)) => (head, *cursor),
        Err(e) => return negotiated(e.into_response()),
    };
    let n = cursor.count();
    let mut rx = produce(state, EvaluateChunks::new(cursor, deadline), Bytes::from(head));
    let mut ahead = Vec::new();
    let mut held_back = 0;
    while held_back < HOLD_BYTES {
        match rx.recv().await {
            Some(Piece::Data(b, held)) => {
                held_back += b.len();
                ahead.push(super::memory::attach(b, held));
            }
            Some(Piece::End) => return Answer::Pieces(ahead).into_response(Some(n)),
            Some(Piece::Failed(e)) => return negotiated(e.into_response()),
            None => return negotiated(ServiceError::Overloaded.into_response()),
        }
    }
    negotiated(json_response(Body::new(StreamBody::after(ahead, rx)), Some(n)))
}

/// The bytes of a long evaluate answer held back before it is sent (8 MiB: 1,200 to 4,000
/// samples, by the groups asked for).
pub const HOLD_BYTES: usize = 8 << 20;

/// An evaluate answer: whole, or its head and the cursor of its samples.
enum Evaluated {
    Whole(Answer, usize),
    Streamed(Vec<u8>, Box<api::bulk::EvaluateCursor>),
}

/// POST /v1/fk: the `hexaslide fk` JSON.
async fn fk(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let answer = state
        .run(state.deadline(), move |state, _| {
            let req: FkRequest = parse(&body)?;
            to_json(&state.forward(&req)?, false)
        })
        .await;
    match answer {
        Ok(json) => json_response(json, Some(1)),
        Err(e) => e.into_response(),
    }
}

/// POST /v1/plan, by the Accept header ([`plan_format`]): the `hexaslide plan` JSON, its
/// figure (the `plan --svg` file), or streamed as the `plan --csv` CSV or as NDJSON (a header
/// line: the JSON answer without `samples`; then one sample per line), computed a chunk at a
/// time as the client reads (`super::planstream`).
async fn plan(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let format = match plan_format(&headers) {
        Ok(f) => f,
        Err(e) => return negotiated(e.into_response()),
    };
    if matches!(format, PlanFormat::Csv | PlanFormat::Ndjson) {
        return negotiated(plan_streamed(state, body, format).await);
    }
    let svg = format == PlanFormat::Svg;
    let deadline = state.deadline();
    let answer = state
        .run(deadline.clone(), move |state, deadline| {
            let req: api::plan::PlanRequest = parse(&body)?;
            let resp = super::planstream::plan_whole(state, &req, deadline)?;
            let out = if svg {
                let robot = state.robots().resolve(&req.robot)?;
                Answer::Svg(plot::plan_svg(&resp, &PlotLimits::of(&robot)))
            } else {
                Answer::Json(to_json(&resp, false)?)
            };
            Ok((out, resp.samples.len()))
        })
        .await;
    match answer {
        Ok((out, n)) => out.held(&state, &deadline, Some(n)).await,
        Err(e) => negotiated(e.into_response()),
    }
}

/// A streamed plan: planned (and checked) first, so that an error is a whole problem answer;
/// then the header and the samples as the client reads them.
async fn plan_streamed(state: AppState, body: Bytes, format: PlanFormat) -> Response {
    use super::planstream::{
        Delivery, Encode, HTTP_CHUNK_SAMPLES, PlanSamples, StreamBody, plan_unsampled, produce,
    };
    let planned = state
        .run(state.deadline(), move |state, deadline| {
            let req: api::plan::PlanRequest = parse(&body)?;
            let (header, cursor) = plan_unsampled(state, &req, deadline, Delivery::Streamed)?;
            let mut first = Vec::with_capacity(1024);
            match format {
                PlanFormat::Csv => {
                    api::csv::write_plan_header(&mut first, cursor.pose_state(), cursor.motor())
                        .map_err(|e| ServiceError::Internal(format!("encoding the answer: {e}")))?
                }
                _ => first = to_json(&header, false)?,
            }
            Ok((first, header.sample_count, cursor))
        })
        .await;
    let (first, count, cursor) = match planned {
        Ok(p) => p,
        Err(e) => return e.into_response(),
    };
    let encode: Encode<Bytes> = match format {
        PlanFormat::Csv => Arc::new(|first, count, period, samples| {
            let mut out = Vec::with_capacity(samples.len() * 900);
            // Writing into a Vec cannot fail.
            let _ = api::csv::write_plan_rows(&mut out, &samples, first, count, period);
            Bytes::from(out)
        }),
        _ => Arc::new(|_, _, _, samples| {
            let mut out = Vec::with_capacity(samples.len() * 1100);
            for s in &samples {
                // Numbers and arrays of numbers: encoding cannot fail.
                let _ = serde_json::to_writer(&mut out, s);
                out.push(b'\n');
            }
            Bytes::from(out)
        }),
    };
    let failed: Option<fn(&ServiceError) -> Bytes> = match format {
        PlanFormat::Ndjson => Some(|e| {
            let mut line =
                serde_json::to_vec(&serde_json::json!({ "error": e.problem() })).unwrap_or_default();
            line.push(b'\n');
            Bytes::from(line)
        }),
        _ => None,
    };
    let source = PlanSamples::new(cursor, HTTP_CHUNK_SAMPLES, encode, Bytes::len);
    let rx = produce(state, source, Bytes::from(first));
    let mut res = ([(header::CONTENT_TYPE, format.media_type())], Body::new(StreamBody::new(rx, failed)))
        .into_response();
    res.extensions_mut().insert(SampleCount(count));
    res
}

/// The answers `POST /v1/plan` can give.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanFormat {
    /// `application/json` (the default).
    Json,
    /// `image/svg+xml`: the figure.
    Svg,
    /// `text/csv`: streamed.
    Csv,
    /// `application/x-ndjson`: streamed.
    Ndjson,
}

/// The CSV media type.
pub const CSV: &str = "text/csv";
/// The NDJSON media type.
pub const NDJSON: &str = "application/x-ndjson";

impl PlanFormat {
    const ALL: [(&'static str, PlanFormat); 4] = [
        ("application/json", PlanFormat::Json),
        (SVG, PlanFormat::Svg),
        (CSV, PlanFormat::Csv),
        (NDJSON, PlanFormat::Ndjson),
    ];

    /// The Content-Type of the answer.
    pub fn media_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::Svg => SVG,
            Self::Csv => "text/csv; charset=utf-8; header=present",
            Self::Ndjson => NDJSON,
        }
    }
}

/// The plan's answer by the Accept header: the type with the highest q above 0 (a type named
/// exactly before a wildcard of the same q, then the one listed first); `*/*` and
/// `application/*` give JSON, `image/*` the figure, `text/*` CSV. No Accept header: JSON. A
/// header none of whose types the endpoint can give: 406, naming them and the four it gives.
pub fn plan_format(headers: &HeaderMap) -> Result<PlanFormat, ServiceError> {
    let mut best: Option<(f64, bool, usize, PlanFormat)> = None;
    let mut asked = Vec::new();
    for (media, q, position) in accept_items(headers) {
        let (format, exact) = match media.as_str() {
            "*/*" | "application/*" => (Some(PlanFormat::Json), false),
            "image/*" => (Some(PlanFormat::Svg), false),
            "text/*" => (Some(PlanFormat::Csv), false),
            m => (PlanFormat::ALL.iter().find(|(t, _)| *t == m).map(|&(_, f)| f), true),
        };
        asked.push(media.clone());
        let Some(format) = format else { continue };
        if !(q > 0.0) {
            continue;
        }
        let better = match best {
            None => true,
            Some((bq, bexact, _, _)) => q > bq || (q == bq && exact && !bexact),
        };
        if better {
            best = Some((q, exact, position, format));
        }
    }
    match best {
        Some((_, _, _, f)) => Ok(f),
        None if asked.is_empty() => Ok(PlanFormat::Json),
        None => Err(ServiceError::NotAcceptable(format!(
            "accept: POST /v1/plan cannot answer {} (or was refused them with q=0); it answers application/json, \
             image/svg+xml, text/csv and application/x-ndjson",
            asked.join(", ")
        ))),
    }
}

/// The media ranges of the Accept headers, in order: (lower-case type, q (default 1), position
/// from 1). Empty items are skipped.
fn accept_items(headers: &HeaderMap) -> Vec<(String, f64, usize)> {
    let mut out = Vec::new();
    for value in headers.get_all(header::ACCEPT) {
        let Ok(text) = value.to_str() else { continue };
        for item in text.split(',') {
            let mut parts = item.split(';');
            let media = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            if media.is_empty() {
                continue;
            }
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q=").or_else(|| p.trim().strip_prefix("Q=")))
                .find_map(|q| q.trim().parse::<f64>().ok())
                .unwrap_or(1.0);
            out.push((media, q, out.len() + 1));
        }
    }
    out
}

/// The SVG media type of a figure.
pub const SVG: &str = "image/svg+xml";

/// The answer of a call that can also draw it.
enum Answer {
    Json(Vec<u8>),
    /// JSON in the pieces it was encoded in.
    Pieces(Vec<Bytes>),
    Svg(String),
}

impl Answer {
    /// Its bytes.
    fn len(&self) -> usize {
        match self {
            Self::Json(b) => b.len(),
            Self::Pieces(p) => p.iter().map(Bytes::len).sum(),
            Self::Svg(s) => s.len(),
        }
    }

    /// The response, once room for it is made in the answer memory (within `deadline`),
    /// which its body holds until it is dropped.
    async fn held(
        self,
        state: &AppState,
        deadline: &super::state::Deadline,
        samples: Option<usize>,
    ) -> Response {
        let held = match state.hold(self.len(), deadline).await {
            Ok(h) => h,
            Err(e) => return negotiated(e.into_response()),
        };
        let attach = |b: Bytes| super::memory::attach(b, held.clone());
        let this = match self {
            Self::Json(b) => Self::Pieces(vec![attach(b.into())]),
            Self::Pieces(p) => Self::Pieces(p.into_iter().map(attach).collect()),
            Self::Svg(s) => {
                let mut res = ([(header::CONTENT_TYPE, SVG)], Body::from(attach(s.into()))).into_response();
                if let Some(n) = samples {
                    res.extensions_mut().insert(SampleCount(n));
                }
                return negotiated(res);
            }
        };
        this.into_response(samples)
    }

    fn into_response(self, samples: Option<usize>) -> Response {
        let res = match self {
            Self::Json(body) => json_response(body, samples),
            Self::Pieces(pieces) => json_response(Body::new(Pieces::new(pieces)), samples),
            Self::Svg(body) => {
                let mut res = ([(header::CONTENT_TYPE, SVG)], body).into_response();
                if let Some(n) = samples {
                    res.extensions_mut().insert(SampleCount(n));
                }
                res
            }
        };
        negotiated(res)
    }
}

/// A body sent as the pieces it was encoded in, its length declared (`Content-Length`): a long
/// answer copied into one buffer cost a pass over it, into fresh pages.
struct Pieces(std::collections::VecDeque<Bytes>);

impl Pieces {
    fn new(pieces: Vec<Bytes>) -> Self {
        Pieces(pieces.into_iter().filter(|p| !p.is_empty()).collect())
    }
}

impl http_body::Body for Pieces {
    type Data = Bytes;
    type Error = std::convert::Infallible;

    fn poll_frame(
        mut self: std::pin::Pin<&mut Self>,
        _: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Option<Result<http_body::Frame<Bytes>, Self::Error>>> {
        std::task::Poll::Ready(self.0.pop_front().map(|p| Ok(http_body::Frame::data(p))))
    }

    fn is_end_stream(&self) -> bool {
        self.0.is_empty()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        http_body::SizeHint::with_exact(self.0.iter().map(|p| p.len() as u64).sum())
    }
}

/// Marks an answer that depends on the Accept header (for caches).
fn negotiated(mut res: Response) -> Response {
    res.headers_mut().insert(header::VARY, HeaderValue::from_static("accept"));
    res
}

/// Whether the client asks for the figure: its Accept header names `image/svg+xml` with a q
/// above 0, and above that of `application/json` (on a tie, whichever it lists first). No
/// Accept, `*/*` or `image/*` alone: JSON, as before.
pub fn wants_svg(headers: &HeaderMap) -> bool {
    let (mut svg, mut json) = (None, None);
    for (media, q, position) in accept_items(headers) {
        match media.as_str() {
            SVG if svg.is_none() => svg = Some((q, position)),
            "application/json" if json.is_none() => json = Some((q, position)),
            _ => {}
        }
    }
    match (svg, json) {
        (Some((qs, _)), None) => qs > 0.0,
        (Some((qs, ps)), Some((qj, pj))) => qs > 0.0 && (qs > qj || (qs == qj && ps < pj)),
        (None, _) => false,
    }
}

/// POST /v1/gcode/translate: the `hexaslide gcode` JSON.
async fn translate_gcode(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let answer = state
        .run(state.deadline(), move |state, _| {
            let req: api::gcode::TranslateRequest = parse(&body)?;
            to_json(&state.translate_gcode(&req)?, false)
        })
        .await;
    match answer {
        Ok(json) => json_response(json, None),
        Err(e) => e.into_response(),
    }
}

/// POST /v1/capacity: the `hexaslide capacity` JSON.
async fn capacity(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let answer = state
        .run(state.deadline(), move |state, _| {
            let req: api::capacity::CapacityRequest = parse(&body)?;
            to_json(&state.capacity(&req)?, false)
        })
        .await;
    match answer {
        Ok(json) => json_response(json, Some(1)),
        Err(e) => e.into_response(),
    }
}

/// POST /v1/workspace: the `hexaslide workspace` JSON (`svg` inside it when `heatmap` asks).
async fn workspace(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let answer = state
        .run(state.deadline(), move |state, deadline| {
            let req: api::capacity::WorkspaceRequest = parse(&body)?;
            let resp = state.workspace(&req, deadline)?;
            Ok((to_json(&resp, false)?, resp.points.len()))
        })
        .await;
    match answer {
        Ok((json, n)) => json_response(json, Some(n)),
        Err(e) => e.into_response(),
    }
}

/// POST /v1/calibrate: the `hexaslide calibrate` JSON.
async fn calibrate(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let answer = state
        .run(state.deadline(), move |state, deadline| {
            let req: api::calibration::CalibrateRequest = parse(&body)?;
            let resp = state.calibrate(&req, deadline)?;
            Ok((to_json(&resp, false)?, req.measurements.len()))
        })
        .await;
    match answer {
        Ok((json, n)) => json_response(json, Some(n)),
        Err(e) => e.into_response(),
    }
}

/// POST /v1/calibration/poses: the `hexaslide calibration-poses` JSON.
async fn calibration_poses(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(e) => return body_error(e, state.limits().body_bytes).into_response(),
    };
    let answer = state
        .run(state.deadline(), move |state, deadline| {
            let req: api::calibration_poses::PosesRequest = parse(&body)?;
            let resp = state.calibration_poses(&req, deadline)?;
            Ok((to_json(&resp, false)?, req.count))
        })
        .await;
    match answer {
        Ok((json, n)) => json_response(json, Some(n)),
        Err(e) => e.into_response(),
    }
}

/// GET /v1/robots: `{"robots": [names, sorted]}`.
async fn list_robots(State(state): State<AppState>) -> Response {
    let robots = state.robots();
    let names: Vec<&str> = robots.names().collect();
    match to_json(&serde_json::json!({ "robots": names }), false) {
        Ok(json) => json_response(json, None),
        Err(e) => e.into_response(),
    }
}

/// GET /v1/robots/{name}: the robot file, as `hexaslide robot NAME --format json` prints it.
async fn get_robot(State(state): State<AppState>, name: Result<Path<String>, PathRejection>) -> Response {
    let answer = match name {
        Ok(Path(name)) => robot_file(&state, &name).and_then(|f| to_json(&f, true)),
        Err(e) => Err(ApiError::invalid("name", e.body_text()).into()),
    };
    match answer {
        Ok(json) => json_response(json, None),
        Err(e) => e.into_response(),
    }
}

/// The robot file of a known robot; NOT_FOUND names the field `name`.
pub(crate) fn robot_file(state: &AppState, name: &str) -> Result<RobotFile, ServiceError> {
    let robot = state.robots().get(name).ok_or_else(|| {
        ApiError::not_found(
            "name",
            format!(
                "no robot named {name:?}; known robots: {}",
                state.robots().names().collect::<Vec<_>>().join(", ")
            ),
        )
    })?;
    Ok(RobotFile::from_spec(robot.spec()))
}

/// GET /openapi.json: the document of this server's guard (tokens on or off, rate limited or
/// not), each of the four kinds built once.
async fn openapi(State(state): State<AppState>) -> Response {
    static DOCS: [OnceLock<Vec<u8>>; 4] = [const { OnceLock::new() }; 4];
    let guard = state.guard();
    let kind = usize::from(guard.has_tokens()) * 2 + usize::from(guard.has_rate_limit());
    let body = DOCS[kind].get_or_init(|| to_json(&super::openapi::document(guard), true).unwrap_or_default());
    json_response(body.clone(), None)
}

/// GET /healthz: the process is up.
async fn healthz() -> Response {
    json_response(b"{\"status\":\"ok\"}\n".to_vec(), None)
}

/// GET /readyz: 200 while serving, 503 while draining.
async fn readyz(State(state): State<AppState>) -> Response {
    if state.is_stuck() {
        // Every worker holds a computation its cancellation did not stop.
        let mut res = json_response(b"{\"status\":\"stuck\"}\n".to_vec(), None);
        *res.status_mut() = StatusCode::SERVICE_UNAVAILABLE;
        res
    } else if state.is_ready() {
        json_response(b"{\"status\":\"ready\"}\n".to_vec(), None)
    } else {
        let mut res = json_response(b"{\"status\":\"draining\"}\n".to_vec(), None);
        *res.status_mut() = StatusCode::SERVICE_UNAVAILABLE;
        res
    }
}

/// The media type of the Prometheus text format.
const PROMETHEUS_TEXT: &str = "text/plain; version=0.0.4; charset=utf-8";

/// GET /metrics: Prometheus text format.
async fn metrics(State(state): State<AppState>) -> Response {
    ([(header::CONTENT_TYPE, PROMETHEUS_TEXT)], state.render_metrics()).into_response()
}

/// The open metrics listener (config `metrics`): only `GET /metrics`, without a token and
/// without the `token` label (the counts summed over tokens), so no token name is shown to
/// whoever can reach it.
pub fn metrics_router(state: AppState) -> Router {
    async fn open_metrics(State(state): State<AppState>) -> Response {
        let text = telemetry::without_token_label(&state.render_metrics());
        ([(header::CONTENT_TYPE, PROMETHEUS_TEXT)], text).into_response()
    }
    async fn only_metrics(req: Request) -> Response {
        ServiceError::NoRoute(format!(
            "no route {} {}; this listener serves only GET /metrics",
            req.method(),
            req.uri().path()
        ))
        .into_response()
    }
    Router::new().route("/metrics", get(open_metrics)).fallback(only_metrics).with_state(state)
}

async fn no_route(req: Request) -> Response {
    ServiceError::NoRoute(format!(
        "no route {} {}; GET /openapi.json lists the API",
        req.method(),
        req.uri().path()
    ))
    .into_response()
}

async fn method_not_allowed(req: Request) -> Response {
    ServiceError::MethodNotAllowed(format!("{} is not allowed on {}", req.method(), req.uri().path()))
        .into_response()
}
