//! The gRPC API: `hexaslide.v1.Hexaslide` on the shared state, plus the layer that gives every
//! gRPC request (health and reflection included) a request id, a log line and metrics.

use std::future::Future;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::http::{self, HeaderValue};
use hexaslide_proto::v1 as pb;
use hexaslide_proto::v1::hexaslide_server::Hexaslide;
use tonic::{Request, Response, Status};

use super::convert;
use super::state::{AppState, Deadline, INLINE_SAMPLES};
use super::telemetry;

/// Samples per PlanStream chunk unless the request says (about 70 kB per chunk).
const DEFAULT_CHUNK_SAMPLES: u32 = 1000;
/// The largest chunk a request may ask for.
const MAX_CHUNK_SAMPLES: u32 = 100_000;

/// The `Hexaslide` service.
#[derive(Debug, Clone)]
pub struct GrpcService {
    state: AppState,
}

impl GrpcService {
    /// The service on `state`.
    pub fn new(state: AppState) -> Self {
        Self { state }
    }
}

/// The client's deadline (`grpc-timeout`: digits and a unit H, M, S, m, u or n).
fn client_deadline<T>(req: &Request<T>) -> Option<Duration> {
    let v = req.metadata().get("grpc-timeout")?.to_str().ok()?;
    let (digits, unit) = v.split_at(v.len().checked_sub(1)?);
    let n: u64 = digits.parse().ok()?;
    Some(match unit {
        "H" => Duration::from_secs(n.saturating_mul(3600)),
        "M" => Duration::from_secs(n.saturating_mul(60)),
        "S" => Duration::from_secs(n),
        "m" => Duration::from_millis(n),
        "u" => Duration::from_micros(n),
        "n" => Duration::from_nanos(n),
        _ => return None,
    })
}

impl GrpcService {
    /// The response of a whole answer, once room for its encoding is made in the answer
    /// memory (within `deadline`), held until its body is dropped (`listen::Guarded`).
    async fn held<M: prost::Message>(&self, msg: M, deadline: &Deadline) -> Result<Response<M>, Status> {
        let held = self.state.hold(msg.encoded_len(), deadline).await?;
        let mut res = Response::new(msg);
        res.extensions_mut().insert(held);
        Ok(res)
    }
}

#[tonic::async_trait]
impl Hexaslide for GrpcService {
    async fn plan(&self, req: Request<pb::PlanRequest>) -> Result<Response<pb::PlanResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline.clone(), move |state, deadline| {
                let req = convert::plan_request(&req)?;
                Ok(convert::plan_response(&super::planstream::plan_whole(state, &req, deadline)?))
            })
            .await?;
        self.held(resp, &deadline).await
    }

    type PlanStreamStream = PlanChunks;

    /// The plan is planned and checked first (an error is a status, never a partial stream);
    /// then a header and chunks of `chunk_samples` samples, each computed as the client reads
    /// (`super::planstream`): not capped by `limits.max_samples`, only by
    /// `limits.max_stream_samples`.
    async fn plan_stream(
        &self,
        req: Request<pb::PlanRequest>,
    ) -> Result<Response<Self::PlanStreamStream>, Status> {
        use super::planstream::{Delivery, Encode, PlanSamples, plan_unsampled, produce};
        use prost::Message;
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let chunk = req.chunk_samples.unwrap_or(DEFAULT_CHUNK_SAMPLES);
        if !(1..=MAX_CHUNK_SAMPLES).contains(&chunk) {
            return Err(Status::invalid_argument(format!(
                "chunk_samples: must be between 1 and {MAX_CHUNK_SAMPLES}, got {chunk}"
            )));
        }
        let chunk = chunk as usize;
        let (header, cursor) = self
            .state
            .run(deadline, move |state, deadline| {
                let req = convert::plan_request(&req)?;
                plan_unsampled(state, &req, deadline, Delivery::Streamed)
            })
            .await?;
        let header =
            pb::PlanChunk { chunk: Some(pb::plan_chunk::Chunk::Header(convert::plan_header(&header))) };
        let encode: Encode<pb::PlanChunk> = std::sync::Arc::new(|first, _, _, samples| pb::PlanChunk {
            chunk: Some(pb::plan_chunk::Chunk::Samples(convert::plan_columns(&samples, first))),
        });
        let source = PlanSamples::new(cursor, chunk, encode, |c: &pb::PlanChunk| c.encoded_len());
        let rx = produce(self.state.clone(), source, header);
        Ok(Response::new(PlanChunks { rx, done: false, held: None }))
    }

    async fn evaluate(
        &self,
        req: Request<pb::EvaluateRequest>,
    ) -> Result<Response<pb::EvaluateResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        // Refused before any work, conversion included.
        let columns = req.sample_columns.is_some();
        let count = req.samples.len().max(req.sample_columns.as_ref().map_or(0, |c| c.t.len()));
        self.state.check_samples(count)?;
        let small = count <= INLINE_SAMPLES;
        let resp = self
            .state
            .run_small(small, deadline.clone(), move |state, deadline| {
                let loan = state.lend_for(count, crate::api::bulk::PARALLEL_SAMPLES);
                let req = convert::evaluate_request(&req)?;
                let resp = state.evaluate(req, deadline, loan.threads())?;
                Ok(if columns {
                    convert::evaluate_columns_response(&resp)
                } else {
                    convert::evaluate_response(&resp)
                })
            })
            .await?;
        self.held(resp, &deadline).await
    }

    async fn forward_kinematics(
        &self,
        req: Request<pb::FkRequest>,
    ) -> Result<Response<pb::FkResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline, move |state, _| {
                let req = convert::fk_request(&req)?;
                Ok(convert::fk_response(&state.forward(&req)?))
            })
            .await?;
        Ok(Response::new(resp))
    }

    async fn list_robots(
        &self,
        _req: Request<pb::ListRobotsRequest>,
    ) -> Result<Response<pb::ListRobotsResponse>, Status> {
        let names = self.state.robots().names().map(str::to_string).collect();
        Ok(Response::new(pb::ListRobotsResponse { names }))
    }

    async fn get_robot(&self, req: Request<pb::GetRobotRequest>) -> Result<Response<pb::Robot>, Status> {
        let file = super::http::robot_file(&self.state, &req.get_ref().name)?;
        Ok(Response::new(convert::robot_out(&file)))
    }

    async fn translate_gcode(
        &self,
        req: Request<pb::TranslateGcodeRequest>,
    ) -> Result<Response<pb::TranslateGcodeResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline, move |state, _| {
                let req = convert::translate_request(&req)?;
                Ok(convert::translate_response(&state.translate_gcode(&req)?))
            })
            .await?;
        Ok(Response::new(resp))
    }

    async fn capacity(
        &self,
        req: Request<pb::CapacityRequest>,
    ) -> Result<Response<pb::CapacityResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline, move |state, _| {
                let req = convert::capacity_request(&req)?;
                Ok(convert::capacity_response(&state.capacity(&req)?))
            })
            .await?;
        Ok(Response::new(resp))
    }

    async fn workspace(
        &self,
        req: Request<pb::WorkspaceRequest>,
    ) -> Result<Response<pb::WorkspaceResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline, move |state, deadline| {
                let req = convert::workspace_request(&req)?;
                Ok(convert::workspace_response(&state.workspace(&req, deadline)?))
            })
            .await?;
        Ok(Response::new(resp))
    }

    async fn calibrate(
        &self,
        req: Request<pb::CalibrateRequest>,
    ) -> Result<Response<pb::CalibrateResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline, move |state, deadline| {
                let req = super::convert_calibration::calibrate_request(&req)?;
                Ok(super::convert_calibration::calibrate_response(&state.calibrate(&req, deadline)?))
            })
            .await?;
        Ok(Response::new(resp))
    }

    async fn calibration_poses(
        &self,
        req: Request<pb::CalibrationPosesRequest>,
    ) -> Result<Response<pb::CalibrationPosesResponse>, Status> {
        let deadline = self.state.deadline().min(client_deadline(&req));
        let req = req.into_inner();
        let resp = self
            .state
            .run(deadline, move |state, deadline| {
                let req = super::convert_calibration::poses_request(&req)?;
                Ok(super::convert_calibration::poses_response(&state.calibration_poses(&req, deadline)?))
            })
            .await?;
        Ok(Response::new(resp))
    }
}

/// The messages of a PlanStream: the pieces of `super::planstream::produce`, a failed chunk as
/// its status.
pub struct PlanChunks {
    rx: tokio::sync::mpsc::Receiver<super::planstream::Piece<pb::PlanChunk>>,
    done: bool,
    /// The room of the chunk given last, held until the next is asked for (tonic has then
    /// encoded it and handed it to the transport).
    held: Option<super::memory::Held>,
}

impl tokio_stream::Stream for PlanChunks {
    type Item = Result<pb::PlanChunk, Status>;

    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Self::Item>> {
        use super::planstream::Piece;
        if self.done {
            return Poll::Ready(None);
        }
        match self.rx.poll_recv(cx) {
            Poll::Pending => Poll::Pending,
            Poll::Ready(Some(Piece::Data(c, held))) => {
                self.held = Some(held);
                Poll::Ready(Some(Ok(c)))
            }
            Poll::Ready(Some(Piece::End)) => {
                self.done = true;
                Poll::Ready(None)
            }
            Poll::Ready(Some(Piece::Failed(e))) => {
                self.done = true;
                Poll::Ready(Some(Err(e.into())))
            }
            Poll::Ready(None) => {
                self.done = true;
                Poll::Ready(Some(Err(Status::aborted("the streamed plan was stopped"))))
            }
        }
    }
}

/// Tower layer for tonic's server: request id (`x-request-id`, echoed), one log line and the
/// request metrics per call. It also reports a message over `limits.body_bytes`, which tonic's
/// decoder answers with OUT_OF_RANGE, as RESOURCE_EXHAUSTED like every other size limit.
#[derive(Debug, Clone, Copy, Default)]
pub struct ObserveLayer;

impl<S> tower::Layer<S> for ObserveLayer {
    type Service = Observe<S>;
    fn layer(&self, inner: S) -> Observe<S> {
        Observe { inner }
    }
}

/// See [`ObserveLayer`].
#[derive(Debug, Clone)]
pub struct Observe<S> {
    inner: S,
}

type BoxFuture<T> = Pin<Box<dyn Future<Output = T> + Send>>;

/// Tonic's text for a message over the decoding limit (tonic-0.14 codec/decode.rs); the
/// `grpc-message` header carries it percent-encoded.
const DECODE_TOO_LARGE: &str = "Error, decoded message length too large";

impl<S, B, RB> tower::Service<http::Request<B>> for Observe<S>
where
    S: tower::Service<http::Request<B>, Response = http::Response<RB>>,
    S::Future: Send + 'static,
{
    type Response = S::Response;
    type Error = S::Error;
    type Future = BoxFuture<Result<S::Response, S::Error>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, mut req: http::Request<B>) -> Self::Future {
        let start = Instant::now();
        let id = telemetry::request_id(req.headers().get("x-request-id"));
        let id_value = HeaderValue::from_str(&id).ok();
        if let Some(v) = &id_value {
            req.headers_mut().insert("x-request-id", v.clone());
        }
        let route = route_label(req.uri().path());
        let fut = self.inner.call(req);
        Box::pin(async move {
            let mut res = fut.await?;
            let headers = res.headers_mut();
            if let Some(v) = id_value {
                headers.insert("x-request-id", v);
            }
            if let Some(v) = telemetry::instance() {
                headers.insert(telemetry::INSTANCE_HEADER, v.clone());
            }
            let too_large = headers.get("grpc-status").is_some_and(|c| c == "11")
                && headers
                    .get("grpc-message")
                    .and_then(|m| m.to_str().ok())
                    .is_some_and(|m| m.replace("%20", " ").starts_with(DECODE_TOO_LARGE));
            if too_large {
                headers.insert("grpc-status", HeaderValue::from_static("8"));
            }
            // Errors come "trailers-only", with the status in the headers; a call without one
            // succeeded (or, for a stream, failed later).
            let code = headers
                .get("grpc-status")
                .and_then(|c| c.to_str().ok())
                .and_then(|c| c.parse::<i32>().ok())
                .map_or(tonic::Code::Ok, tonic::Code::from);
            let seconds = start.elapsed().as_secs_f64();
            let status = format!("{code:?}");
            let token = res.extensions().get::<super::guard::TokenName>().map(|t| t.0.clone());
            let token = token.as_deref().unwrap_or("-");
            telemetry::record_request("grpc", route, &status, token, seconds);
            let quiet = telemetry::quiet_probe(route, code == tonic::Code::Ok);
            telemetry::request_line!(
                quiet,
                transport = "grpc",
                request_id = %id,
                route,
                status = %status,
                token,
                duration_ms = seconds * 1e3,
                "request"
            );
            Ok(res)
        })
    }
}

/// The `route` label of a gRPC path: the method of our service, or the service of the others
/// (bounded cardinality).
fn route_label(path: &str) -> &'static str {
    const METHODS: &[&str] = &[
        "/hexaslide.v1.Hexaslide/Plan",
        "/hexaslide.v1.Hexaslide/PlanStream",
        "/hexaslide.v1.Hexaslide/Evaluate",
        "/hexaslide.v1.Hexaslide/ForwardKinematics",
        "/hexaslide.v1.Hexaslide/ListRobots",
        "/hexaslide.v1.Hexaslide/GetRobot",
        "/hexaslide.v1.Hexaslide/TranslateGcode",
    ];
    const SERVICES: &[&str] = &[
        "/grpc.health.v1.Health/",
        "/grpc.reflection.v1.ServerReflection/",
        "/grpc.reflection.v1alpha.ServerReflection/",
    ];
    METHODS
        .iter()
        .find(|m| **m == path)
        .or_else(|| SERVICES.iter().find(|s| path.starts_with(**s)))
        .copied()
        .unwrap_or("unmatched")
}
