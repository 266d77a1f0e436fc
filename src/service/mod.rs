//! The network service (`hexaslide serve`): HTTP/JSON and gRPC on two listeners of one
//! process, sharing one [`AppState`].
//!
//! | module | what |
//! |---|---|
//! | [`config`] | TOML file, environment overrides, limits |
//! | [`state`] | shared state; CPU work on the blocking pool behind a semaphore, with deadlines |
//! | [`http`] | [`router`]: `/v1/evaluate`, `/v1/fk`, `/v1/plan`, `/v1/robots[/{name}]`, `/openapi.json`, `/healthz`, `/readyz`, `/metrics` |
//! | [`grpc`] | `hexaslide.v1.Hexaslide`, and the request-id / log / metrics layer |
//! | [`convert`] | protobuf <-> the JSON contract's types |
//! | [`error`] | the one error type, as problem+json and as gRPC status |
//! | [`openapi`] | the OpenAPI document |
//! | [`telemetry`] | logs, metrics, request ids |
//!
//! Both wires decode into the request types of [`crate::api`] and call the same library
//! functions, so they give the same numbers as `hexaslide evaluate`, `hexaslide fk` and
//! `hexaslide plan`.

pub mod config;
pub mod convert;
pub mod error;
pub mod grpc;
pub mod http;
pub mod openapi;
pub mod state;
pub mod telemetry;

use std::future::Future;
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::time::Duration;

use anyhow::Context;
use axum::serve::ListenerExt;
use hexaslide_proto::v1::hexaslide_server::HexaslideServer;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tonic_health::ServingStatus;
use tonic_health::server::HealthReporter;

pub use config::{Config, Limits, LogFormat, Shutdown};
pub use error::{Problem, ServiceError};
pub use grpc::GrpcService;
pub use http::router;
pub use state::AppState;

/// A server with both listeners bound (so the addresses are known, port 0 included) and not
/// yet serving.
#[derive(Debug)]
pub struct Server {
    config: Config,
    state: AppState,
    http: TcpListener,
    grpc: TcpListener,
}

impl Server {
    /// Validates `config`, loads the robots and binds both listeners.
    pub async fn bind(config: Config) -> anyhow::Result<Self> {
        config.validate()?;
        let robots = config.load_robots()?;
        let state = AppState::new(robots, config.limits.clone());
        let http = TcpListener::bind(config.http)
            .await
            .with_context(|| format!("binding the HTTP listener {}", config.http))?;
        let grpc = TcpListener::bind(config.grpc)
            .await
            .with_context(|| format!("binding the gRPC listener {}", config.grpc))?;
        Ok(Self { config, state, http, grpc })
    }

    /// The HTTP listener's address.
    pub fn http_addr(&self) -> SocketAddr {
        self.http.local_addr().expect("a bound listener has an address")
    }

    /// The gRPC listener's address.
    pub fn grpc_addr(&self) -> SocketAddr {
        self.grpc.local_addr().expect("a bound listener has an address")
    }

    /// The shared state.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Serves until `shutdown` resolves, then drains: readiness and gRPC health go to
    /// NOT_SERVING, `shutdown.drain_delay_ms` later both listeners stop accepting, and the
    /// in-flight requests finish (for at most `shutdown.timeout_ms`).
    pub async fn serve(self, shutdown: impl Future<Output = ()> + Send + 'static) -> anyhow::Result<()> {
        let Self { config, state, http, grpc } = self;
        let (reporter, health_service) = tonic_health::server::health_reporter();
        reporter.set_serving::<HexaslideServer<GrpcService>>().await;

        let (stop_tx, stop_rx) = watch::channel(false);
        let drain_delay = Duration::from_millis(config.shutdown.drain_delay_ms);
        let drain_state = state.clone();
        tokio::spawn(async move {
            shutdown.await;
            tracing::info!("shutting down: not ready, draining in-flight requests");
            drain_state.set_ready(false);
            set_not_serving(&reporter).await;
            tokio::time::sleep(drain_delay).await;
            let _ = stop_tx.send(true);
        });
        let stopped = |mut rx: watch::Receiver<bool>| async move {
            let _ = rx.wait_for(|stop| *stop).await;
        };

        let http_listener = http.tap_io(|tcp| {
            let _ = tcp.set_nodelay(true);
        });
        let http = axum::serve(http_listener, router(state.clone()))
            .with_graceful_shutdown(stopped(stop_rx.clone()));

        let api = HexaslideServer::new(GrpcService::new(state.clone()))
            .max_decoding_message_size(config.limits.body_bytes)
            .max_encoding_message_size(usize::MAX);
        let reflection = if config.reflection {
            Some(
                tonic_reflection::server::Builder::configure()
                    .register_encoded_file_descriptor_set(hexaslide_proto::v1::FILE_DESCRIPTOR_SET)
                    .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
                    .build_v1()
                    .context("building the reflection service")?,
            )
        } else {
            None
        };
        let incoming = tonic::transport::server::TcpIncoming::from(grpc).with_nodelay(Some(true));
        let grpc = tonic::transport::Server::builder()
            .layer(grpc::ObserveLayer)
            .add_service(health_service)
            .add_service(api)
            .add_optional_service(reflection)
            .serve_with_incoming_shutdown(incoming, stopped(stop_rx.clone()));

        let both = async {
            tokio::try_join!(async { http.await.context("HTTP server") }, async {
                grpc.await.context("gRPC server")
            })
        };
        let drain_timeout = Duration::from_millis(config.shutdown.timeout_ms);
        let mut timeout_rx = stop_rx;
        tokio::select! {
            r = both => r.map(|_| ()),
            () = async move {
                let _ = timeout_rx.wait_for(|stop| *stop).await;
                tokio::time::sleep(drain_timeout).await;
            } => {
                tracing::warn!(timeout_ms = config.shutdown.timeout_ms, "drain timed out; exiting with requests in flight");
                Ok(())
            }
        }
    }
}

async fn set_not_serving(reporter: &HealthReporter) {
    reporter.set_not_serving::<HexaslideServer<GrpcService>>().await;
    reporter.set_service_status("", ServingStatus::NotServing).await;
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = term => {},
    }
}

/// Binds, serves until SIGINT or SIGTERM, drains.
pub async fn run(config: Config) -> anyhow::Result<()> {
    let server = Server::bind(config).await?;
    let robots: Vec<&str> = server.state().robots().names().collect();
    tracing::info!(
        http = %server.http_addr(),
        grpc = %server.grpc_addr(),
        robots = ?robots,
        "hexaslide serving HTTP/JSON and gRPC"
    );
    server.serve(shutdown_signal()).await?;
    tracing::info!("stopped");
    Ok(())
}

/// `hexaslide serve`: defaults, then the file, then the environment, then the flags; logs;
/// a multi-threaded runtime; [`run`].
pub fn serve_command(
    config_file: Option<&Path>,
    http: Option<SocketAddr>,
    grpc: Option<SocketAddr>,
) -> anyhow::Result<()> {
    let mut config = match config_file {
        Some(path) => Config::from_file(path)?,
        None => Config::default(),
    };
    config.apply_env(|k| std::env::var(k).ok())?;
    if let Some(a) = http {
        config.http = a;
    }
    if let Some(a) = grpc {
        config.grpc = a;
    }
    telemetry::init_logging(config.log_format);
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the runtime")?
        .block_on(run(config))
}

/// What `hexaslide healthcheck` asks.
#[derive(Debug, Clone, Copy)]
pub enum HealthTarget {
    /// grpc.health.v1 Check of the whole server ("") at this address.
    Grpc(SocketAddr),
    /// `GET /readyz` at this address.
    Http(SocketAddr),
}

/// `hexaslide healthcheck`: Ok when the server answers SERVING (gRPC) or 200 (HTTP), within
/// 3 s. Needs no shell and no other program (for `FROM scratch` images).
pub fn healthcheck(target: HealthTarget) -> Result<(), String> {
    const TIMEOUT: Duration = Duration::from_secs(3);
    match target {
        HealthTarget::Http(addr) => {
            use std::io::{Read, Write};
            let mut s = TcpStream::connect_timeout(&addr, TIMEOUT).map_err(|e| format!("{addr}: {e}"))?;
            s.set_read_timeout(Some(TIMEOUT))
                .and_then(|()| s.set_write_timeout(Some(TIMEOUT)))
                .map_err(|e| e.to_string())?;
            write!(s, "GET /readyz HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n")
                .map_err(|e| e.to_string())?;
            let mut head = [0u8; 64];
            let n = s.read(&mut head).map_err(|e| format!("{addr}: {e}"))?;
            let line = String::from_utf8_lossy(&head[..n]);
            let status = line.split_whitespace().nth(1).unwrap_or("");
            if status == "200" { Ok(()) } else { Err(format!("GET /readyz answered {status:?}")) }
        }
        HealthTarget::Grpc(addr) => {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .map_err(|e| e.to_string())?;
            rt.block_on(async {
                let channel = tonic::transport::Endpoint::from_shared(format!("http://{addr}"))
                    .map_err(|e| e.to_string())?
                    .connect_timeout(TIMEOUT)
                    .timeout(TIMEOUT)
                    .connect()
                    .await
                    .map_err(|e| format!("{addr}: {e}"))?;
                let mut client = tonic_health::pb::health_client::HealthClient::new(channel);
                let r = client
                    .check(tonic_health::pb::HealthCheckRequest { service: String::new() })
                    .await
                    .map_err(|s| format!("{:?}: {}", s.code(), s.message()))?;
                let status = r.into_inner().status();
                if status == tonic_health::pb::health_check_response::ServingStatus::Serving {
                    Ok(())
                } else {
                    Err(format!("{status:?}"))
                }
            })
        }
    }
}
