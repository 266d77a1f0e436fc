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

pub mod auth;
pub mod config;
pub mod convert;
pub mod convert_calibration;
pub mod error;
pub mod grpc;
pub mod guard;
pub mod http;
pub mod listen;
pub mod memory;
pub mod openapi;
pub mod page;
pub mod planstream;
pub mod ratelimit;
pub mod routes;
pub mod state;
pub mod telemetry;
pub mod tls;

use std::convert::Infallible;
use std::future::Future;
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use hexaslide_proto::v1::hexaslide_server::HexaslideServer;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use tokio::net::TcpListener;
use tokio::sync::{mpsc, watch};
use tonic_health::ServingStatus;
use tonic_health::server::HealthReporter;
use tower::ServiceExt;

pub use config::{Auth, Config, Http2, Limits, LogFormat, Shutdown, Tls};
pub use error::{Problem, ServiceError};
pub use grpc::GrpcService;
pub use guard::Guard;
pub use http::router;
pub use state::AppState;

use auth::TokenStore;
use listen::{Conn, Guarded, ListenOptions, stopped_on};
use tls::{Reload, Reloader};

/// A server with both listeners bound (so the addresses are known, port 0 included) and not
/// yet serving.
#[derive(Debug)]
pub struct Server {
    config: Config,
    state: AppState,
    http: TcpListener,
    grpc: TcpListener,
    metrics: Option<TcpListener>,
    tls: Option<Arc<Reloader>>,
    tokens: Option<Arc<TokenStore>>,
}

impl Server {
    /// Validates `config`, loads the robots, the TLS files and the tokens, and binds both
    /// listeners.
    pub async fn bind(config: Config) -> anyhow::Result<Self> {
        config.validate()?;
        let robots = config.load_robots()?;
        let tls = if config.tls.enabled() { Some(Arc::new(Reloader::new(&config.tls)?)) } else { None };
        let tokens = match &config.auth.tokens_file {
            Some(path) => Some(Arc::new(TokenStore::load(path)?)),
            None => None,
        };
        let limiter = ratelimit::RateLimiter::new(config.limits.rate_per_s, config.limits.burst);
        let settings = guard::GuardSettings {
            body_limit: config.limits.body_bytes,
            body_timeout: Duration::from_millis(config.limits.body_read_timeout_ms),
            allowed_hosts: config.allowed_hosts.clone(),
        };
        let guard = Guard::new(tokens.clone(), limiter, settings);
        let state = AppState::with_guard(robots, config.limits.clone(), guard);
        let http = TcpListener::bind(config.http)
            .await
            .with_context(|| format!("binding the HTTP listener {}", config.http))?;
        let grpc = TcpListener::bind(config.grpc)
            .await
            .with_context(|| format!("binding the gRPC listener {}", config.grpc))?;
        let metrics = match config.metrics {
            Some(a) => Some(
                TcpListener::bind(a).await.with_context(|| format!("binding the metrics listener {a}"))?,
            ),
            None => None,
        };
        Ok(Self { config, state, http, grpc, metrics, tls, tokens })
    }

    /// The HTTP listener's address.
    pub fn http_addr(&self) -> SocketAddr {
        self.http.local_addr().expect("a bound listener has an address")
    }

    /// The gRPC listener's address.
    pub fn grpc_addr(&self) -> SocketAddr {
        self.grpc.local_addr().expect("a bound listener has an address")
    }

    /// The open metrics listener's address (config `metrics`), if there is one.
    pub fn metrics_addr(&self) -> Option<SocketAddr> {
        self.metrics.as_ref().map(|l| l.local_addr().expect("a bound listener has an address"))
    }

    /// The shared state.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Serves until `shutdown` resolves, then drains: readiness and gRPC health go to
    /// NOT_SERVING, `shutdown.drain_delay_ms` later both listeners stop accepting, and the
    /// in-flight requests finish (for at most `shutdown.timeout_ms`).
    pub async fn serve(self, shutdown: impl Future<Output = ()> + Send + 'static) -> anyhow::Result<()> {
        let Self { config, state, http, grpc, metrics, tls, tokens } = self;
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
        // Also without anything to reload, so that SIGHUP never ends the process.
        spawn_reloads(tls.clone(), tokens, config.reload_interval_ms, stop_rx.clone());
        spawn_robot_reloads(&config, &state, stop_rx.clone());

        let limits = &config.limits;
        let options = |name| ListenOptions {
            name,
            max_connections: limits.max_connections,
            max_per_address: limits.max_connections_per_address.min(limits.max_connections),
            handshake_timeout: Duration::from_millis(limits.header_read_timeout_ms),
            idle_timeout: Duration::from_millis(limits.idle_timeout_ms),
            write_timeout: Duration::from_millis(limits.write_timeout_ms),
        };
        let http_conns =
            listen::accept(http, tls.clone().map(|t| (t, false)), options("http"), stop_rx.clone());
        let grpc_conns = listen::accept(grpc, tls.map(|t| (t, true)), options("grpc"), stop_rx.clone());
        let http = serve_http(http_conns, router(state.clone()), &config, stop_rx.clone());
        // The open metrics listener: cleartext, no token, no per-token counts.
        let metrics_conns = metrics.map(|l| listen::accept(l, None, options("metrics"), stop_rx.clone()));
        let metrics_stop = stop_rx.clone();
        let metrics_router = http::metrics_router(state.clone());
        let metrics = async {
            match metrics_conns {
                Some(conns) => serve_http(conns, metrics_router, &config, metrics_stop).await,
                None => Ok(()),
            }
        };

        let api = HexaslideServer::new(GrpcService::new(state.clone()))
            .max_decoding_message_size(config.limits.body_bytes)
            .max_encoding_message_size(usize::MAX);
        let (reflection_v1, reflection_v1alpha) = if config.reflection {
            let builder = || {
                tonic_reflection::server::Builder::configure()
                    .register_encoded_file_descriptor_set(hexaslide_proto::v1::FILE_DESCRIPTOR_SET)
                    .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
            };
            (
                Some(builder().build_v1().context("building the reflection service (v1)")?),
                Some(builder().build_v1alpha().context("building the reflection service (v1alpha)")?),
            )
        } else {
            (None, None)
        };
        let h2 = &config.http2;
        let incoming =
            tokio_stream::StreamExt::map(tokio_stream::wrappers::ReceiverStream::new(grpc_conns), |c| {
                Ok::<Conn, std::io::Error>(c)
            });
        let grpc = tonic::transport::Server::builder()
            .max_concurrent_streams(h2.max_concurrent_streams)
            .http2_max_header_list_size(h2.max_header_list_size)
            .http2_keepalive_interval(h2.keepalive_interval())
            .http2_keepalive_timeout(Some(Duration::from_millis(h2.keepalive_timeout_ms)))
            .http2_max_pending_accept_reset_streams(Some(MAX_PENDING_RESETS))
            .layer(grpc::ObserveLayer)
            .layer(guard::GuardLayer(state.guard().clone()))
            .add_service(health_service)
            .add_service(api)
            .add_optional_service(reflection_v1)
            .add_optional_service(reflection_v1alpha)
            .serve_with_incoming_shutdown(incoming, stopped(stop_rx.clone()));

        let both = async {
            tokio::try_join!(
                async { http.await.context("HTTP server") },
                async { grpc.await.context("gRPC server") },
                async { metrics.await.context("metrics server") }
            )
        };
        let drain_timeout = Duration::from_millis(config.shutdown.timeout_ms);
        let mut timeout_rx = stop_rx;
        let served = tokio::select! {
            r = both => r.map(|_| ()),
            () = async move {
                let _ = timeout_rx.wait_for(|stop| *stop).await;
                tokio::time::sleep(drain_timeout).await;
            } => {
                tracing::warn!(timeout_ms = config.shutdown.timeout_ms, "drain timed out; cancelling the requests in flight");
                Ok(())
            }
        };
        // Whatever still computes (its answer can no longer be sent) stops at its next
        // cancellation point.
        state.cancel_all();
        served
    }
}

/// HTTP/2 streams a client may reset before the server has answered them, per connection
/// (hyper's default, set explicitly: the "rapid reset" bound).
const MAX_PENDING_RESETS: usize = 20;

/// The HTTP listener: each connection served by hyper (HTTP/1.1 and HTTP/2, header-read
/// timeout, HTTP/2 limits) until `stop`, then drained gracefully.
async fn serve_http(
    mut conns: mpsc::Receiver<Conn>,
    router: axum::Router,
    config: &Config,
    mut stop: watch::Receiver<bool>,
) -> anyhow::Result<()> {
    let mut builder = hyper_util::server::conn::auto::Builder::new(TokioExecutor::new());
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(Duration::from_millis(config.limits.header_read_timeout_ms))
        // The request line and headers at most `http2.max_header_list_size` bytes, as on
        // HTTP/2: beyond it hyper answers 431 and closes (its read buffer's cap; 8 KiB at least).
        .max_buf_size((config.http2.max_header_list_size as usize).max(8192))
        .keep_alive(true);
    let h2 = &config.http2;
    builder
        .http2()
        .timer(TokioTimer::new())
        .max_concurrent_streams(h2.max_concurrent_streams)
        .max_header_list_size(h2.max_header_list_size)
        .keep_alive_interval(h2.keepalive_interval())
        .keep_alive_timeout(Duration::from_millis(h2.keepalive_timeout_ms))
        .max_pending_accept_reset_streams(MAX_PENDING_RESETS);
    let header_timeout_ms = config.limits.header_read_timeout_ms;
    let (done_tx, mut done_rx) = mpsc::channel::<()>(1);
    loop {
        let conn = tokio::select! {
            c = conns.recv() => match c { Some(c) => c, None => break },
            () = stopped_on(&mut stop) => break,
        };
        let peer = conn.peer().clone();
        let router = router.clone();
        let svc = hyper::service::service_fn(move |mut req: hyper::Request<hyper::body::Incoming>| {
            let in_flight = peer.begin();
            req.extensions_mut().insert(peer.clone());
            let router = router.clone();
            async move {
                let res = router.oneshot(req.map(axum::body::Body::new)).await?;
                Ok::<_, Infallible>(res.map(|b| Guarded::new(b, Some(in_flight))))
            }
        });
        let builder = builder.clone();
        let mut stop = stop.clone();
        let done = done_tx.clone();
        tokio::spawn(async move {
            let _done = done;
            let conn = builder.serve_connection_with_upgrades(TokioIo::new(conn), svc);
            tokio::pin!(conn);
            let r = tokio::select! {
                r = conn.as_mut() => r,
                () = stopped_on(&mut stop) => {
                    conn.as_mut().graceful_shutdown();
                    conn.await
                }
            };
            if let Err(e) = r {
                let timeout = e.downcast_ref::<hyper::Error>().is_some_and(hyper::Error::is_timeout);
                if timeout {
                    tracing::info!(
                        listener = "http",
                        timeout_ms = header_timeout_ms,
                        "closed a connection that did not send its request headers in time (limits.header_read_timeout_ms)"
                    );
                } else {
                    tracing::debug!(listener = "http", error = %e, "connection ended with an error");
                }
            }
        });
    }
    drop(done_tx);
    let _ = done_rx.recv().await;
    Ok(())
}

/// Reloads the TLS files and the token file when they change (checked every `interval_ms`,
/// 0 = never) and on SIGHUP (always, changed or not).
fn spawn_reloads(
    tls: Option<Arc<Reloader>>,
    tokens: Option<Arc<TokenStore>>,
    interval_ms: u64,
    mut stop: watch::Receiver<bool>,
) {
    tokio::spawn(async move {
        #[cfg(unix)]
        let mut hup = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::hangup()).ok();
        let interval = Duration::from_millis(interval_ms.max(1));
        loop {
            #[cfg(unix)]
            let sighup = async {
                match hup.as_mut() {
                    Some(h) => {
                        h.recv().await;
                    }
                    None => std::future::pending::<()>().await,
                }
            };
            #[cfg(not(unix))]
            let sighup = std::future::pending::<()>();
            let nothing = tls.is_none() && tokens.is_none();
            let tick = async {
                if interval_ms == 0 || nothing {
                    std::future::pending::<()>().await
                } else {
                    tokio::time::sleep(interval).await
                }
            };
            let force = tokio::select! {
                () = stopped_on(&mut stop) => break,
                () = sighup => {
                    if nothing {
                        tracing::info!("SIGHUP: nothing to reload (no [tls], no [auth] tokens_file)");
                    } else {
                        tracing::info!("SIGHUP: reloading the TLS files and the token file");
                    }
                    true
                }
                () = tick => false,
            };
            if let Some(t) = &tls {
                let t = t.clone();
                match tokio::task::spawn_blocking(move || t.reload(force)).await {
                    Ok(Reload::Unchanged) | Err(_) => {}
                    Ok(Reload::Reloaded) => {
                        metrics::counter!("hexaslide_reloads_total", "what" => "tls", "result" => "ok")
                            .increment(1);
                        tracing::info!("TLS files reloaded: new connections use the new certificate");
                    }
                    Ok(Reload::Failed(e)) => {
                        metrics::counter!("hexaslide_reloads_total", "what" => "tls", "result" => "error")
                            .increment(1);
                        tracing::warn!(error = %e, "the TLS files changed but do not load; keeping the previous ones");
                    }
                }
            }
            if let Some(t) = &tokens {
                let t = t.clone();
                match tokio::task::spawn_blocking(move || (t.reload(force), t.tokens().len())).await {
                    Ok((Ok(false), _)) | Err(_) => {}
                    Ok((Ok(true), n)) => {
                        metrics::counter!("hexaslide_reloads_total", "what" => "tokens", "result" => "ok")
                            .increment(1);
                        tracing::info!(tokens = n, "token file reloaded");
                    }
                    Ok((Err(e), _)) => {
                        metrics::counter!("hexaslide_reloads_total", "what" => "tokens", "result" => "error")
                            .increment(1);
                        tracing::warn!(error = %e, "the token file changed but does not load; keeping the previous tokens");
                    }
                }
            }
        }
    });
}

/// Reloads `robot_dir` on SIGHUP: the new set replaces the old one whole (requests already
/// running keep theirs); a directory that does not load (a bad file, a name clash) keeps the
/// previous set, logged and counted (`hexaslide_reloads_total{what="robots"}`). The handler
/// is installed before this returns, so a SIGHUP right after start never ends the process.
fn spawn_robot_reloads(config: &Config, state: &AppState, mut stop: watch::Receiver<bool>) {
    let Some(dir) = config.robot_dir.clone() else { return };
    #[cfg(unix)]
    {
        let mut hup = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::hangup()) {
            Ok(h) => h,
            Err(e) => {
                tracing::warn!(error = %e, "no SIGHUP handler: robot_dir is not reloaded");
                return;
            }
        };
        let (config, state) = (config.clone(), state.clone());
        tokio::spawn(async move {
            loop {
                tokio::select! {
                    () = stopped_on(&mut stop) => break,
                    got = hup.recv() => if got.is_none() { break },
                }
                tracing::info!(robot_dir = %dir.display(), "SIGHUP: reloading the robot files");
                let c = config.clone();
                match tokio::task::spawn_blocking(move || c.load_robots()).await {
                    Ok(Ok(robots)) => {
                        let names: Vec<String> = robots.names().map(str::to_string).collect();
                        state.set_robots(robots);
                        metrics::counter!("hexaslide_reloads_total", "what" => "robots", "result" => "ok")
                            .increment(1);
                        tracing::info!(robots = ?names, "robot files reloaded");
                    }
                    Ok(Err(e)) => {
                        metrics::counter!("hexaslide_reloads_total", "what" => "robots", "result" => "error")
                            .increment(1);
                        tracing::warn!(error = %format!("{e:#}"), "the robot files do not load; keeping the previous robots");
                    }
                    Err(e) => tracing::warn!(error = %e, "reloading the robot files failed"),
                }
            }
        });
    }
    #[cfg(not(unix))]
    let _ = (dir, state, &mut stop);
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
    let exposure = config.exposure();
    let server = Server::bind(config).await?;
    for what in &exposure {
        tracing::warn!("insecure (insecure = true or --insecure): {what}");
    }
    let known = server.state().robots();
    let robots: Vec<&str> = known.names().collect();
    tracing::info!(
        http = %server.http_addr(),
        grpc = %server.grpc_addr(),
        metrics = ?server.metrics_addr(),
        tls = server.tls.is_some(),
        mutual_tls = server.config.tls.client_ca.is_some(),
        tokens = server.tokens.as_ref().map(|t| t.tokens().len()),
        rate_per_s = server.config.limits.rate_per_s,
        robots = ?robots,
        "hexaslide serving HTTP/JSON and gRPC"
    );
    server.serve(shutdown_signal()).await?;
    tracing::info!("stopped");
    Ok(())
}

/// `hexaslide serve`: defaults, then the file, then the environment, then the flags
/// (`--http`, `--grpc`, `--insecure`, `--robot-dir`); logs;
/// a multi-threaded runtime; [`run`].
pub fn serve_command(
    config_file: Option<&Path>,
    http: Option<SocketAddr>,
    grpc: Option<SocketAddr>,
    insecure: bool,
    robot_dir: Option<PathBuf>,
) -> anyhow::Result<()> {
    let mut config = match config_file {
        Some(path) => Config::from_file(path)?,
        None => Config::default(),
    };
    config.apply_env(|k| std::env::var(k).ok())?;
    if let Some(dir) = robot_dir {
        config.robot_dir = Some(dir);
    }
    if let Some(a) = http {
        config.http = a;
    }
    if let Some(a) = grpc {
        config.grpc = a;
    }
    config.insecure |= insecure;
    telemetry::init_logging(config.log_format);
    let rt =
        tokio::runtime::Builder::new_multi_thread().enable_all().build().context("starting the runtime")?;
    let served = rt.block_on(run(config));
    // Dropping the runtime would wait for every blocking task: the cancelled computations stop
    // within milliseconds, and the process does not wait longer than this for any that does not.
    rt.shutdown_timeout(SHUTDOWN_GRACE);
    served
}

/// How long the process waits, after the drain, for computations to notice their cancellation.
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(1);

/// TLS settings of a client (`hexaslide healthcheck`).
#[derive(Debug, Clone, Default)]
pub struct ClientTls {
    /// CA certificates (PEM) that sign the server's certificate.
    pub ca: Option<PathBuf>,
    /// The client's certificate chain (PEM), for mutual TLS.
    pub cert: Option<PathBuf>,
    /// The client's key (PEM).
    pub key: Option<PathBuf>,
    /// The name the server's certificate must carry; default the target's host.
    pub server_name: Option<String>,
}

/// What `hexaslide healthcheck` asks.
#[derive(Debug, Clone)]
pub enum HealthTarget {
    /// grpc.health.v1 Check of the whole server ("") at this `host:port`.
    Grpc(String),
    /// `GET /readyz` at this `host:port`.
    Http(String),
}

/// Splits `ADDR`, `http://ADDR` or `https://ADDR` into the address and whether it asks for
/// TLS.
pub fn parse_target(s: &str) -> Result<(String, bool), String> {
    let (rest, tls) = if let Some(r) = s.strip_prefix("https://") {
        (r, true)
    } else if let Some(r) = s.strip_prefix("http://") {
        (r, false)
    } else {
        (s, false)
    };
    let rest = rest.trim_end_matches('/');
    if rest.is_empty() || rest.contains('/') || !rest.contains(':') {
        return Err(format!("{s:?}: expected HOST:PORT, http://HOST:PORT or https://HOST:PORT"));
    }
    Ok((rest.to_string(), tls))
}

fn host_of(addr: &str) -> &str {
    let host = addr.rsplit_once(':').map_or(addr, |(h, _)| h);
    host.trim_start_matches('[').trim_end_matches(']')
}

fn read_file(what: &str, p: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(p).map_err(|e| format!("{what} {}: {e}", p.display()))
}

/// A rustls client configuration for `tls` (ring provider).
fn rustls_client(tls: &ClientTls) -> Result<rustls::ClientConfig, String> {
    use rustls::pki_types::pem::PemObject;
    use rustls::pki_types::{CertificateDer, PrivateKeyDer};
    let ca =
        tls.ca.as_ref().ok_or("--ca FILE is needed for TLS (the CA that signed the server's certificate)")?;
    let mut roots = rustls::RootCertStore::empty();
    for c in CertificateDer::pem_slice_iter(&read_file("--ca", ca)?) {
        let c = c.map_err(|e| format!("--ca {}: {e}", ca.display()))?;
        roots.add(c).map_err(|e| format!("--ca {}: {e}", ca.display()))?;
    }
    let builder = rustls::ClientConfig::builder_with_provider(tls::provider())
        .with_safe_default_protocol_versions()
        .map_err(|e| e.to_string())?
        .with_root_certificates(roots);
    match (&tls.cert, &tls.key) {
        (Some(c), Some(k)) => {
            let certs = CertificateDer::pem_slice_iter(&read_file("--cert", c)?)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| format!("--cert {}: {e}", c.display()))?;
            let key = PrivateKeyDer::from_pem_slice(&read_file("--key", k)?)
                .map_err(|e| format!("--key {}: {e}", k.display()))?;
            builder.with_client_auth_cert(certs, key).map_err(|e| format!("--cert/--key: {e}"))
        }
        (None, None) => Ok(builder.with_no_client_auth()),
        _ => Err("--cert and --key go together".into()),
    }
}

/// `hexaslide healthcheck`: Ok when the server answers SERVING (gRPC) or 200 (HTTP), within
/// 3 s, over TLS when `tls` is given. Needs no shell and no other program (for `FROM scratch`
/// images), and no token (health is open).
pub fn healthcheck(target: HealthTarget, tls: Option<ClientTls>) -> Result<(), String> {
    const TIMEOUT: Duration = Duration::from_secs(3);
    match target {
        HealthTarget::Http(addr) => {
            use std::io::{Read, Write};
            use std::net::ToSocketAddrs;
            let sock = addr
                .to_socket_addrs()
                .map_err(|e| format!("{addr}: {e}"))?
                .next()
                .ok_or_else(|| format!("{addr}: no address"))?;
            let s = TcpStream::connect_timeout(&sock, TIMEOUT).map_err(|e| format!("{addr}: {e}"))?;
            s.set_read_timeout(Some(TIMEOUT))
                .and_then(|()| s.set_write_timeout(Some(TIMEOUT)))
                .map_err(|e| e.to_string())?;
            let request = format!("GET /readyz HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
            let mut head = [0u8; 64];
            let n = match tls {
                None => {
                    let mut s = s;
                    s.write_all(request.as_bytes()).map_err(|e| e.to_string())?;
                    s.read(&mut head).map_err(|e| format!("{addr}: {e}"))?
                }
                Some(t) => {
                    let name = t.server_name.clone().unwrap_or_else(|| host_of(&addr).to_string());
                    let name = rustls::pki_types::ServerName::try_from(name.clone())
                        .map_err(|e| format!("server name {name:?}: {e}"))?;
                    let conn = rustls::ClientConnection::new(Arc::new(rustls_client(&t)?), name)
                        .map_err(|e| e.to_string())?;
                    let mut s = rustls::StreamOwned::new(conn, s);
                    s.write_all(request.as_bytes()).map_err(|e| format!("{addr}: {e}"))?;
                    s.read(&mut head).map_err(|e| format!("{addr}: {e}"))?
                }
            };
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
                let scheme = if tls.is_some() { "https" } else { "http" };
                let mut endpoint = tonic::transport::Endpoint::from_shared(format!("{scheme}://{addr}"))
                    .map_err(|e| e.to_string())?
                    .connect_timeout(TIMEOUT)
                    .timeout(TIMEOUT);
                if let Some(t) = &tls {
                    use tonic::transport::{Certificate, ClientTlsConfig, Identity};
                    let ca = t.ca.as_ref().ok_or("--ca FILE is needed for TLS")?;
                    let mut c = ClientTlsConfig::new()
                        .ca_certificate(Certificate::from_pem(read_file("--ca", ca)?))
                        .domain_name(t.server_name.clone().unwrap_or_else(|| host_of(&addr).to_string()));
                    match (&t.cert, &t.key) {
                        (Some(cert), Some(key)) => {
                            c = c.identity(Identity::from_pem(
                                read_file("--cert", cert)?,
                                read_file("--key", key)?,
                            ));
                        }
                        (None, None) => {}
                        _ => return Err("--cert and --key go together".to_string()),
                    }
                    endpoint = endpoint.tls_config(c).map_err(|e| e.to_string())?;
                }
                let channel = endpoint.connect().await.map_err(|e| format!("{addr}: {e}"))?;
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
