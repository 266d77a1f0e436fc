//! Service configuration: built-in defaults, then a TOML file (`--config FILE`), then
//! `HEXASLIDE_*` environment variables, then the command line's `--http` / `--grpc`.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use crate::api::{self, ApiError, RobotFile, Robots};

/// Everything `hexaslide serve` can be told. Every field has a default, so an empty file (or
/// none) is a valid configuration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Address of the HTTP/JSON listener (health, metrics, OpenAPI too). Default 127.0.0.1:8080.
    pub http: SocketAddr,
    /// Address of the gRPC listener. Default 127.0.0.1:50051.
    pub grpc: SocketAddr,
    /// Address of a separate listener that serves only `GET /metrics`, without a token (for a
    /// Prometheus scraper on a private network). Default none: `/metrics` is served on the
    /// HTTP listener only, and needs a token with the scope `metrics` when tokens are on.
    /// Per-token counts are left out of this listener's answer.
    pub metrics: Option<SocketAddr>,
    /// Host names (without a port) served in tokenless mode besides `localhost`,
    /// `127.0.0.1` and `[::1]` (e.g. a name under which an insecure test server is reached).
    /// Ignored when tokens are on. Default none.
    pub allowed_hosts: Vec<String>,
    /// Directory of robot files (`*.toml`, `*.json`) made known by name besides the built-in
    /// "paper". A relative path in a file is relative to that file's directory.
    pub robot_dir: Option<PathBuf>,
    /// Serve gRPC server reflection (grpc.reflection.v1). Default true.
    pub reflection: bool,
    /// Log lines as "text" (default) or "json". The filter is `RUST_LOG` (default "info").
    pub log_format: LogFormat,
    /// How often the TLS files and the token file are checked for a change, ms; 0 = only on
    /// SIGHUP. Default 5,000.
    pub reload_interval_ms: u64,
    /// Serve a non-loopback address without TLS or without tokens (logged as a warning).
    /// Default false: such a configuration is refused. `--insecure` sets it too.
    pub insecure: bool,
    /// TLS on both listeners (`[tls]`).
    pub tls: Tls,
    /// Access tokens (`[auth]`).
    pub auth: Auth,
    /// Request limits.
    pub limits: Limits,
    /// HTTP/2 settings of both listeners (`[http2]`).
    pub http2: Http2,
    /// Graceful shutdown.
    pub shutdown: Shutdown,
}

/// `[tls]`: PEM files for both listeners. Without `cert` and `key` the listeners speak
/// cleartext. The files are read again when they change (checked every
/// `reload_interval_ms`) or on SIGHUP; a set that does not load keeps the previous one.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tls {
    /// The server's certificate chain (PEM, leaf first).
    pub cert: Option<PathBuf>,
    /// The server's private key (PEM: PKCS#8, PKCS#1 or SEC1).
    pub key: Option<PathBuf>,
    /// CA certificates (PEM) of the clients: with it, mutual TLS; a client without a
    /// certificate signed by one of them is refused at the handshake.
    pub client_ca: Option<PathBuf>,
}

impl Tls {
    /// Whether TLS is configured.
    pub fn enabled(&self) -> bool {
        self.cert.is_some() || self.key.is_some()
    }
}

/// `[auth]`: access tokens.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Auth {
    /// TOML file of `[[tokens]]` entries (`name`, `sha256` of the secret, `scopes`); without
    /// it every request is served without a token. Reloaded like the TLS files.
    pub tokens_file: Option<PathBuf>,
    /// Kept so that older files load: `/metrics` needs a token with the scope `metrics`
    /// whenever tokens are on. `false` is refused (use `metrics`, a separate listener, to
    /// serve it without a token).
    pub protect_metrics: Option<bool>,
}

/// `[http2]`: HTTP/2 limits, the same on both listeners.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Http2 {
    /// Streams (calls) at once on one connection. Default 200.
    pub max_concurrent_streams: u32,
    /// Largest header list of a request, bytes. Default 16,384.
    pub max_header_list_size: u32,
    /// Interval of keep-alive pings on an HTTP/2 connection, ms; 0 = none. Default 30,000.
    pub keepalive_interval_ms: u64,
    /// A ping unanswered for this long closes the connection, ms. Default 10,000.
    pub keepalive_timeout_ms: u64,
}

impl Default for Http2 {
    fn default() -> Self {
        Self {
            max_concurrent_streams: 200,
            max_header_list_size: 16 << 10,
            keepalive_interval_ms: 30_000,
            keepalive_timeout_ms: 10_000,
        }
    }
}

impl Http2 {
    /// The keep-alive interval, `None` when 0.
    pub fn keepalive_interval(&self) -> Option<Duration> {
        (self.keepalive_interval_ms > 0).then(|| Duration::from_millis(self.keepalive_interval_ms))
    }
}

impl Default for Config {
    fn default() -> Self {
        Self {
            http: SocketAddr::from(([127, 0, 0, 1], 8080)),
            grpc: SocketAddr::from(([127, 0, 0, 1], 50051)),
            metrics: None,
            allowed_hosts: Vec::new(),
            robot_dir: None,
            reflection: true,
            log_format: LogFormat::Text,
            reload_interval_ms: 5_000,
            insecure: false,
            tls: Tls::default(),
            auth: Auth::default(),
            limits: Limits::default(),
            http2: Http2::default(),
            shutdown: Shutdown::default(),
        }
    }
}

/// Log line format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// Request limits. A request over a limit is refused before any computation.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Largest request body (HTTP) or message (gRPC), bytes. Default 16 MiB: about 100,000
    /// evaluate samples with velocities and accelerations.
    pub body_bytes: usize,
    /// Most samples in one request (evaluate samples, or the samples a plan would produce).
    /// Default 100,000 (100 s at 1 kHz). An evaluate answer is about 5.7 kB of JSON (2.2 kB of
    /// protobuf) per sample, a plan answer about 1 kB; lower it to bound memory.
    pub max_samples: usize,
    /// Most moves in one plan (waypoints after the first, or a G-code program's translated
    /// moves), refused with 413 before any timing. Default 20,000: a plan costs about 1.3 ms
    /// per move on one core, so the default bounds one request to about 26 s of work.
    pub max_moves: usize,
    /// Most samples of one streamed plan (`POST /v1/plan` with `Accept: text/csv` or
    /// `application/x-ndjson`, gRPC `PlanStream`), which `max_samples` does not cap: the
    /// samples are computed a chunk at a time as the client reads. Default 10,000,000 (2.8 h at
    /// 1 kHz).
    pub max_stream_samples: usize,
    /// Per-request time budget (queueing included), ms. Default 30,000. A gRPC client's shorter
    /// deadline wins.
    pub timeout_ms: u64,
    /// Computations running at once (blocking threads), 0 = one per core (the default).
    pub workers: usize,
    /// Requests admitted at once (running or waiting for a worker); beyond it a request is
    /// refused at once as overloaded (503 / RESOURCE_EXHAUSTED). Default 1024.
    pub max_pending: usize,
    /// Requests per second per token (per client address without tokens); 0 = no limit (the
    /// default). Health, readiness and open metrics are not counted.
    pub rate_per_s: f64,
    /// Requests a token may make at once above `rate_per_s` (the bucket's size). Default 20.
    pub burst: u32,
    /// Open connections per listener; a connection beyond it is closed at once (logged).
    /// Default 1024.
    pub max_connections: usize,
    /// Open connections per listener from one client address (IP); a connection beyond it
    /// is closed at once (logged), so one address's idle connections cannot take every
    /// slot. A value above `max_connections` acts as `max_connections`. Default 64.
    pub max_connections_per_address: usize,
    /// Time for a request's whole body to arrive after its headers, ms (HTTP and gRPC, with
    /// a token or without); a slower body is cut: 408 (HTTP) or CANCELLED (gRPC). Default
    /// 30,000.
    pub body_read_timeout_ms: u64,
    /// Time for a client to send a request's headers (HTTP/1) and to finish the TLS
    /// handshake, ms. Default 10,000.
    pub header_read_timeout_ms: u64,
    /// A connection with no request in flight for this long is closed, ms. Default 60,000.
    /// (An HTTP/1.1 connection waiting for its next request gets `header_read_timeout_ms`.)
    pub idle_timeout_ms: u64,
    /// A connection whose client takes none of what the server writes for this long is
    /// closed, and the work of its answers cancelled, ms. Default 30,000.
    pub write_timeout_ms: u64,
    /// Bytes of encoded answers that may wait to be sent, all requests together (a whole
    /// answer from its encoding until its body is dropped, a streamed answer's chunks from
    /// their encoding until they are written). An answer that would pass it waits for room,
    /// within its deadline; a whole answer larger than it is refused with 413. Default 512 MiB.
    pub answer_memory_bytes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            body_bytes: 16 << 20,
            max_samples: 100_000,
            max_moves: 20_000,
            max_stream_samples: 10_000_000,
            timeout_ms: 30_000,
            workers: 0,
            max_pending: 1024,
            rate_per_s: 0.0,
            burst: 20,
            max_connections: 1024,
            max_connections_per_address: 64,
            body_read_timeout_ms: 30_000,
            header_read_timeout_ms: 10_000,
            idle_timeout_ms: 60_000,
            write_timeout_ms: 30_000,
            answer_memory_bytes: 512 << 20,
        }
    }
}

impl Limits {
    /// `workers`, with 0 resolved to the number of cores.
    pub fn worker_count(&self) -> usize {
        if self.workers > 0 {
            self.workers
        } else {
            std::thread::available_parallelism().map_or(2, usize::from)
        }
    }
}

/// What happens on SIGTERM / SIGINT: readiness and gRPC health go to NOT_SERVING, then after
/// `drain_delay_ms` (time for a load balancer to notice) both listeners stop accepting and
/// in-flight requests finish, for at most `timeout_ms`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Shutdown {
    /// ms between "not ready" and closing the listeners. Default 0.
    pub drain_delay_ms: u64,
    /// Upper bound on draining in-flight requests, ms. Default 10,000.
    pub timeout_ms: u64,
}

impl Default for Shutdown {
    fn default() -> Self {
        Self { drain_delay_ms: 0, timeout_ms: 10_000 }
    }
}

/// The environment variables that override the file, and what they set.
pub const ENV_VARS: &[(&str, &str)] = &[
    ("HEXASLIDE_HTTP", "http"),
    ("HEXASLIDE_GRPC", "grpc"),
    ("HEXASLIDE_ROBOT_DIR", "robot_dir"),
    ("HEXASLIDE_REFLECTION", "reflection"),
    ("HEXASLIDE_LOG_FORMAT", "log_format"),
    ("HEXASLIDE_BODY_BYTES", "limits.body_bytes"),
    ("HEXASLIDE_MAX_SAMPLES", "limits.max_samples"),
    ("HEXASLIDE_MAX_MOVES", "limits.max_moves"),
    ("HEXASLIDE_MAX_STREAM_SAMPLES", "limits.max_stream_samples"),
    ("HEXASLIDE_TIMEOUT_MS", "limits.timeout_ms"),
    ("HEXASLIDE_WORKERS", "limits.workers"),
    ("HEXASLIDE_MAX_PENDING", "limits.max_pending"),
    ("HEXASLIDE_RATE_PER_S", "limits.rate_per_s"),
    ("HEXASLIDE_BURST", "limits.burst"),
    ("HEXASLIDE_MAX_CONNECTIONS", "limits.max_connections"),
    ("HEXASLIDE_MAX_CONNECTIONS_PER_ADDRESS", "limits.max_connections_per_address"),
    ("HEXASLIDE_BODY_READ_TIMEOUT_MS", "limits.body_read_timeout_ms"),
    ("HEXASLIDE_WRITE_TIMEOUT_MS", "limits.write_timeout_ms"),
    ("HEXASLIDE_ANSWER_MEMORY_BYTES", "limits.answer_memory_bytes"),
    ("HEXASLIDE_METRICS", "metrics"),
    ("HEXASLIDE_INSECURE", "insecure"),
    ("HEXASLIDE_TLS_CERT", "tls.cert"),
    ("HEXASLIDE_TLS_KEY", "tls.key"),
    ("HEXASLIDE_TLS_CLIENT_CA", "tls.client_ca"),
    ("HEXASLIDE_TOKENS_FILE", "auth.tokens_file"),
    ("HEXASLIDE_DRAIN_DELAY_MS", "shutdown.drain_delay_ms"),
    ("HEXASLIDE_SHUTDOWN_TIMEOUT_MS", "shutdown.timeout_ms"),
];

impl Config {
    /// Parses a TOML configuration; errors name the field (`limits.max_samples: ...`).
    pub fn from_toml_str(text: &str) -> Result<Self, ApiError> {
        api::from_toml(text)
    }

    /// Reads a configuration file; a relative `robot_dir` is made relative to the file.
    pub fn from_file(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
        let mut config =
            Self::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let base = path.parent().unwrap_or(Path::new(""));
        for p in [
            &mut config.robot_dir,
            &mut config.tls.cert,
            &mut config.tls.key,
            &mut config.tls.client_ca,
            &mut config.auth.tokens_file,
        ] {
            if let Some(rel) = p.as_ref().filter(|p| p.is_relative()) {
                *p = Some(base.join(rel));
            }
        }
        Ok(config)
    }

    /// Applies the [`ENV_VARS`] found by `get` (pass `|k| std::env::var(k).ok()` for the process
    /// environment). An unparsable value is an error naming the variable.
    pub fn apply_env(&mut self, get: impl Fn(&str) -> Option<String>) -> anyhow::Result<()> {
        fn parse<T: std::str::FromStr>(var: &str, v: &str) -> anyhow::Result<T>
        where
            T::Err: std::fmt::Display,
        {
            v.trim().parse().map_err(|e| anyhow::anyhow!("{var}={v:?}: {e}"))
        }
        for &(var, _) in ENV_VARS {
            let Some(v) = get(var) else { continue };
            match var {
                "HEXASLIDE_HTTP" => self.http = parse(var, &v)?,
                "HEXASLIDE_GRPC" => self.grpc = parse(var, &v)?,
                "HEXASLIDE_ROBOT_DIR" => self.robot_dir = Some(PathBuf::from(v)),
                "HEXASLIDE_REFLECTION" => self.reflection = parse(var, &v)?,
                "HEXASLIDE_LOG_FORMAT" => {
                    self.log_format = match v.trim() {
                        "text" => LogFormat::Text,
                        "json" => LogFormat::Json,
                        _ => anyhow::bail!("{var}={v:?}: expected \"text\" or \"json\""),
                    }
                }
                "HEXASLIDE_BODY_BYTES" => self.limits.body_bytes = parse(var, &v)?,
                "HEXASLIDE_MAX_SAMPLES" => self.limits.max_samples = parse(var, &v)?,
                "HEXASLIDE_MAX_MOVES" => self.limits.max_moves = parse(var, &v)?,
                "HEXASLIDE_MAX_STREAM_SAMPLES" => self.limits.max_stream_samples = parse(var, &v)?,
                "HEXASLIDE_TIMEOUT_MS" => self.limits.timeout_ms = parse(var, &v)?,
                "HEXASLIDE_WORKERS" => self.limits.workers = parse(var, &v)?,
                "HEXASLIDE_MAX_PENDING" => self.limits.max_pending = parse(var, &v)?,
                "HEXASLIDE_RATE_PER_S" => self.limits.rate_per_s = parse(var, &v)?,
                "HEXASLIDE_BURST" => self.limits.burst = parse(var, &v)?,
                "HEXASLIDE_MAX_CONNECTIONS" => self.limits.max_connections = parse(var, &v)?,
                "HEXASLIDE_MAX_CONNECTIONS_PER_ADDRESS" => {
                    self.limits.max_connections_per_address = parse(var, &v)?;
                }
                "HEXASLIDE_BODY_READ_TIMEOUT_MS" => self.limits.body_read_timeout_ms = parse(var, &v)?,
                "HEXASLIDE_WRITE_TIMEOUT_MS" => self.limits.write_timeout_ms = parse(var, &v)?,
                "HEXASLIDE_ANSWER_MEMORY_BYTES" => self.limits.answer_memory_bytes = parse(var, &v)?,
                "HEXASLIDE_METRICS" => self.metrics = Some(parse(var, &v)?),
                "HEXASLIDE_INSECURE" => self.insecure = parse(var, &v)?,
                "HEXASLIDE_TLS_CERT" => self.tls.cert = Some(PathBuf::from(v)),
                "HEXASLIDE_TLS_KEY" => self.tls.key = Some(PathBuf::from(v)),
                "HEXASLIDE_TLS_CLIENT_CA" => self.tls.client_ca = Some(PathBuf::from(v)),
                "HEXASLIDE_TOKENS_FILE" => self.auth.tokens_file = Some(PathBuf::from(v)),
                "HEXASLIDE_DRAIN_DELAY_MS" => self.shutdown.drain_delay_ms = parse(var, &v)?,
                "HEXASLIDE_SHUTDOWN_TIMEOUT_MS" => self.shutdown.timeout_ms = parse(var, &v)?,
                _ => unreachable!("every ENV_VARS entry is handled"),
            }
        }
        Ok(())
    }

    /// Checks the values that have no meaningful zero, the TLS pair, and the safe default: a
    /// listener on a non-loopback address needs TLS and tokens unless `insecure` is set.
    pub fn validate(&self) -> anyhow::Result<()> {
        let l = &self.limits;
        for (name, v) in [
            ("limits.body_bytes", l.body_bytes as u64),
            ("limits.max_samples", l.max_samples as u64),
            ("limits.max_stream_samples", l.max_stream_samples as u64),
            ("limits.timeout_ms", l.timeout_ms),
            ("limits.max_pending", l.max_pending as u64),
            ("limits.max_connections", l.max_connections as u64),
            ("limits.max_connections_per_address", l.max_connections_per_address as u64),
            ("limits.body_read_timeout_ms", l.body_read_timeout_ms),
            ("limits.header_read_timeout_ms", l.header_read_timeout_ms),
            ("limits.idle_timeout_ms", l.idle_timeout_ms),
            ("limits.write_timeout_ms", l.write_timeout_ms),
            ("limits.answer_memory_bytes", l.answer_memory_bytes as u64),
            ("http2.max_concurrent_streams", u64::from(self.http2.max_concurrent_streams)),
            ("http2.max_header_list_size", u64::from(self.http2.max_header_list_size)),
            ("http2.keepalive_timeout_ms", self.http2.keepalive_timeout_ms),
        ] {
            anyhow::ensure!(v > 0, "{name}: must be > 0");
        }
        anyhow::ensure!(
            self.auth.protect_metrics != Some(false),
            "auth.protect_metrics: false is no longer supported (GET /metrics needs a token with the \
             scope \"metrics\" when tokens are on); set `metrics = \"ADDR:PORT\"` to serve it \
             without a token on a separate listener"
        );
        for (i, h) in self.allowed_hosts.iter().enumerate() {
            let name_ok = |s: &str| {
                !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'.')
            };
            let ipv6_ok =
                |s: &str| s.len() > 2 && s.bytes().all(|b| b.is_ascii_hexdigit() || b == b':' || b == b'.');
            let ok = h.len() <= 253
                && match h.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
                    Some(v6) => ipv6_ok(v6),
                    None => name_ok(h),
                };
            anyhow::ensure!(
                ok,
                "allowed_hosts[{i}]: {h:?} is not a host name (letters, digits, '-' and '.', or an \
                 IPv6 address in brackets; without a port)"
            );
        }
        anyhow::ensure!(
            l.rate_per_s.is_finite() && l.rate_per_s >= 0.0,
            "limits.rate_per_s: must be a finite number >= 0 (0 = no limit), got {}",
            l.rate_per_s
        );
        anyhow::ensure!(
            l.rate_per_s == 0.0 || l.burst >= 1,
            "limits.burst: must be >= 1 when limits.rate_per_s is set"
        );
        match (&self.tls.cert, &self.tls.key) {
            (Some(_), None) => anyhow::bail!("tls.key: missing (tls.cert is set; they go together)"),
            (None, Some(_)) => anyhow::bail!("tls.cert: missing (tls.key is set; they go together)"),
            (None, None) if self.tls.client_ca.is_some() => {
                anyhow::bail!("tls.client_ca: needs tls.cert and tls.key (mutual TLS is TLS)")
            }
            _ => {}
        }
        let exposed = self.exposure();
        if !self.insecure && !exposed.is_empty() {
            anyhow::bail!(
                "{}; serving a non-loopback address like that needs `insecure = true` in the \
                 configuration (or --insecure)",
                exposed.join("; ")
            );
        }
        Ok(())
    }

    /// What makes this configuration insecure: per listener on a non-loopback address, the
    /// missing TLS and the missing tokens. Empty when every listener is on loopback or both
    /// are configured.
    pub fn exposure(&self) -> Vec<String> {
        let mut missing = Vec::new();
        if !self.tls.enabled() {
            missing.push("without TLS ([tls] cert, key)");
        }
        if self.auth.tokens_file.is_none() {
            missing.push("without tokens ([auth] tokens_file)");
        }
        if missing.is_empty() {
            return Vec::new();
        }
        [("http", self.http), ("grpc", self.grpc)]
            .into_iter()
            .filter(|(_, a)| !a.ip().is_loopback())
            .map(|(name, a)| {
                format!("{name} = {a} is not a loopback address and is served {}", missing.join(" and "))
            })
            .collect()
    }

    /// The built-in robots plus every robot file in `robot_dir`.
    pub fn load_robots(&self) -> anyhow::Result<Robots> {
        let mut robots = Robots::builtin();
        let Some(dir) = &self.robot_dir else { return Ok(robots) };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| anyhow::anyhow!("robot_dir {}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml" || e == "json"))
            .collect();
        files.sort();
        for path in files {
            let text =
                std::fs::read_to_string(&path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            let file = if path.extension().is_some_and(|e| e == "json") {
                RobotFile::from_json_str(&text)
            } else {
                RobotFile::from_toml_str(&text)
            };
            let robot =
                file.and_then(|f| f.to_robot()).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            robots.add(robot).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        }
        Ok(robots)
    }
}
