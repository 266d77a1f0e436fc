//! Service configuration: built-in defaults, then a TOML file (`--config FILE`), then
//! `HEXASLIDE_*` environment variables, then the command line's `--http` / `--grpc`.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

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
    /// Directory of robot files (`*.toml`, `*.json`) made known by name besides the built-in
    /// "paper". A relative path in a file is relative to that file's directory.
    pub robot_dir: Option<PathBuf>,
    /// Serve gRPC server reflection (grpc.reflection.v1). Default true.
    pub reflection: bool,
    /// Log lines as "text" (default) or "json". The filter is `RUST_LOG` (default "info").
    pub log_format: LogFormat,
    /// Request limits.
    pub limits: Limits,
    /// Graceful shutdown.
    pub shutdown: Shutdown,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            http: SocketAddr::from(([127, 0, 0, 1], 8080)),
            grpc: SocketAddr::from(([127, 0, 0, 1], 50051)),
            robot_dir: None,
            reflection: true,
            log_format: LogFormat::Text,
            limits: Limits::default(),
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
    /// Per-request time budget (queueing included), ms. Default 30,000. A gRPC client's shorter
    /// deadline wins.
    pub timeout_ms: u64,
    /// Computations running at once (blocking threads), 0 = one per core (the default).
    pub workers: usize,
    /// Requests admitted at once (running or waiting for a worker); beyond it a request is
    /// refused at once as overloaded (503 / RESOURCE_EXHAUSTED). Default 1024.
    pub max_pending: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self { body_bytes: 16 << 20, max_samples: 100_000, timeout_ms: 30_000, workers: 0, max_pending: 1024 }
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
    ("HEXASLIDE_TIMEOUT_MS", "limits.timeout_ms"),
    ("HEXASLIDE_WORKERS", "limits.workers"),
    ("HEXASLIDE_MAX_PENDING", "limits.max_pending"),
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
        if let Some(dir) = &config.robot_dir
            && dir.is_relative()
        {
            let base = path.parent().unwrap_or(Path::new(""));
            config.robot_dir = Some(base.join(dir));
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
                "HEXASLIDE_TIMEOUT_MS" => self.limits.timeout_ms = parse(var, &v)?,
                "HEXASLIDE_WORKERS" => self.limits.workers = parse(var, &v)?,
                "HEXASLIDE_MAX_PENDING" => self.limits.max_pending = parse(var, &v)?,
                "HEXASLIDE_DRAIN_DELAY_MS" => self.shutdown.drain_delay_ms = parse(var, &v)?,
                "HEXASLIDE_SHUTDOWN_TIMEOUT_MS" => self.shutdown.timeout_ms = parse(var, &v)?,
                _ => unreachable!("every ENV_VARS entry is handled"),
            }
        }
        Ok(())
    }

    /// Checks the values that have no meaningful zero.
    pub fn validate(&self) -> anyhow::Result<()> {
        let l = &self.limits;
        for (name, v) in [
            ("limits.body_bytes", l.body_bytes as u64),
            ("limits.max_samples", l.max_samples as u64),
            ("limits.timeout_ms", l.timeout_ms),
            ("limits.max_pending", l.max_pending as u64),
        ] {
            anyhow::ensure!(v > 0, "{name}: must be > 0");
        }
        Ok(())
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
            anyhow::ensure!(
                robots.get(robot.name()).is_none(),
                "{}: a robot named {:?} is already known (names must be unique; \"paper\" is built in)",
                path.display(),
                robot.name()
            );
            robots.insert(robot);
        }
        Ok(robots)
    }
}
