//! What every request passes before a handler, on both listeners: the token check (401 /
//! UNAUTHENTICATED, 403 / PERMISSION_DENIED), the rate limit (429 / RESOURCE_EXHAUSTED), and,
//! on HTTP, the body limit answered at once (413) while the rest of the body is read and
//! dropped, so that a client that sends its whole body before reading (no
//! `Expect: 100-continue`) still reads the answer.
//!
//! Order: observe (request id, log line, metrics) -> guard -> handler. The guard sees only the
//! path and headers, so a refused request costs no body parsing.

use std::future::Future;
use std::net::IpAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{self, HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use bytes::{Bytes, BytesMut};
use http_body::Body as _;
use http_body_util::BodyExt;

use super::auth::{Access, Principal, Scope, TokenStore, bearer};
use super::error::ServiceError;
use super::listen::{Guarded, PeerInfo};
use super::ratelimit::RateLimiter;

/// Bytes of an over-limit body read and dropped after the 413, at least (or 4 times
/// `limits.body_bytes` when that is more).
pub const DRAIN_BYTES: u64 = 64 << 20;
/// Time spent reading and dropping an over-limit body, at most.
pub const DRAIN_TIME: Duration = Duration::from_secs(5);

/// The name of the token a request came with, in the response's extensions (for the log
/// line and the metrics of the observe layers).
#[derive(Debug, Clone)]
pub struct TokenName(pub Arc<str>);

/// Tokens, rate limits and the body limit. Cheap to clone.
#[derive(Debug, Clone)]
pub struct Guard(Arc<Inner>);

#[derive(Debug)]
struct Inner {
    tokens: Option<Arc<TokenStore>>,
    limiter: Option<RateLimiter>,
    settings: GuardSettings,
}

/// The guard's limits besides tokens and rate.
#[derive(Debug, Clone)]
pub struct GuardSettings {
    /// `limits.body_bytes`.
    pub body_limit: usize,
    /// `limits.body_read_timeout_ms`: the whole body within this time after the headers.
    pub body_timeout: Duration,
    /// `allowed_hosts`: Host names served in tokenless mode besides the loopback names
    /// (lower case, no port).
    pub allowed_hosts: Vec<String>,
}

impl GuardSettings {
    /// This body limit; the default body timeout (30 s), no extra host names.
    pub fn new(body_limit: usize) -> Self {
        Self { body_limit, body_timeout: Duration::from_secs(30), allowed_hosts: Vec::new() }
    }
}

/// The Host names always served in tokenless mode (any port).
pub const LOOPBACK_HOSTS: [&str; 3] = ["localhost", "127.0.0.1", "[::1]"];

impl Guard {
    /// A guard with these tokens (None: no token needed), rate limit and settings.
    pub fn new(
        tokens: Option<Arc<TokenStore>>,
        limiter: Option<RateLimiter>,
        settings: GuardSettings,
    ) -> Self {
        let mut settings = settings;
        for h in &mut settings.allowed_hosts {
            *h = h.to_ascii_lowercase();
        }
        Self(Arc::new(Inner { tokens, limiter, settings }))
    }

    /// No tokens, no rate limit.
    pub fn open(body_limit: usize) -> Self {
        Self::new(None, None, GuardSettings::new(body_limit))
    }

    /// The tokenless mode's rules for a request of a web page's kind (README "Security"),
    /// health and readiness excepted: its Host must be a loopback name (or one of `allowed_hosts`), and a POST body must be
    /// `application/json`, which a page of another origin cannot send without the server's
    /// consent (CORS), so DNS rebinding and simple cross-origin POSTs are refused.
    fn tokenless_rules(&self, req: &Request) -> Result<(), ServiceError> {
        // Probes (a kubelet sends the pod's address as Host) read nothing and start no work.
        if matches!(req.uri().path(), "/healthz" | "/readyz") {
            return Ok(());
        }
        let host = req.uri().authority().map(|a| a.as_str().to_string()).or_else(|| {
            req.headers().get(header::HOST).map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned())
        });
        if let Some(host) = host {
            let name = host_name(&host).to_ascii_lowercase();
            let served =
                LOOPBACK_HOSTS.contains(&name.as_str()) || self.0.settings.allowed_hosts.contains(&name);
            if !served {
                let mut names: Vec<&str> = LOOPBACK_HOSTS.to_vec();
                names.extend(self.0.settings.allowed_hosts.iter().map(String::as_str));
                return Err(ServiceError::MisdirectedHost(format!(
                    "{:?} is not served without tokens (only {}, any port; more with `allowed_hosts`)",
                    shorten(&host),
                    names.join(", ")
                )));
            }
        }
        // Only a body a route takes (a POST elsewhere is answered 405 or 404 by the router).
        let route = super::routes::route_label(req.uri().path());
        let takes_post = super::routes::ROUTES.contains(&("POST", route));
        if req.method() == http::Method::POST && takes_post {
            let media = req
                .headers()
                .get(header::CONTENT_TYPE)
                .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned());
            let ok = media.as_deref().is_some_and(|m| {
                m.split(';').next().unwrap_or("").trim().eq_ignore_ascii_case("application/json")
            });
            if !ok {
                let got = media.map_or_else(|| "none".to_string(), |m| format!("{:?}", shorten(&m)));
                return Err(ServiceError::UnsupportedMediaType(format!(
                    "a POST body must be sent as `Content-Type: application/json` without tokens; got {got}"
                )));
            }
        }
        Ok(())
    }

    /// Whether tokens are checked.
    pub fn has_tokens(&self) -> bool {
        self.0.tokens.is_some()
    }

    /// Whether requests are rate limited (`limits.rate_per_s`).
    pub fn has_rate_limit(&self) -> bool {
        self.0.limiter.is_some()
    }

    /// What an HTTP route (a template of [`super::routes::ROUTES`], or "unmatched") needs.
    pub fn http_access(&self, route: &str) -> Access {
        match route {
            // Health, and the page's static files (its calls to the API carry the token).
            "/healthz" | "/readyz" | "/" | "/app.js" | "/app.css" => Access::Open,
            // With tokens, always the scope (`metrics` serves it open on its own listener).
            "/metrics" if self.has_tokens() => Access::Scope(Scope::Metrics),
            "/metrics" => Access::Open,
            "/v1/robots" | "/v1/robots/{name}" => Access::Scope(Scope::Robots),
            "/v1/evaluate"
            | "/v1/fk"
            | "/v1/plan"
            | "/v1/gcode/translate"
            | "/v1/capacity"
            | "/v1/workspace"
            | "/v1/calibrate"
            | "/v1/calibration/poses" => Access::Scope(Scope::Compute),
            // The API description and paths that do not exist: any valid token.
            _ => Access::Authenticated,
        }
    }

    /// What a gRPC method (its path) needs.
    pub fn grpc_access(path: &str) -> Access {
        match path {
            p if p.starts_with("/grpc.health.v1.Health/") => Access::Open,
            "/hexaslide.v1.Hexaslide/ListRobots" | "/hexaslide.v1.Hexaslide/GetRobot" => {
                Access::Scope(Scope::Robots)
            }
            "/hexaslide.v1.Hexaslide/Evaluate"
            | "/hexaslide.v1.Hexaslide/ForwardKinematics"
            | "/hexaslide.v1.Hexaslide/Plan"
            | "/hexaslide.v1.Hexaslide/PlanStream"
            | "/hexaslide.v1.Hexaslide/TranslateGcode"
            | "/hexaslide.v1.Hexaslide/Capacity"
            | "/hexaslide.v1.Hexaslide/Workspace"
            | "/hexaslide.v1.Hexaslide/Calibrate"
            | "/hexaslide.v1.Hexaslide/CalibrationPoses" => Access::Scope(Scope::Compute),
            // Reflection and unknown methods: any valid token.
            _ => Access::Authenticated,
        }
    }

    /// Checks the token (when the server has tokens) and the rate limit (keyed by the token's
    /// name, else by the client's address). Open routes pass without either.
    pub fn check(
        &self,
        access: Access,
        authorization: Option<&HeaderValue>,
        remote: Option<IpAddr>,
    ) -> Result<Option<Principal>, Box<Refusal>> {
        if access == Access::Open {
            return Ok(None);
        }
        let principal = match &self.0.tokens {
            None => None,
            Some(store) => {
                let value = match authorization.map(|v| v.to_str()) {
                    None => {
                        return Err(Box::new((
                            ServiceError::Unauthenticated(
                                "missing: send `Authorization: Bearer SECRET` (gRPC: `authorization` metadata)"
                                    .into(),
                            ),
                            None,
                        )));
                    }
                    Some(Ok(v)) => v,
                    Some(Err(_)) => "",
                };
                let Some(secret) = bearer(Some(value)) else {
                    return Err(Box::new((
                        ServiceError::Unauthenticated("not of the form `Bearer SECRET`".into()),
                        None,
                    )));
                };
                let tokens = store.tokens();
                let Some(p) = tokens.verify(secret).cloned() else {
                    return Err(Box::new((
                        ServiceError::Unauthenticated("the token is not one of auth.tokens_file".into()),
                        None,
                    )));
                };
                if let Access::Scope(s) = access
                    && !p.scopes.contains(&s)
                {
                    let name = p.name.clone();
                    return Err(Box::new((
                        ServiceError::Forbidden { token: p.name.to_string(), scope: s.as_str() },
                        Some(name),
                    )));
                }
                Some(p)
            }
        };
        if let Some(limiter) = &self.0.limiter {
            let key = match (&principal, remote) {
                (Some(p), _) => format!("token:{}", p.name),
                (None, Some(ip)) => format!("ip:{ip}"),
                (None, None) => "unknown".to_string(),
            };
            if let Err(wait) = limiter.check(&key) {
                return Err(Box::new((ServiceError::RateLimited(wait), principal.map(|p| p.name))));
            }
        }
        Ok(principal)
    }
}

/// Why a request is refused before it runs, and the name of the token it came with.
pub type Refusal = (ServiceError, Option<Arc<str>>);

/// The bytes read and dropped after an early answer: 64 MiB or 4 x the body limit.
fn drain_bound(body_limit: usize) -> u64 {
    DRAIN_BYTES.max(4 * body_limit as u64)
}

/// Reads and drops the rest of a request body in the background, for at most
/// [`drain_bound`] bytes and [`DRAIN_TIME`]; then the body is dropped (and the connection,
/// told `Connection: close`, closes).
fn drain(mut body: Body, body_limit: usize) {
    let bound = drain_bound(body_limit);
    tokio::spawn(async move {
        let mut n = 0u64;
        let _ = tokio::time::timeout(DRAIN_TIME, async {
            while let Some(Ok(frame)) = body.frame().await {
                if let Some(d) = frame.data_ref() {
                    n += d.len() as u64;
                    if n >= bound {
                        break;
                    }
                }
            }
        })
        .await;
        tracing::debug!(bytes = n, "drained the body of a refused request");
    });
}

/// `res` for a request whose body is unread: the body is drained in the background, and an
/// HTTP/1 connection is closed after the answer.
fn answer_early(mut res: Response, body: Body, version: http::Version, body_limit: usize) -> Response {
    if body.is_end_stream() {
        return res;
    }
    drain(body, body_limit);
    if version < http::Version::HTTP_2 {
        res.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    }
    res
}

fn too_large(limit: usize) -> ServiceError {
    ServiceError::TooLarge {
        field: String::new(),
        message: format!("the body exceeds the limit of {limit} bytes"),
    }
}

/// The name part of a Host value: `[::1]:8080` -> `[::1]`, `localhost:8080` -> `localhost`.
fn host_name(host: &str) -> &str {
    let host = host.trim();
    // Userinfo has no place in Host; an authority with one is judged by what follows it.
    let host = host.rsplit_once('@').map_or(host, |(_, h)| h);
    if host.starts_with('[') {
        return host.find(']').map_or(host, |i| &host[..=i]);
    }
    host.split_once(':').map_or(host, |(h, _)| h)
}

/// At most 64 characters of a client's header value, for a message.
fn shorten(s: &str) -> String {
    s.chars().take(64).collect()
}

/// Why a body could not be read.
enum BodyError {
    TooLarge,
    Broken(String),
}

/// Reads `body` up to `limit` bytes. The first frame is kept as it is (short bodies come in
/// one); later ones are joined, into room for the declared length (a long body grown by
/// doubling was copied about twice over, into fresh pages each time).
async fn read_body(body: &mut Body, limit: usize, room: usize) -> Result<Bytes, BodyError> {
    let mut first: Option<Bytes> = None;
    let mut rest = BytesMut::new();
    let mut len = 0usize;
    loop {
        match body.frame().await {
            None => break,
            Some(Ok(frame)) => {
                let Ok(d) = frame.into_data() else { continue };
                len += d.len();
                if len > limit {
                    return Err(BodyError::TooLarge);
                }
                match &first {
                    None => first = Some(d),
                    Some(f) => {
                        if rest.is_empty() {
                            rest.reserve(room.max(f.len() + d.len()));
                            rest.extend_from_slice(f);
                        }
                        rest.extend_from_slice(&d);
                    }
                }
            }
            Some(Err(e)) => return Err(BodyError::Broken(e.to_string())),
        }
    }
    Ok(if rest.is_empty() { first.unwrap_or_default() } else { rest.freeze() })
}

/// The HTTP guard (an axum middleware): in tokenless mode the Host and Content-Type rules
/// (421, 415), then tokens, rate limit, then the body, read here up to `limits.body_bytes`
/// (413 at once beyond it, by `Content-Length` or while reading) within
/// `limits.body_read_timeout_ms` (408).
pub async fn http_guard(State(guard): State<Guard>, req: Request, next: Next) -> Response {
    let route = super::routes::route_label(req.uri().path());
    let access = guard.http_access(route);
    let remote = req.extensions().get::<PeerInfo>().and_then(|p| p.remote).map(|a| a.ip());
    let version = req.version();
    let limit = guard.0.settings.body_limit;
    if !guard.has_tokens()
        && let Err(e) = guard.tokenless_rules(&req)
    {
        return answer_early(e.into_response(), req.into_body(), version, limit);
    }
    let principal = match guard.check(access, req.headers().get(header::AUTHORIZATION), remote) {
        Ok(p) => p,
        Err(refusal) => {
            let (e, name) = *refusal;
            let mut res = answer_early(e.into_response(), req.into_body(), version, limit);
            if let Some(n) = name {
                res.extensions_mut().insert(TokenName(n));
            }
            return res;
        }
    };
    let name = principal.as_ref().map(|p| TokenName(p.name.clone()));
    let (mut parts, body) = req.into_parts();
    let req = if body.is_end_stream() {
        Request::from_parts(parts, body)
    } else {
        let declared = parts
            .headers
            .get(header::CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.parse::<u64>().ok());
        if declared.is_some_and(|n| n > limit as u64) {
            return with_name(answer_early(too_large(limit).into_response(), body, version, limit), name);
        }
        let mut body = body;
        let room = declared.map_or(0, |n| n as usize);
        let timeout = guard.0.settings.body_timeout;
        let bytes = match tokio::time::timeout(timeout, read_body(&mut body, limit, room)).await {
            Ok(Ok(b)) => b,
            Ok(Err(BodyError::TooLarge)) => {
                let res = answer_early(too_large(limit).into_response(), body, version, limit);
                return with_name(res, name);
            }
            Ok(Err(BodyError::Broken(e))) => {
                let e = crate::api::ApiError::invalid("", format!("reading the body: {e}"));
                return with_name(ServiceError::from(e).into_response(), name);
            }
            Err(_) => {
                tracing::info!(
                    listener = "http",
                    timeout_ms = timeout.as_millis() as u64,
                    "cut a request body that did not arrive in time (limits.body_read_timeout_ms)"
                );
                let mut res = ServiceError::BodyTimeout(timeout.as_millis() as u64).into_response();
                if version < http::Version::HTTP_2 {
                    res.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
                }
                return with_name(res, name);
            }
        };
        parts.headers.remove(header::TRANSFER_ENCODING);
        parts.headers.insert(header::CONTENT_LENGTH, HeaderValue::from(bytes.len()));
        Request::from_parts(parts, Body::from(bytes))
    };
    with_name(next.run(req).await, name)
}

fn with_name(mut res: Response, name: Option<TokenName>) -> Response {
    if let Some(n) = name {
        res.extensions_mut().insert(n);
    }
    res
}

/// The gRPC guard (a tower layer for tonic's server): tokens and rate limit per call; the
/// call counts as in flight on its connection until its response body ends.
#[derive(Debug, Clone)]
pub struct GuardLayer(pub Guard);

impl<S> tower::Layer<S> for GuardLayer {
    type Service = GuardService<S>;
    fn layer(&self, inner: S) -> GuardService<S> {
        GuardService { inner, guard: self.0.clone() }
    }
}

/// See [`GuardLayer`].
#[derive(Debug, Clone)]
pub struct GuardService<S> {
    inner: S,
    guard: Guard,
}

type BoxFuture<T> = Pin<Box<dyn Future<Output = T> + Send>>;

impl<S, B, RB> tower::Service<http::Request<B>> for GuardService<S>
where
    S: tower::Service<http::Request<tonic::body::Body>, Response = http::Response<RB>>,
    S::Future: Send + 'static,
    S::Error: Send + 'static,
    B: http_body::Body<Data = Bytes> + Send + 'static,
    B::Error: Into<Box<dyn std::error::Error + Send + Sync>>,
    RB: http_body::Body<Data = Bytes> + Send + 'static,
    RB::Error: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    type Response = http::Response<tonic::body::Body>;
    type Error = S::Error;
    type Future = BoxFuture<Result<Self::Response, S::Error>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: http::Request<B>) -> Self::Future {
        let peer = req.extensions().get::<PeerInfo>();
        let in_flight = peer.map(PeerInfo::begin);
        let remote = peer.and_then(|p| p.remote).map(|a| a.ip());
        let access = Guard::grpc_access(req.uri().path());
        match self.guard.check(access, req.headers().get(header::AUTHORIZATION), remote) {
            Err(refusal) => {
                let (e, name) = *refusal;
                let mut res = e.to_status().into_http::<tonic::body::Body>();
                if let Some(n) = name {
                    res.extensions_mut().insert(TokenName(n));
                }
                Box::pin(std::future::ready(Ok(res)))
            }
            Ok(principal) => {
                let timeout = self.guard.0.settings.body_timeout;
                let req = req.map(|b| tonic::body::Body::new(Timed::new(b, timeout)));
                let fut = self.inner.call(req);
                Box::pin(async move {
                    let res = fut.await?;
                    let mut res = Guarded::response(res, in_flight).map(tonic::body::Body::new);
                    if let Some(p) = principal {
                        res.extensions_mut().insert(TokenName(p.name));
                    }
                    Ok(res)
                })
            }
        }
    }
}

pin_project_lite::pin_project! {
    /// A request body that must end within a time (`limits.body_read_timeout_ms`); after it,
    /// the next read fails with DEADLINE_EXCEEDED (a body that ended is not timed).
    pub struct Timed<B> {
        #[pin]
        inner: B,
        deadline: Pin<Box<tokio::time::Sleep>>,
        timeout: Duration,
        done: bool,
    }
}

impl<B> Timed<B> {
    /// `inner`, to end within `timeout` from now.
    pub fn new(inner: B, timeout: Duration) -> Self {
        Self { inner, deadline: Box::pin(tokio::time::sleep(timeout)), timeout, done: false }
    }
}

impl<B> http_body::Body for Timed<B>
where
    B: http_body::Body<Data = Bytes>,
    B::Error: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    type Data = Bytes;
    type Error = Box<dyn std::error::Error + Send + Sync>;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Bytes>, Self::Error>>> {
        let this = self.project();
        if *this.done {
            return this.inner.poll_frame(cx).map_err(Into::into);
        }
        match this.inner.poll_frame(cx) {
            Poll::Ready(None) => {
                *this.done = true;
                Poll::Ready(None)
            }
            Poll::Ready(Some(r)) => Poll::Ready(Some(r.map_err(Into::into))),
            Poll::Pending => {
                if this.deadline.as_mut().poll(cx).is_ready() {
                    *this.done = true;
                    let ms = this.timeout.as_millis() as u64;
                    tracing::info!(
                        listener = "grpc",
                        timeout_ms = ms,
                        "cut a request body that did not arrive in time (limits.body_read_timeout_ms)"
                    );
                    let status = ServiceError::BodyTimeout(ms).to_status();
                    return Poll::Ready(Some(Err(Box::new(status))));
                }
                Poll::Pending
            }
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_route_and_method_has_its_access() {
        let g = Guard::open(1);
        for (_, route) in super::super::http::ROUTES {
            let a = g.http_access(route);
            let want = match *route {
                "/healthz" | "/readyz" | "/metrics" | "/" | "/app.js" | "/app.css" => Access::Open,
                "/openapi.json" => Access::Authenticated,
                r if r.starts_with("/v1/robots") => Access::Scope(Scope::Robots),
                _ => Access::Scope(Scope::Compute),
            };
            assert_eq!(a, want, "{route}");
        }
        assert_eq!(host_name("[::1]:8080"), "[::1]");
        assert_eq!(host_name("localhost:8080"), "localhost");
        assert_eq!(host_name("127.0.0.1"), "127.0.0.1");
        assert_eq!(host_name("evil.example:80"), "evil.example");
        assert_eq!(host_name("x@localhost:1"), "localhost");
        assert_eq!(g.http_access("unmatched"), Access::Authenticated);
        assert_eq!(Guard::grpc_access("/grpc.health.v1.Health/Check"), Access::Open);
        assert_eq!(Guard::grpc_access("/hexaslide.v1.Hexaslide/Plan"), Access::Scope(Scope::Compute));
        assert_eq!(Guard::grpc_access("/grpc.reflection.v1alpha.ServerReflection/x"), Access::Authenticated);
        assert_eq!(drain_bound(1 << 20), 64 << 20);
        assert_eq!(drain_bound(32 << 20), 128 << 20);
    }
}
