//! Logs, metrics and request ids.
//!
//! Metrics (Prometheus text at `GET /metrics`; with tokens it needs the scope `metrics`, and
//! the open `metrics` listener shows them without the `token` label, see
//! `without_token_label`):
//!
//! | metric | labels | what |
//! |---|---|---|
//! | `hexaslide_requests_total` | `transport` (http, grpc), `route`, `status`, `token` | requests answered; `status` is the HTTP status or the gRPC code name, `token` the token's name (`-` without one) |
//! | `hexaslide_request_duration_seconds` | `transport`, `route` | latency histogram, until the response headers |
//! | `hexaslide_samples_total` | `call` (evaluate, fk, plan) | samples computed |
//! | `hexaslide_violations_total` | `kind` | limit violations found in answers |
//! | `hexaslide_busy_workers` | | computations running now |
//! | `hexaslide_connections_refused_total` | `listener`, `reason` (total, per_address) | connections closed at once at `limits.max_connections` or `limits.max_connections_per_address` |
//! | `hexaslide_tls_handshake_failures_total` | `listener` | handshakes that failed or timed out |
//! | `hexaslide_reloads_total` | `what` (tls, tokens), `result` (ok, error) | reloads of changed files |
//!
//! Every answer, HTTP and gRPC, carries `x-hexaslide-instance`: the host name of the process
//! ([`instance`]), so a client behind a load balancer can tell which replica answered.

use std::hash::{BuildHasher, Hasher};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};

use super::config::LogFormat;

/// Latency buckets (s): 50 µs to 30 s.
const LATENCY_BUCKETS: &[f64] = &[
    0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0,
    10.0, 30.0,
];

/// The process's metrics recorder, installed as the global `metrics` recorder on first use.
/// Several servers in one process (tests) share it.
pub fn metrics_handle() -> PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let builder = PrometheusBuilder::new()
                .set_buckets_for_metric(Matcher::Suffix("_seconds".into()), LATENCY_BUCKETS)
                .expect("the bucket list is not empty");
            let recorder = builder.build_recorder();
            let handle = recorder.handle();
            // Fails only if the embedding program installed its own recorder; then ours stays
            // empty and `/metrics` says little, which is the embedder's choice.
            let _ = metrics::set_global_recorder(recorder);
            metrics::describe_counter!("hexaslide_requests_total", "Requests answered");
            metrics::describe_histogram!(
                "hexaslide_request_duration_seconds",
                metrics::Unit::Seconds,
                "Request latency until the response headers"
            );
            metrics::describe_counter!("hexaslide_samples_total", "Samples computed");
            metrics::describe_counter!("hexaslide_violations_total", "Limit violations in answers");
            metrics::describe_gauge!("hexaslide_busy_workers", "Computations running now");
            handle
        })
        .clone()
}

/// Whether a request is a probe (health, readiness, metrics, gRPC health) that succeeded:
/// its log line is at DEBUG, so that a balancer's probes every second do not fill the log
/// (failed probes stay at INFO, and every probe is counted in the metrics).
pub(crate) fn quiet_probe(route: &str, ok: bool) -> bool {
    ok && matches!(route, "/healthz" | "/readyz" | "/metrics" | "/grpc.health.v1.Health/")
}

/// One log line per request: at INFO, or at DEBUG for a [`quiet_probe`].
macro_rules! request_line {
    ($quiet:expr, $($field:tt)+) => {
        if $quiet {
            tracing::debug!($($field)+)
        } else {
            tracing::info!($($field)+)
        }
    };
}
pub(crate) use request_line;

/// Counts one answered request and its latency.
pub(crate) fn record_request(transport: &'static str, route: &str, status: &str, token: &str, seconds: f64) {
    metrics::counter!(
        "hexaslide_requests_total",
        "transport" => transport, "route" => route.to_string(), "status" => status.to_string(),
        "token" => token.to_string()
    )
    .increment(1);
    metrics::histogram!("hexaslide_request_duration_seconds", "transport" => transport, "route" => route.to_string())
        .record(seconds);
}

/// Installs the `tracing` subscriber (filter from `RUST_LOG`, default "info"). Does nothing if
/// one is installed already.
pub fn init_logging(format: LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder =
        tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi);
    let _ = match format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder.json().flatten_event(true).try_init(),
    };
}

/// The name of this replica: the `HOSTNAME` environment variable (a container's id under
/// Docker, the pod name under Kubernetes), else the kernel's host name. Sent as
/// `x-hexaslide-instance` on every answer; `None` if neither is usable as a header value.
pub fn instance() -> Option<&'static axum::http::HeaderValue> {
    static INSTANCE: OnceLock<Option<axum::http::HeaderValue>> = OnceLock::new();
    INSTANCE
        .get_or_init(|| {
            let name = std::env::var("HOSTNAME")
                .ok()
                .filter(|h| !h.trim().is_empty())
                .or_else(|| std::fs::read_to_string("/proc/sys/kernel/hostname").ok())?;
            let name = name.trim();
            if name.is_empty() || name.len() > 253 || !name.bytes().all(|b| b.is_ascii_graphic()) {
                return None;
            }
            axum::http::HeaderValue::from_str(name).ok()
        })
        .as_ref()
}

/// The header that names the replica (see [`instance`]).
pub const INSTANCE_HEADER: &str = "x-hexaslide-instance";

/// A request id: the client's `x-request-id` if it is short visible ASCII, else a new one
/// (a per-process random prefix and a counter).
pub(crate) fn request_id(client: Option<&axum::http::HeaderValue>) -> String {
    if let Some(v) = client.and_then(|v| v.to_str().ok())
        && !v.is_empty()
        && v.len() <= 128
        && v.bytes().all(|b| b.is_ascii_graphic())
    {
        return v.to_string();
    }
    static PREFIX: OnceLock<u32> = OnceLock::new();
    static NEXT: AtomicU64 = AtomicU64::new(1);
    let prefix = *PREFIX.get_or_init(|| {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u128(
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos()),
        );
        h.finish() as u32
    });
    format!("{prefix:08x}-{:010}", NEXT.fetch_add(1, Ordering::Relaxed))
}

/// Prometheus text without the `token` label: the series that differed only by it summed,
/// each at the place of its first line. For the open metrics listener, which shows no token
/// name.
pub(crate) fn without_token_label(text: &str) -> String {
    enum Line<'a> {
        Text(&'a str),
        Sum(String),
    }
    let mut lines = Vec::new();
    let mut sums: std::collections::HashMap<String, f64> = std::collections::HashMap::new();
    for line in text.lines() {
        match strip_token(line) {
            Some((series, value)) => {
                let v = value.trim().parse::<f64>().unwrap_or(0.0);
                match sums.get_mut(&series) {
                    Some(s) => *s += v,
                    None => {
                        sums.insert(series.clone(), v);
                        lines.push(Line::Sum(series));
                    }
                }
            }
            None => lines.push(Line::Text(line)),
        }
    }
    let mut out = String::with_capacity(text.len());
    for line in lines {
        match line {
            Line::Text(t) => out.push_str(t),
            Line::Sum(series) => {
                let v = sums[&series];
                out.push_str(&series);
                out.push(' ');
                if v.fract() == 0.0 && v.abs() < 1e15 {
                    out.push_str(&format!("{}", v as i64));
                } else {
                    out.push_str(&format!("{v}"));
                }
            }
        }
        out.push('\n');
    }
    out
}

/// A series line with a `token` label: the series without it, and the value.
fn strip_token(line: &str) -> Option<(String, &str)> {
    if line.starts_with('#') {
        return None;
    }
    let (series, value) = line.rsplit_once(' ')?;
    let open = series.find('{')?;
    let (at, first) = match series[open..].find(",token=\"") {
        Some(i) => (open + i, false),
        None if series[open..].starts_with("{token=\"") => (open, true),
        None => return None,
    };
    // The label value ends at the first quote not escaped by a backslash.
    let bytes = series.as_bytes();
    let mut i = at + 8;
    while i < bytes.len() && bytes[i] != b'"' {
        i += if bytes[i] == b'\\' { 2 } else { 1 };
    }
    if i >= bytes.len() {
        return None;
    }
    let after = &series[i + 1..];
    let stripped = if first {
        // The first label: drop the comma after it, or the braces when it was the only one.
        match after.strip_prefix(',') {
            Some(rest) => format!("{}{{{rest}", &series[..at]),
            None => format!("{}{}", &series[..at], after.strip_prefix('}').unwrap_or(after)),
        }
    } else {
        format!("{}{after}", &series[..at])
    };
    Some((stripped, value))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_token_label_is_summed_away() {
        let text = "# TYPE hexaslide_requests_total counter\n\
            hexaslide_requests_total{transport=\"http\",route=\"/\",status=\"200\",token=\"a\"} 2\n\
            hexaslide_requests_total{transport=\"http\",route=\"/\",status=\"200\",token=\"b\\\"x\"} 3\n\
            hexaslide_requests_total{transport=\"http\",route=\"/\",status=\"401\",token=\"-\"} 1\n\
            other{token=\"a\"} 4\nother{token=\"b\",k=\"v\"} 5\nplain 7\n";
        let out = without_token_label(text);
        assert_eq!(
            out,
            "# TYPE hexaslide_requests_total counter\n\
             hexaslide_requests_total{transport=\"http\",route=\"/\",status=\"200\"} 5\n\
             hexaslide_requests_total{transport=\"http\",route=\"/\",status=\"401\"} 1\n\
             other 4\nother{k=\"v\"} 5\nplain 7\n"
        );
    }
}
