//! Limits that hold under abuse (issue 30, parts 3 to 5), through the real server on loopback:
//! the per-address connection cap (another address is still served), the body-read timeout
//! with a valid token (HTTP/1.1, HTTP/2, gRPC), the 16 KiB header limit on HTTP/1.1, `/metrics`
//! behind the `metrics` scope and the open metrics listener without token names, the page's
//! framing headers, and the tokenless mode's Host and Content-Type rules.
//!
//! Expected values are the limits set in each test and the HTTP statuses RFC 9110 names for
//! them (408, 415, 421, 431), never read back from the server's code.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use bytes::Bytes;
use hexaslide::service::auth::{Scope, mint};
use hexaslide::service::{Config, Server};
use hexaslide_client::{Client, ClientConfig};
use http_body_util::{BodyExt, Full, StreamBody};
use hyper_util::rt::{TokioExecutor, TokioIo};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpSocket, TcpStream};
use tokio::sync::oneshot;

// ---------------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------------

struct Running {
    http: SocketAddr,
    grpc: SocketAddr,
    metrics: Option<SocketAddr>,
    stop: oneshot::Sender<()>,
    done: tokio::task::JoinHandle<anyhow::Result<()>>,
}

impl Running {
    async fn stop(self) {
        let _ = self.stop.send(());
        tokio::time::timeout(Duration::from_secs(10), self.done)
            .await
            .expect("the server stops within 10 s")
            .expect("no panic")
            .expect("a clean exit");
    }
}

/// The server on ephemeral loopback ports (the metrics listener too when `config.metrics`).
async fn start(mut config: Config) -> Running {
    config.http = "127.0.0.1:0".parse().unwrap();
    config.grpc = "127.0.0.1:0".parse().unwrap();
    if config.metrics.is_some() {
        config.metrics = Some("127.0.0.1:0".parse().unwrap());
    }
    let server = Server::bind(config).await.expect("bind");
    let (http, grpc, metrics) = (server.http_addr(), server.grpc_addr(), server.metrics_addr());
    let (stop, rx) = oneshot::channel::<()>();
    let done = tokio::spawn(server.serve(async move {
        let _ = rx.await;
    }));
    Running { http, grpc, metrics, stop, done }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hexaslide-abuse-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A token file with "tok-cell-7" (compute) and "tok-ops-9" (metrics); their secrets.
fn tokens(config: &mut Config, name: &str) -> (String, String) {
    let dir = scratch(name);
    let (compute, a) = mint("tok-cell-7", &[Scope::Compute, Scope::Robots]).unwrap();
    let (metrics, b) = mint("tok-ops-9", &[Scope::Metrics]).unwrap();
    std::fs::write(dir.join("tokens.toml"), format!("{a}\n{b}")).unwrap();
    config.auth.tokens_file = Some(dir.join("tokens.toml"));
    (compute, metrics)
}

/// A TCP connection to `to` from the address `from` (any port).
async fn connect_from(from: IpAddr, to: SocketAddr) -> std::io::Result<TcpStream> {
    let s = TcpSocket::new_v4()?;
    s.bind(SocketAddr::new(from, 0))?;
    s.connect(to).await
}

/// Writes `request` and reads until the server closes or `limit` passes; the text and when
/// it ended.
async fn raw(mut s: TcpStream, request: &[u8], limit: Duration) -> (String, Duration) {
    let t0 = Instant::now();
    let _ = s.write_all(request).await;
    let mut got = Vec::new();
    let _ = tokio::time::timeout(limit, s.read_to_end(&mut got)).await;
    (String::from_utf8_lossy(&got).into_owned(), t0.elapsed())
}

struct Reply {
    status: u16,
    headers: hyper::HeaderMap,
    body: Vec<u8>,
}

impl Reply {
    fn header(&self, name: &str) -> &str {
        self.headers.get(name).and_then(|v| v.to_str().ok()).unwrap_or("")
    }
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// One request over HTTP/1.1 (`h2` false) or HTTP/2 with prior knowledge, on `io`.
async fn send<B>(io: TcpStream, h2: bool, req: hyper::Request<B>) -> Result<Reply, String>
where
    B: hyper::body::Body<Data = Bytes> + Send + Unpin + 'static,
    B::Error: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    let io = TokioIo::new(io);
    let res = if h2 {
        let (mut tx, conn) = hyper::client::conn::http2::handshake(TokioExecutor::new(), io)
            .await
            .map_err(|e| format!("h2 handshake: {e}"))?;
        tokio::spawn(conn);
        tx.send_request(req).await.map_err(|e| format!("h2 request: {e:?}"))?
    } else {
        let (mut tx, conn) =
            hyper::client::conn::http1::handshake(io).await.map_err(|e| format!("handshake: {e}"))?;
        tokio::spawn(conn);
        tx.send_request(req).await.map_err(|e| format!("request: {e:?}"))?
    };
    let status = res.status().as_u16();
    let headers = res.headers().clone();
    let body = res.into_body().collect().await.map_err(|e| format!("body: {e}"))?.to_bytes().to_vec();
    Ok(Reply { status, headers, body })
}

fn request(method: &str, uri: &str, headers: &[(&str, &str)], body: &str) -> hyper::Request<Full<Bytes>> {
    let mut b = hyper::Request::builder().method(method).uri(uri);
    for (k, v) in headers {
        b = b.header(*k, *v);
    }
    b.body(Full::new(Bytes::from(body.to_string()))).unwrap()
}

const FK: &str = r#"{"slider_position":[0.36,0.34,0.35,0.355,0.345,0.35]}"#;
const JSON: (&str, &str) = ("content-type", "application/json");

// ---------------------------------------------------------------------------------------------
// Connections
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_address_idle_connections_do_not_starve_another() {
    let (a, b): (IpAddr, IpAddr) = ("127.0.0.1".parse().unwrap(), "127.0.0.2".parse().unwrap());
    for per_address in [4, 8] {
        let mut config = Config::default();
        config.limits.max_connections = 8;
        config.limits.max_connections_per_address = per_address;
        let s = start(config).await;
        for (listener, addr) in [("http", s.http), ("grpc", s.grpc)] {
            // Eight idle connections from 127.0.0.1: the per-address cap keeps all but
            // `per_address` of them out.
            let mut held = Vec::new();
            let mut refused = 0;
            for _ in 0..8 {
                let mut c = connect_from(a, addr).await.unwrap();
                tokio::time::sleep(Duration::from_millis(20)).await;
                let mut peek = [0u8; 1];
                let gone = matches!(
                    tokio::time::timeout(Duration::from_millis(150), c.read(&mut peek)).await,
                    Ok(Ok(0)) | Ok(Err(_))
                );
                if gone {
                    refused += 1;
                } else {
                    held.push(c);
                }
            }
            assert_eq!(held.len(), per_address, "{listener}: idle connections held from {a}");
            assert_eq!(refused, 8 - per_address, "{listener}");
            // Another address: served while they are held, unless one address may take every
            // slot (per_address = max_connections), which is the starvation the cap prevents.
            let served = match listener {
                "http" => {
                    let mut ok = true;
                    for h2 in [false, true] {
                        let io = connect_from(b, addr).await.unwrap();
                        let r = send(io, h2, request("GET", "/healthz", &[("host", "127.0.0.1")], "")).await;
                        ok &= r.is_ok_and(|r| r.status == 200);
                    }
                    ok
                }
                _ => grpc_from(b, addr).await.is_ok(),
            };
            assert_eq!(
                served,
                per_address < 8,
                "{listener}: a request from {b} with {per_address} per address"
            );
            drop(held);
        }
        s.stop().await;
    }
}

/// A gRPC call (ListRobots, through the real client) on a connection from `from`.
async fn grpc_from(from: IpAddr, to: SocketAddr) -> Result<Vec<String>, String> {
    let connector = tower::service_fn(move |_: hyper::Uri| async move {
        Ok::<_, std::io::Error>(TokioIo::new(connect_from(from, to).await?))
    });
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{to}"))
        .unwrap()
        .timeout(Duration::from_secs(3))
        .connect_timeout(Duration::from_secs(2))
        .connect_with_connector(connector)
        .await
        .map_err(|e| format!("connect: {e}"))?;
    let c = Client::from_channel(channel, &ClientConfig::default());
    tokio::time::timeout(Duration::from_secs(3), c.robots())
        .await
        .map_err(|_| "no answer in 3 s".to_string())?
        .map_err(|e| format!("{:?}: {}", e.code(), e.message()))
}

// ---------------------------------------------------------------------------------------------
// Bodies and headers
// ---------------------------------------------------------------------------------------------

/// A body of `len` bytes sent one byte every 200 ms (for at most 6 s).
fn trickle(
    len: usize,
) -> StreamBody<tokio_stream::wrappers::ReceiverStream<Result<hyper::body::Frame<Bytes>, std::io::Error>>> {
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    tokio::spawn(async move {
        let t0 = Instant::now();
        for _ in 0..len {
            if t0.elapsed() > Duration::from_secs(6) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
            if tx.send(Ok(hyper::body::Frame::data(Bytes::from_static(b" ")))).await.is_err() {
                break;
            }
        }
    });
    StreamBody::new(tokio_stream::wrappers::ReceiverStream::new(rx))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_trickled_body_with_a_valid_token_is_cut() {
    let mut config = Config::default();
    config.limits.body_read_timeout_ms = 800;
    let (secret, _) = tokens(&mut config, "trickle");
    let s = start(config).await;
    let auth = format!("Bearer {secret}");

    // HTTP/1.1, raw: the head with a valid token, then one byte every 200 ms of 1,000.
    let mut c = TcpStream::connect(s.http).await.unwrap();
    let head = format!(
        "POST /v1/fk HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n\
         Authorization: {auth}\r\nContent-Length: 1000\r\n\r\n"
    );
    c.write_all(head.as_bytes()).await.unwrap();
    let t0 = Instant::now();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    while t0.elapsed() < Duration::from_secs(6) {
        if c.write_all(b" ").await.is_err() {
            break;
        }
        match tokio::time::timeout(Duration::from_millis(200), c.read(&mut buf)).await {
            Ok(Ok(0)) | Ok(Err(_)) => break,
            Ok(Ok(n)) => got.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
    }
    let cut = t0.elapsed();
    let text = String::from_utf8_lossy(&got);
    assert!(text.starts_with("HTTP/1.1 408"), "HTTP/1.1: {text}");
    assert!(text.contains("limits.body_read_timeout_ms"), "{text}");
    assert!(cut >= Duration::from_millis(600) && cut < Duration::from_secs(3), "HTTP/1.1 cut after {cut:?}");

    // HTTP/2: the same through a streamed request body.
    let io = TcpStream::connect(s.http).await.unwrap();
    let req = hyper::Request::builder()
        .method("POST")
        .uri(format!("http://localhost:{}/v1/fk", s.http.port()))
        .header("content-type", "application/json")
        .header("authorization", &auth)
        .body(trickle(1000))
        .unwrap();
    let t0 = Instant::now();
    let r = send(io, true, req).await.unwrap();
    let cut = t0.elapsed();
    assert_eq!(r.status, 408, "HTTP/2: {}", r.text());
    assert!(cut >= Duration::from_millis(600) && cut < Duration::from_secs(3), "HTTP/2 cut after {cut:?}");

    // gRPC: a message whose prefix announces 1,000 bytes, trickled.
    let io = TcpStream::connect(s.grpc).await.unwrap();
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    tokio::spawn(async move {
        let mut prefix = vec![0u8];
        prefix.extend_from_slice(&1000u32.to_be_bytes());
        let _ = tx.send(Ok::<_, std::io::Error>(hyper::body::Frame::data(Bytes::from(prefix)))).await;
        for _ in 0..30 {
            tokio::time::sleep(Duration::from_millis(200)).await;
            if tx.send(Ok(hyper::body::Frame::data(Bytes::from_static(&[0u8])))).await.is_err() {
                break;
            }
        }
    });
    let req = hyper::Request::builder()
        .method("POST")
        .uri(format!("http://localhost:{}/hexaslide.v1.Hexaslide/ForwardKinematics", s.grpc.port()))
        .header("content-type", "application/grpc")
        .header("te", "trailers")
        .header("authorization", &auth)
        .body(StreamBody::new(tokio_stream::wrappers::ReceiverStream::new(rx)))
        .unwrap();
    let t0 = Instant::now();
    let (mut sender, conn) =
        hyper::client::conn::http2::handshake(TokioExecutor::new(), TokioIo::new(io)).await.unwrap();
    tokio::spawn(conn);
    let res = tokio::time::timeout(Duration::from_secs(6), sender.send_request(req))
        .await
        .expect("an answer")
        .unwrap();
    let mut code = res.headers().get("grpc-status").map(|v| v.to_str().unwrap().to_string());
    let mut message = res.headers().get("grpc-message").map(|v| v.to_str().unwrap().to_string());
    let collected =
        tokio::time::timeout(Duration::from_secs(6), res.into_body().collect()).await.expect("the end");
    if let Ok(c) = collected
        && let Some(t) = c.trailers()
    {
        code = code.or_else(|| t.get("grpc-status").map(|v| v.to_str().unwrap().to_string()));
        message = message.or_else(|| t.get("grpc-message").map(|v| v.to_str().unwrap().to_string()));
    }
    let cut = t0.elapsed();
    assert_eq!(code.as_deref(), Some("4"), "gRPC: DEADLINE_EXCEEDED, got {code:?} {message:?}");
    assert!(message.unwrap_or_default().contains("body_read_timeout_ms"));
    assert!(cut >= Duration::from_millis(600) && cut < Duration::from_secs(3), "gRPC cut after {cut:?}");

    // A prompt body with the token is still served.
    let io = TcpStream::connect(s.http).await.unwrap();
    let r = send(
        io,
        false,
        request("POST", "/v1/fk", &[("host", "localhost"), JSON, ("authorization", &auth)], FK),
    )
    .await
    .unwrap();
    assert_eq!(r.status, 200, "{}", r.text());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_http1_header_block_over_16_kib_is_431() {
    let s = start(Config::default()).await; // http2.max_header_list_size: 16,384
    let head = |extra: usize, end: bool| {
        let mut h = format!("GET /healthz HTTP/1.1\r\nHost: localhost\r\nX-Pad: {}\r\n", "a".repeat(extra));
        if end {
            h.push_str("Connection: close\r\n\r\n");
        }
        h.into_bytes()
    };
    // Well under the limit: served.
    let (t, _) =
        raw(TcpStream::connect(s.http).await.unwrap(), &head(15 << 10, true), Duration::from_secs(5)).await;
    assert!(t.starts_with("HTTP/1.1 200"), "15 KiB: {}", &t[..t.len().min(80)]);
    // Over it, complete or never finished: 431, and the connection closed at once.
    for end in [true, false] {
        let (t, took) =
            raw(TcpStream::connect(s.http).await.unwrap(), &head(17 << 10, end), Duration::from_secs(5))
                .await;
        assert!(t.starts_with("HTTP/1.1 431"), "17 KiB (finished: {end}): {}", &t[..t.len().min(80)]);
        assert!(took < Duration::from_secs(2), "answered after {took:?}");
    }
    // 64 KiB sent before reading: still 431 (the server does not buffer it all).
    let (t, _) =
        raw(TcpStream::connect(s.http).await.unwrap(), &head(64 << 10, true), Duration::from_secs(5)).await;
    assert!(t.starts_with("HTTP/1.1 431"), "64 KiB: {}", &t[..t.len().min(80)]);
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// Metrics
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_need_the_metrics_scope_and_the_open_listener_names_no_token() {
    let mut config = Config { metrics: Some("127.0.0.1:0".parse().unwrap()), ..Default::default() };
    let (compute, ops) = tokens(&mut config, "metrics");
    let s = start(config).await;
    let get = |path: &'static str, token: Option<String>, addr: SocketAddr| async move {
        let mut h = vec![("host", "localhost".to_string())];
        if let Some(t) = token {
            h.push(("authorization", format!("Bearer {t}")));
        }
        let h: Vec<(&str, &str)> = h.iter().map(|(k, v)| (*k, v.as_str())).collect();
        send(TcpStream::connect(addr).await.unwrap(), false, request("GET", path, &h, "")).await.unwrap()
    };
    // A counted request with the compute token, so its name is in the metrics.
    let r = get("/v1/robots", Some(compute.clone()), s.http).await;
    assert_eq!(r.status, 200);

    let r = get("/metrics", None, s.http).await;
    assert_eq!(r.status, 401, "{}", r.text());
    assert_eq!(r.header("content-type"), "application/problem+json");
    assert!(r.header("www-authenticate").starts_with("Bearer"));
    assert!(!r.text().contains("tok-"), "no token name in a refusal: {}", r.text());
    let r = get("/metrics", Some(compute.clone()), s.http).await;
    assert_eq!(r.status, 403, "{}", r.text());
    let r = get("/metrics", Some(ops.clone()), s.http).await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert!(r.text().contains(r#"token="tok-cell-7""#), "per-token counts with the scope");

    // The open listener: no token needed, no token named, the counts summed over tokens.
    let m = s.metrics.unwrap();
    let r = get("/metrics", None, m).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let text = r.text();
    assert!(text.contains("hexaslide_requests_total{"), "{text}");
    assert!(!text.contains("tok-") && !text.contains("token="), "{text}");
    for line in text.lines().filter(|l| l.starts_with("hexaslide_requests_total{")) {
        let series = line.rsplit_once(' ').unwrap().0;
        assert_eq!(
            text.lines()
                .filter(|l| l.starts_with(series)
                    && l.len() > series.len()
                    && l.as_bytes()[series.len()] == b' ')
                .count(),
            1,
            "{series} once"
        );
    }
    // ... and nothing else.
    assert_eq!(get("/v1/robots", Some(compute.clone()), m).await.status, 404);
    assert_eq!(get("/", None, m).await.status, 404);
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// The page and the tokenless mode
// ---------------------------------------------------------------------------------------------

const SMALL_PLAN: &str =
    r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.05,0,0.93,0,0,0]}],"sample_period":0.01}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_and_the_figures_cannot_be_framed() {
    let s = start(Config::default()).await;
    let mut answers = Vec::new();
    for path in ["/", "/app.js", "/app.css"] {
        let io = TcpStream::connect(s.http).await.unwrap();
        answers
            .push((path, send(io, false, request("GET", path, &[("host", "localhost")], "")).await.unwrap()));
    }
    let io = TcpStream::connect(s.http).await.unwrap();
    let svg = [("host", "localhost"), JSON, ("accept", "image/svg+xml")];
    answers.push((
        "/v1/plan (SVG)",
        send(io, false, request("POST", "/v1/plan", &svg, SMALL_PLAN)).await.unwrap(),
    ));
    for (path, r) in &answers {
        assert_eq!(r.status, 200, "{path}: {}", r.text());
        let csp = r.header("content-security-policy");
        let directives: Vec<&str> = csp.split(';').map(str::trim).collect();
        assert!(directives.contains(&"frame-ancestors 'none'"), "{path}: {csp}");
        assert!(directives.contains(&"default-src 'self'"), "{path}: {csp}");
        assert_eq!(r.header("x-frame-options"), "DENY", "{path}");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tokenless_mode_serves_loopback_hosts_and_json_bodies_only() {
    let s = start(Config { allowed_hosts: vec!["Planner".into()], ..Default::default() }).await;
    let call = |h2: bool, method: &'static str, host: &'static str, ctype: Option<&'static str>| async move {
        let io = TcpStream::connect(s.http).await.unwrap();
        let (uri, mut headers) = if h2 {
            (format!("http://{host}/v1/fk"), vec![])
        } else {
            ("/v1/fk".to_string(), vec![("host", host)])
        };
        if let Some(c) = ctype {
            headers.push(("content-type", c));
        }
        let body = if method == "POST" { FK } else { "" };
        send(io, h2, request(method, &uri, &headers, body)).await.unwrap()
    };
    for h2 in [false, true] {
        for host in ["localhost", "localhost:8080", "127.0.0.1:1", "[::1]:8080", "LOCALHOST", "planner:8080"]
        {
            let r = call(h2, "POST", host, Some("application/json")).await;
            assert_eq!(r.status, 200, "h2 {h2}, Host {host}: {}", r.text());
        }
        // DNS rebinding: a foreign name that resolves to 127.0.0.1.
        for host in ["evil.example", "evil.example:8080", "localhost.evil.example", "127.0.0.1.nip.io"] {
            let r = call(h2, "POST", host, Some("application/json")).await;
            assert_eq!(r.status, 421, "h2 {h2}, Host {host}: {}", r.text());
            assert_eq!(r.header("content-type"), "application/problem+json");
            let p: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
            assert_eq!(p["field"], "host", "{p}");
            assert!(p["detail"].as_str().unwrap().contains(host.split(':').next().unwrap()), "{p}");
        }
        // The content types a page of another origin can send without asking (CORS "simple"
        // requests), and none at all: refused, naming the header.
        for ctype in [
            Some("text/plain"),
            Some("application/x-www-form-urlencoded"),
            Some("multipart/form-data; boundary=x"),
            None,
        ] {
            let r = call(h2, "POST", "localhost", ctype).await;
            assert_eq!(r.status, 415, "h2 {h2}, {ctype:?}: {}", r.text());
            let p: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
            assert_eq!(p["field"], "content-type", "{p}");
            assert!(p["detail"].as_str().unwrap().contains("application/json"), "{p}");
        }
        let r = call(h2, "POST", "localhost", Some("Application/JSON; charset=utf-8")).await;
        assert_eq!(r.status, 200, "{}", r.text());
        // A POST to a route that takes none is the router's 405 whatever its content type
        // (as /openapi.json says: no POST there), and to no route a 404.
        for (path, status) in [("/", 405), ("/metrics", 405), ("/v1/robots/paper", 405), ("/nope", 404)] {
            let io = TcpStream::connect(s.http).await.unwrap();
            let (uri, h): (String, Vec<(&str, &str)>) = if h2 {
                (format!("http://localhost{path}"), vec![("content-type", "text/plain")])
            } else {
                (path.to_string(), vec![("host", "localhost"), ("content-type", "text/plain")])
            };
            let r = send(io, h2, request("POST", &uri, &h, "x")).await.unwrap();
            assert_eq!(r.status, status, "POST {path}: {}", r.text());
        }
        // Probes are served whatever the Host (a kubelet sends the pod's address).
        for path in ["/healthz", "/readyz"] {
            let io = TcpStream::connect(s.http).await.unwrap();
            let (uri, h): (String, Vec<(&str, &str)>) = if h2 {
                (format!("http://10.1.2.3:8080{path}"), vec![])
            } else {
                (path.to_string(), vec![("host", "10.1.2.3:8080")])
            };
            assert_eq!(send(io, h2, request("GET", &uri, &h, "")).await.unwrap().status, 200, "{path}");
        }
        // The page is not: a rebound name gets no page either.
        let io = TcpStream::connect(s.http).await.unwrap();
        let (uri, h): (String, Vec<(&str, &str)>) = if h2 {
            ("http://evil.example/".into(), vec![])
        } else {
            ("/".into(), vec![("host", "evil.example")])
        };
        assert_eq!(send(io, h2, request("GET", &uri, &h, "")).await.unwrap().status, 421);
    }
    // gRPC is not a browser's: served as before.
    let c = Client::connect(format!("http://{}", s.grpc)).await.unwrap();
    assert!(c.robots().await.unwrap().contains(&"paper".to_string()));
    s.stop().await;

    // With tokens, a valid token is what counts: any Host, any media type parsed as JSON.
    let mut config = Config::default();
    let (secret, _) = tokens(&mut config, "hosts");
    let s = start(config).await;
    let auth = format!("Bearer {secret}");
    let io = TcpStream::connect(s.http).await.unwrap();
    let h = [("host", "planner.internal"), ("content-type", "text/plain"), ("authorization", auth.as_str())];
    let r = send(io, false, request("POST", "/v1/fk", &h, FK)).await.unwrap();
    assert_eq!(r.status, 200, "{}", r.text());
    s.stop().await;
}

#[test]
fn the_readme_curls_send_json() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let posts: Vec<&str> =
        readme.lines().map(str::trim).filter(|l| l.starts_with("curl ") && l.contains(" -d ")).collect();
    assert!(posts.len() >= 10, "{} curl lines with a body", posts.len());
    for line in posts {
        assert!(
            line.contains("-H 'Content-Type: application/json'") || line.contains("--json"),
            "README: a POST without `Content-Type: application/json` is refused in tokenless mode: {line}"
        );
    }
}

#[test]
fn bad_limits_are_refused_naming_the_field() {
    let mut c = Config::default();
    c.limits.max_connections_per_address = 0;
    assert!(c.validate().unwrap_err().to_string().starts_with("limits.max_connections_per_address"));
    let mut c = Config::default();
    c.limits.body_read_timeout_ms = 0;
    assert!(c.validate().unwrap_err().to_string().starts_with("limits.body_read_timeout_ms"));
    let c = Config::from_toml_str("[auth]\nprotect_metrics = false\n").unwrap();
    let e = c.validate().unwrap_err().to_string();
    assert!(e.starts_with("auth.protect_metrics") && e.contains("metrics ="), "{e}");
    let c = Config { allowed_hosts: vec!["evil.example:80".into()], ..Default::default() };
    assert!(c.validate().unwrap_err().to_string().starts_with("allowed_hosts[0]"));
    let c = Config::from_toml_str("metrics = \"127.0.0.1:9464\"\nallowed_hosts = [\"planner\"]\n[limits]\nmax_connections_per_address = 3\nbody_read_timeout_ms = 5\n").unwrap();
    assert_eq!((c.limits.max_connections_per_address, c.limits.body_read_timeout_ms), (3, 5));
    assert_eq!(c.metrics, Some("127.0.0.1:9464".parse().unwrap()));
}
