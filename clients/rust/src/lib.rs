//! # hexaslide-client
//!
//! Async client of the HexaSlide service's gRPC API (`hexaslide.v1.Hexaslide`): inverse
//! kinematics and Newton-Euler inverse dynamics of platform samples ([`Client::evaluate`]),
//! forward kinematics ([`Client::fk`]), the server's robots ([`Client::robots`],
//! [`Client::get_robot`]) and waypoint planning ([`Client::plan`], [`Client::plan_stream`]).
//!
//! The stubs are generated at build time from `proto/hexaslide/v1/hexaslide.proto` (crate
//! `hexaslide-proto`); the message types are re-exported as [`pb`]. The proto file's header
//! gives the conventions: SI units, poses `[x, y, z, psi, theta, phi]`, per-leg 3-vectors
//! flattened leg-major into 18 numbers, `optional` fields for the JSON's defaults.
//!
//! ```no_run
//! # async fn demo() -> Result<(), Box<dyn std::error::Error>> {
//! use hexaslide_client::{Client, pb};
//!
//! let client = Client::connect("http://127.0.0.1:50051").await?;
//! let answer = client
//!     .evaluate(pb::EvaluateRequest {
//!         samples: vec![hexaslide_client::sample(0.0, [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0])],
//!         ..Default::default()
//!     })
//!     .await?;
//! println!("actuator forces (N): {:?}", answer.samples[0].force);
//! # Ok(()) }
//! ```
//!
//! ## Errors
//!
//! Calls return the server's [`Status`]: INVALID_ARGUMENT (malformed or out-of-domain input),
//! NOT_FOUND (unknown robot), FAILED_PRECONDITION (unreachable or singular pose, or a plan
//! rejected for its violations: a google.rpc.ErrorInfo carries them as JSON),
//! RESOURCE_EXHAUSTED (message or sample count over the server's limits, or overloaded),
//! DEADLINE_EXCEEDED (the server's time budget or [`ClientConfig::timeout`]). [`bad_field`]
//! gives the offending field's path (`samples[0].pose`).
//!
//! ## TLS and tokens
//!
//! An `https://` URL connects over TLS; [`ClientConfig::ca_pem`] gives the CA that signed the
//! server's certificate (required: the client trusts no other roots), and
//! [`ClientConfig::identity_pem`] a client certificate for a server with mutual TLS.
//! [`ClientConfig::token`] is sent as `authorization: Bearer TOKEN` metadata with every call
//! (also through [`Client::raw`]); it never appears in `Debug` output.
//!
//! ```no_run
//! # async fn demo() -> Result<(), Box<dyn std::error::Error>> {
//! use hexaslide_client::{Client, ClientConfig};
//!
//! let config = ClientConfig {
//!     ca_pem: Some(std::fs::read("ca.pem")?),
//!     token: Some(std::env::var("HEXASLIDE_TOKEN")?),
//!     ..Default::default()
//! };
//! let client = Client::connect_with("https://planner.example:50051", &config).await?;
//! # Ok(()) }
//! ```
//!
//! ## Message sizes
//!
//! An evaluate answer is about 1.7 kB per sample, so this client accepts answers of up to
//! [`ClientConfig::max_decoding_message_size`] (256 MiB by default; tonic's own default is
//! 4 MiB). The server has its own limits on requests (`limits.body_bytes`,
//! `limits.max_samples`).

use std::time::Duration;

pub use hexaslide_proto::v1 as pb;
use hexaslide_proto::v1::hexaslide_client::HexaslideClient;
use tonic::metadata::{AsciiMetadataValue, MetadataValue};
use tonic::service::Interceptor;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Endpoint, Identity};
pub use tonic::{Code, Status};

/// Connection settings.
#[derive(Clone)]
pub struct ClientConfig {
    /// Deadline of each call (sent to the server as `grpc-timeout`). Default 30 s.
    pub timeout: Option<Duration>,
    /// Time to establish the connection. Default 5 s.
    pub connect_timeout: Duration,
    /// Largest answer accepted, bytes. Default 256 MiB.
    pub max_decoding_message_size: usize,
    /// Largest request sent, bytes. Default 64 MiB (the server's default limit is 16 MiB).
    pub max_encoding_message_size: usize,
    /// CA certificates (PEM) that sign the server's certificate; needed for `https://`.
    pub ca_pem: Option<Vec<u8>>,
    /// Client certificate chain and key (PEM), for a server with mutual TLS.
    pub identity_pem: Option<(Vec<u8>, Vec<u8>)>,
    /// The name the server's certificate must carry; default the URL's host.
    pub domain: Option<String>,
    /// Access token, sent as `authorization: Bearer TOKEN` with every call.
    pub token: Option<String>,
}

impl std::fmt::Debug for ClientConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClientConfig")
            .field("timeout", &self.timeout)
            .field("connect_timeout", &self.connect_timeout)
            .field("max_decoding_message_size", &self.max_decoding_message_size)
            .field("max_encoding_message_size", &self.max_encoding_message_size)
            .field("ca_pem", &self.ca_pem.as_ref().map(|p| format!("{} bytes", p.len())))
            .field("identity_pem", &self.identity_pem.as_ref().map(|_| "<set>"))
            .field("domain", &self.domain)
            .field("token", &self.token.as_ref().map(|_| "<redacted>"))
            .finish()
    }
}

impl Default for ClientConfig {
    fn default() -> Self {
        Self {
            timeout: Some(Duration::from_secs(30)),
            connect_timeout: Duration::from_secs(5),
            max_decoding_message_size: 256 << 20,
            max_encoding_message_size: 64 << 20,
            ca_pem: None,
            identity_pem: None,
            domain: None,
            token: None,
        }
    }
}

/// Adds the `authorization` metadata of [`ClientConfig::token`] to every call.
#[derive(Clone)]
pub struct Auth(Option<AsciiMetadataValue>);

impl std::fmt::Debug for Auth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Auth(<redacted>)" } else { "Auth(None)" })
    }
}

impl Interceptor for Auth {
    fn call(&mut self, mut req: tonic::Request<()>) -> Result<tonic::Request<()>, Status> {
        if let Some(v) = &self.0 {
            req.metadata_mut().insert("authorization", v.clone());
        }
        Ok(req)
    }
}

/// The transport of a [`Client`]: the channel with its token.
pub type Transport = InterceptedService<Channel, Auth>;

/// Could not connect.
#[derive(Debug)]
pub struct ConnectError {
    url: String,
    source: ConnectCause,
}

#[derive(Debug)]
enum ConnectCause {
    Transport(tonic::transport::Error),
    Config(String),
}

impl std::fmt::Display for ConnectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.source {
            ConnectCause::Transport(e) => {
                write!(f, "connecting to {}: {e}", self.url)?;
                // tonic's message is "transport error"; the cause (refused, TLS) is below.
                let mut cause = std::error::Error::source(e);
                while let Some(c) = cause {
                    write!(f, ": {c}")?;
                    cause = c.source();
                }
                Ok(())
            }
            ConnectCause::Config(m) => write!(f, "connecting to {}: {m}", self.url),
        }
    }
}

impl std::error::Error for ConnectError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.source {
            ConnectCause::Transport(e) => Some(e),
            ConnectCause::Config(_) => None,
        }
    }
}

/// A connection to a HexaSlide server. Cheap to clone; clones share the HTTP/2 connection,
/// and calls may run concurrently.
#[derive(Debug, Clone)]
pub struct Client {
    inner: HexaslideClient<Transport>,
}

impl Client {
    /// Connects to `url` (e.g. `http://127.0.0.1:50051`) with the default [`ClientConfig`].
    pub async fn connect(url: impl Into<String>) -> Result<Self, ConnectError> {
        Self::connect_with(url, &ClientConfig::default()).await
    }

    /// Connects to `url` with `config`.
    pub async fn connect_with(url: impl Into<String>, config: &ClientConfig) -> Result<Self, ConnectError> {
        let url = url.into();
        let fail = |m: String| ConnectError { url: url.clone(), source: ConnectCause::Config(m) };
        let mut endpoint = Endpoint::from_shared(url.clone())
            .map_err(|e| ConnectError { url: url.clone(), source: ConnectCause::Transport(e) })?
            .connect_timeout(config.connect_timeout)
            .tcp_nodelay(true);
        if let Some(t) = config.timeout {
            endpoint = endpoint.timeout(t);
        }
        if url.starts_with("https://") {
            let ca = config.ca_pem.as_ref().ok_or_else(|| {
                fail("an https:// URL needs ClientConfig::ca_pem (the CA of the server's certificate)".into())
            })?;
            let mut tls = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(ca));
            if let Some(d) = &config.domain {
                tls = tls.domain_name(d.clone());
            }
            if let Some((cert, key)) = &config.identity_pem {
                tls = tls.identity(Identity::from_pem(cert, key));
            }
            endpoint = endpoint
                .tls_config(tls)
                .map_err(|e| ConnectError { url: url.clone(), source: ConnectCause::Transport(e) })?;
        }
        // Checked before connecting, so that a bad token is a clear error, not a failed call.
        let auth = Auth::new(config.token.as_deref()).map_err(fail)?;
        let channel = endpoint
            .connect()
            .await
            .map_err(|e| ConnectError { url: url.clone(), source: ConnectCause::Transport(e) })?;
        Ok(Self::with_auth(channel, config, auth))
    }

    /// A client on an existing channel (its token, if any, from `config`; an unusable token
    /// is left out).
    pub fn from_channel(channel: Channel, config: &ClientConfig) -> Self {
        let auth = Auth::new(config.token.as_deref()).unwrap_or(Auth(None));
        Self::with_auth(channel, config, auth)
    }

    fn with_auth(channel: Channel, config: &ClientConfig, auth: Auth) -> Self {
        let inner = HexaslideClient::with_interceptor(channel, auth)
            .max_decoding_message_size(config.max_decoding_message_size)
            .max_encoding_message_size(config.max_encoding_message_size);
        Self { inner }
    }

    /// The generated stub, for what the wrapper does not cover (metadata, per-call deadlines);
    /// it sends the token too.
    pub fn raw(&self) -> HexaslideClient<Transport> {
        self.inner.clone()
    }

    /// Inverse kinematics and inverse dynamics of the request's samples (`POST /v1/evaluate`).
    pub async fn evaluate(&self, req: pb::EvaluateRequest) -> Result<pb::EvaluateResponse, Status> {
        Ok(self.inner.clone().evaluate(req).await?.into_inner())
    }

    /// Forward kinematics: slider positions to platform pose (`POST /v1/fk`).
    pub async fn fk(&self, req: pb::FkRequest) -> Result<pb::FkResponse, Status> {
        Ok(self.inner.clone().forward_kinematics(req).await?.into_inner())
    }

    /// The names of the robots the server knows, sorted.
    pub async fn robots(&self) -> Result<Vec<String>, Status> {
        Ok(self.inner.clone().list_robots(pb::ListRobotsRequest {}).await?.into_inner().names)
    }

    /// A robot's description (the robot file's fields).
    pub async fn get_robot(&self, name: impl Into<String>) -> Result<pb::Robot, Status> {
        Ok(self.inner.clone().get_robot(pb::GetRobotRequest { name: name.into() }).await?.into_inner())
    }

    /// Plans a trajectory through waypoints, answered in one message.
    pub async fn plan(&self, req: pb::PlanRequest) -> Result<pb::PlanResponse, Status> {
        Ok(self.inner.clone().plan(req).await?.into_inner())
    }

    /// Translates a G-code program into waypoints, warnings and a source map
    /// (`POST /v1/gcode/translate`). A program error is INVALID_ARGUMENT whose BadRequest field
    /// is `gcode:LINE:COL`.
    pub async fn translate_gcode(
        &self,
        req: pb::TranslateGcodeRequest,
    ) -> Result<pb::TranslateGcodeResponse, Status> {
        Ok(self.inner.clone().translate_gcode(req).await?.into_inner())
    }

    /// The datasheet at a reference pose with a payload (`POST /v1/capacity`).
    pub async fn capacity(&self, req: pb::CapacityRequest) -> Result<pb::CapacityResponse, Status> {
        Ok(self.inner.clone().capacity(req).await?.into_inner())
    }

    /// A workspace map over a grid of positions or tilts (`POST /v1/workspace`).
    pub async fn workspace(&self, req: pb::WorkspaceRequest) -> Result<pb::WorkspaceResponse, Status> {
        Ok(self.inner.clone().workspace(req).await?.into_inner())
    }

    /// The robot's geometry fitted to measurements of the real machine (`POST /v1/calibrate`).
    pub async fn calibrate(&self, req: pb::CalibrateRequest) -> Result<pb::CalibrateResponse, Status> {
        Ok(self.inner.clone().calibrate(req).await?.into_inner())
    }

    /// Poses to measure for a calibration (`POST /v1/calibration/poses`).
    pub async fn calibration_poses(
        &self,
        req: pb::CalibrationPosesRequest,
    ) -> Result<pb::CalibrationPosesResponse, Status> {
        Ok(self.inner.clone().calibration_poses(req).await?.into_inner())
    }

    /// Plans a trajectory, answered as a stream: a [`pb::PlanHeader`], then chunks of samples.
    /// [`collect_plan`] joins them.
    pub async fn plan_stream(&self, req: pb::PlanRequest) -> Result<tonic::Streaming<pb::PlanChunk>, Status> {
        Ok(self.inner.clone().plan_stream(req).await?.into_inner())
    }
}

impl Auth {
    /// The `authorization` metadata for `token` (Bearer), or an error naming the problem
    /// (never the token).
    pub fn new(token: Option<&str>) -> Result<Self, String> {
        match token {
            None => Ok(Self(None)),
            Some(t) => MetadataValue::try_from(format!("Bearer {}", t.trim()))
                .map(|v| Self(Some(v)))
                .map_err(|_| "ClientConfig::token: must be visible ASCII".to_string()),
        }
    }
}

/// Reads a PlanStream to its end: the header and all samples in one set of columns.
pub async fn collect_plan(
    mut stream: tonic::Streaming<pb::PlanChunk>,
) -> Result<(pb::PlanHeader, pb::SampleColumns), Status> {
    let mut header = None;
    let mut all = pb::SampleColumns::default();
    while let Some(chunk) = stream.message().await? {
        match chunk.chunk {
            Some(pb::plan_chunk::Chunk::Header(h)) => header = Some(h),
            Some(pb::plan_chunk::Chunk::Samples(s)) => {
                all.t.extend(s.t);
                all.pose.extend(s.pose);
                all.velocity.extend(s.velocity);
                all.acceleration.extend(s.acceleration);
                all.slider_position.extend(s.slider_position);
                all.slider_velocity.extend(s.slider_velocity);
                all.slider_acceleration.extend(s.slider_acceleration);
                all.force.extend(s.force);
                all.motor_torque.extend(s.motor_torque);
                all.motor_speed.extend(s.motor_speed);
                all.motor_position.extend(s.motor_position);
            }
            None => {}
        }
    }
    let header = header.ok_or_else(|| Status::internal("the plan stream ended without a header"))?;
    Ok((header, all))
}

/// A sample at rest at `pose` ([x, y, z, psi, theta, phi], m and rad) at time `t` (s).
pub fn sample(t: f64, pose: [f64; 6]) -> pb::SampleIn {
    pb::SampleIn { t, pose: pose.to_vec(), ..Default::default() }
}

/// A request's `robot` field naming a robot the server knows.
pub fn robot_named(name: impl Into<String>) -> Option<pb::RobotRef> {
    Some(pb::RobotRef { robot: Some(pb::robot_ref::Robot::Name(name.into())) })
}

/// The path of the offending field of an error (`samples[0].pose`), from its
/// google.rpc.BadRequest detail.
pub fn bad_field(status: &Status) -> Option<String> {
    use tonic_types::StatusExt;
    status.get_details_bad_request()?.field_violations.into_iter().next().map(|v| v.field)
}
