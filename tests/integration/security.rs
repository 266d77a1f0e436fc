//! The service's protections (issue 11), end to end: the real server on 127.0.0.1:0, real
//! clients (hexaslide-client over gRPC, hyper and raw sockets over HTTP), certificates made
//! here with rcgen (a CA, server and client certificates, a second CA that nobody trusts).
//!
//! TLS on both listeners, mutual TLS refusals, certificate reload; tokens on every route and
//! gRPC method (missing, wrong, under-scoped, right); open health; rate limits; the
//! header-read timeout, the idle timeout and the connection cap; an over-limit body without
//! `Expect`; reflection v1 and v1alpha; the safe default; `hexaslide token`.

use std::collections::BTreeSet;
use std::io::{Read, Write};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use bytes::Bytes;
use hexaslide::service::auth::{Scope, Tokens, mint};
use hexaslide::service::{Config, Server};
use hexaslide_client::{Client, ClientConfig, Code, pb};
use http_body_util::{BodyExt, Full};
use rcgen::{BasicConstraints, CertificateParams, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair};
use tokio::io::{AsyncRead, AsyncWrite};

const HOME: [f64; 6] = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];
const EVALUATE: &str = r#"{"samples":[{"t":0,"pose":[0,0,0.930172230640337,0,0,0]}]}"#;
const FK: &str = r#"{"slider_position":[0.36,0.34,0.35,0.355,0.345,0.35]}"#;
const PLAN: &str =
    r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"sample_period":0.01}"#;

// ---------------------------------------------------------------------------------------------
// Certificates
// ---------------------------------------------------------------------------------------------

/// A certificate authority made for a test.
struct Ca {
    params: CertificateParams,
    key: KeyPair,
    pem: String,
}

impl Ca {
    fn new(name: &str) -> Self {
        let mut params = CertificateParams::new(Vec::<String>::new()).unwrap();
        params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        params.distinguished_name.push(rcgen::DnType::CommonName, name);
        let key = KeyPair::generate().unwrap();
        let pem = params.self_signed(&key).unwrap().pem();
        Self { params, key, pem }
    }

    /// (certificate PEM, key PEM) of a leaf for `localhost` and 127.0.0.1, for a server or a
    /// client.
    fn leaf(&self, name: &str, client: bool) -> (String, String) {
        let mut params =
            CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()]).unwrap();
        params.distinguished_name.push(rcgen::DnType::CommonName, name);
        params.extended_key_usages = vec![if client {
            ExtendedKeyUsagePurpose::ClientAuth
        } else {
            ExtendedKeyUsagePurpose::ServerAuth
        }];
        let key = KeyPair::generate().unwrap();
        let issuer = Issuer::from_params(&self.params, &self.key);
        (params.signed_by(&key, &issuer).unwrap().pem(), key.serialize_pem())
    }
}

/// A scratch directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hexaslide-security-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes a server certificate of `ca` into `dir` and sets `[tls]` to it.
fn tls_config(config: &mut Config, dir: &Path, ca: &Ca) {
    let (cert, key) = ca.leaf("hexaslide test server", false);
    std::fs::write(dir.join("server.pem"), cert).unwrap();
    std::fs::write(dir.join("server.key"), key).unwrap();
    config.tls.cert = Some(dir.join("server.pem"));
    config.tls.key = Some(dir.join("server.key"));
}

// ---------------------------------------------------------------------------------------------
// Server and clients
// ---------------------------------------------------------------------------------------------

use super::service::start;

/// TLS client settings: the CA to trust, and a client certificate.
#[derive(Clone, Default)]
struct TlsClient {
    ca: Option<String>,
    identity: Option<(String, String)>,
}

fn rustls_client(t: &TlsClient, alpn: &[&[u8]]) -> Arc<rustls::ClientConfig> {
    use rustls::pki_types::pem::PemObject;
    let mut roots = rustls::RootCertStore::empty();
    for c in rustls::pki_types::CertificateDer::pem_slice_iter(t.ca.as_deref().unwrap().as_bytes()) {
        roots.add(c.unwrap()).unwrap();
    }
    let b = rustls::ClientConfig::builder_with_provider(hexaslide::service::tls::provider())
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots);
    let mut c = match &t.identity {
        Some((cert, key)) => b
            .with_client_auth_cert(
                rustls::pki_types::CertificateDer::pem_slice_iter(cert.as_bytes())
                    .map(Result::unwrap)
                    .collect(),
                rustls::pki_types::PrivateKeyDer::from_pem_slice(key.as_bytes()).unwrap(),
            )
            .unwrap(),
        None => b.with_no_client_auth(),
    };
    c.alpn_protocols = alpn.iter().map(|p| p.to_vec()).collect();
    Arc::new(c)
}

#[derive(Debug)]
struct Reply {
    status: u16,
    headers: hyper::HeaderMap,
    body: Vec<u8>,
}

impl Reply {
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
    fn header(&self, name: &str) -> &str {
        self.headers.get(name).and_then(|v| v.to_str().ok()).unwrap_or("")
    }
}

async fn exchange<IO>(io: IO, req: hyper::Request<Full<Bytes>>) -> Result<Reply, String>
where
    IO: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    let (mut sender, conn) = hyper::client::conn::http1::handshake(hyper_util::rt::TokioIo::new(io))
        .await
        .map_err(|e| format!("handshake: {e}"))?;
    tokio::spawn(conn);
    let res = sender.send_request(req).await.map_err(|e| format!("request: {e:?}"))?;
    let status = res.status().as_u16();
    let headers = res.headers().clone();
    let body = res.into_body().collect().await.map_err(|e| format!("body: {e}"))?.to_bytes().to_vec();
    Ok(Reply { status, headers, body })
}

/// One HTTP/1.1 request on a new connection, over TLS when `tls` is given, with an
/// `Authorization: Bearer` header when `token` is.
async fn http(
    addr: SocketAddr,
    tls: Option<&TlsClient>,
    token: Option<&str>,
    method: &str,
    path: &str,
    body: &str,
) -> Result<Reply, String> {
    let mut b = hyper::Request::builder()
        .method(method)
        .uri(path)
        .header("host", "localhost")
        .header("content-type", "application/json");
    if let Some(t) = token {
        b = b.header("authorization", format!("Bearer {t}"));
    }
    let req = b.body(Full::new(Bytes::from(body.to_string()))).unwrap();
    let tcp = tokio::net::TcpStream::connect(addr).await.map_err(|e| format!("connect: {e}"))?;
    match tls {
        None => exchange(tcp, req).await,
        Some(t) => {
            let connector = tokio_rustls::TlsConnector::from(rustls_client(t, &[b"http/1.1"]));
            let name = rustls::pki_types::ServerName::try_from("localhost").unwrap();
            let stream = connector.connect(name, tcp).await.map_err(|e| format!("TLS: {e}"))?;
            exchange(stream, req).await
        }
    }
}

async fn client(addr: SocketAddr, tls: Option<&TlsClient>, token: Option<&str>) -> Result<Client, String> {
    let mut config = ClientConfig { token: token.map(str::to_string), ..Default::default() };
    let url = match tls {
        None => format!("http://{addr}"),
        Some(t) => {
            config.ca_pem = t.ca.clone().map(String::into_bytes);
            config.identity_pem = t.identity.clone().map(|(c, k)| (c.into_bytes(), k.into_bytes()));
            config.domain = Some("localhost".into());
            format!("https://{addr}")
        }
    };
    Client::connect_with(url, &config).await.map_err(|e| e.to_string())
}

fn evaluate_request() -> pb::EvaluateRequest {
    pb::EvaluateRequest { samples: vec![hexaslide_client::sample(0.0, HOME)], ..Default::default() }
}

fn plan_request() -> pb::PlanRequest {
    let wp = |x: f64| pb::Waypoint { pose: vec![x, 0.0, 0.93, 0.0, 0.0, 0.0], ..Default::default() };
    pb::PlanRequest { waypoints: vec![wp(0.0), wp(0.01)], sample_period: Some(0.01), ..Default::default() }
}

/// Every gRPC method of `hexaslide.v1.Hexaslide`, called once; the code it ended with.
async fn call_every_method(c: &Client) -> Vec<(&'static str, Code)> {
    let code = |r: Result<(), hexaslide_client::Status>| r.map_or_else(|s| s.code(), |()| Code::Ok);
    let fk =
        pb::FkRequest { slider_position: vec![0.36, 0.34, 0.35, 0.355, 0.345, 0.35], ..Default::default() };
    vec![
        ("ListRobots", code(c.robots().await.map(|_| ()))),
        ("GetRobot", code(c.get_robot("paper").await.map(|_| ()))),
        ("Evaluate", code(c.evaluate(evaluate_request()).await.map(|_| ()))),
        ("ForwardKinematics", code(c.fk(fk).await.map(|_| ()))),
        ("Plan", code(c.plan(plan_request()).await.map(|_| ()))),
        (
            "PlanStream",
            code(match c.plan_stream(plan_request()).await {
                Ok(s) => hexaslide_client::collect_plan(s).await.map(|_| ()),
                Err(e) => Err(e),
            }),
        ),
        (
            "TranslateGcode",
            code(
                c.translate_gcode(pb::TranslateGcodeRequest {
                    gcode: "G21 G0 X1\nM2".into(),
                    ..Default::default()
                })
                .await
                .map(|_| ()),
            ),
        ),
        ("Calibrate", code(c.calibrate(crate::calibration_service::nominal_request(10)).await.map(|_| ()))),
        (
            "CalibrationPoses",
            code(
                c.calibration_poses(pb::CalibrationPosesRequest {
                    count: 3,
                    candidates: Some(10),
                    ..Default::default()
                })
                .await
                .map(|_| ()),
            ),
        ),
    ]
}

async fn grpc_health(channel: tonic::transport::Channel) -> Result<i32, tonic::Status> {
    let mut h = tonic_health::pb::health_client::HealthClient::new(channel);
    Ok(h.check(tonic_health::pb::HealthCheckRequest { service: String::new() }).await?.into_inner().status)
}

// ---------------------------------------------------------------------------------------------
// TLS
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_handshake_and_calls_on_both_listeners() {
    let dir = scratch("tls");
    let ca = Ca::new("test CA");
    let mut config = Config::default();
    tls_config(&mut config, &dir, &ca);
    let s = start(config).await;
    let tls = TlsClient { ca: Some(ca.pem.clone()), identity: None };

    // gRPC over TLS: a computation and health.
    let c = client(s.grpc, Some(&tls), None).await.expect("TLS connect");
    let answer = c.evaluate(evaluate_request()).await.expect("Evaluate over TLS");
    assert_eq!(answer.samples.len(), 1);
    assert_eq!(c.robots().await.unwrap(), vec!["paper".to_string()]);
    // HTTP/1.1 over TLS.
    let r = http(s.http, Some(&tls), None, "POST", "/v1/evaluate", EVALUATE).await.unwrap();
    assert_eq!(r.status, 200, "{}", r.text());
    assert!(r.text().contains("\"force\""));
    assert_eq!(http(s.http, Some(&tls), None, "GET", "/readyz", "").await.unwrap().status, 200);
    // HTTP/2 over TLS by ALPN on the HTTP listener.
    {
        let tcp = tokio::net::TcpStream::connect(s.http).await.unwrap();
        let connector = tokio_rustls::TlsConnector::from(rustls_client(&tls, &[b"h2"]));
        let stream = connector
            .connect(rustls::pki_types::ServerName::try_from("localhost").unwrap(), tcp)
            .await
            .unwrap();
        assert_eq!(stream.get_ref().1.alpn_protocol(), Some(&b"h2"[..]));
        let (mut sender, conn) = hyper::client::conn::http2::handshake(
            hyper_util::rt::TokioExecutor::new(),
            hyper_util::rt::TokioIo::new(stream),
        )
        .await
        .unwrap();
        tokio::spawn(conn);
        let req = hyper::Request::get("https://localhost/v1/robots").body(Full::new(Bytes::new())).unwrap();
        let res = sender.send_request(req).await.unwrap();
        assert_eq!(res.status(), 200);
    }
    // A cleartext client on a TLS listener gets no answer.
    assert!(http(s.http, None, None, "GET", "/healthz", "").await.is_err());
    assert!(
        client(s.grpc, None, None).await.map(|_| ()).is_err() || {
            let c = client(s.grpc, None, None).await.unwrap();
            c.robots().await.is_err()
        }
    );
    // A client that does not trust the server's CA is refused at the handshake.
    let stranger = TlsClient { ca: Some(Ca::new("other CA").pem), identity: None };
    assert!(http(s.http, Some(&stranger), None, "GET", "/healthz", "").await.unwrap_err().contains("TLS"));

    // `hexaslide healthcheck` over TLS, both listeners.
    std::fs::write(dir.join("ca.pem"), &ca.pem).unwrap();
    let bin = env!("CARGO_BIN_EXE_hexaslide");
    let (g, h, ca_file) = (format!("https://{}", s.grpc), format!("https://{}", s.http), dir.join("ca.pem"));
    let codes = tokio::task::spawn_blocking(move || {
        let run = |args: &[&str]| {
            let out = std::process::Command::new(bin).args(args).output().unwrap();
            (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
        };
        let ca = ca_file.to_str().unwrap();
        [
            run(&["healthcheck", "--grpc", &g, "--ca", ca, "--server-name", "localhost"]),
            run(&["healthcheck", "--http", &h, "--ca", ca]),
            run(&["healthcheck", "--http", &h]),
        ]
    })
    .await
    .unwrap();
    assert_eq!(codes[0].0, Some(0), "gRPC healthcheck: {}", codes[0].1);
    assert_eq!(codes[1].0, Some(0), "HTTP healthcheck: {}", codes[1].1);
    assert_eq!(codes[2].0, Some(1), "https without --ca is unhealthy: {}", codes[2].1);
    assert!(codes[2].1.contains("--ca"), "{}", codes[2].1);
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutual_tls_refuses_clients_without_a_certificate_of_the_client_ca() {
    let dir = scratch("mtls");
    let ca = Ca::new("test CA");
    let clients_ca = Ca::new("clients CA");
    let other_ca = Ca::new("another CA");
    let mut config = Config::default();
    tls_config(&mut config, &dir, &ca);
    std::fs::write(dir.join("clients.pem"), &clients_ca.pem).unwrap();
    config.tls.client_ca = Some(dir.join("clients.pem"));
    let s = start(config).await;

    let good = TlsClient { ca: Some(ca.pem.clone()), identity: Some(clients_ca.leaf("cell 3", true)) };
    let none = TlsClient { ca: Some(ca.pem.clone()), identity: None };
    let foreign = TlsClient { ca: Some(ca.pem.clone()), identity: Some(other_ca.leaf("intruder", true)) };

    // A certificate signed by the client CA: both listeners answer.
    let c = client(s.grpc, Some(&good), None).await.expect("mTLS connect");
    assert!(c.evaluate(evaluate_request()).await.is_ok());
    assert_eq!(http(s.http, Some(&good), None, "GET", "/v1/robots", "").await.unwrap().status, 200);

    // No certificate, or one of another CA: refused at the handshake (with TLS 1.3 the client
    // learns it on its first read), so no call succeeds on either listener.
    for (what, t) in [("no client certificate", &none), ("a certificate of another CA", &foreign)] {
        let h = http(s.http, Some(t), None, "GET", "/healthz", "").await;
        assert!(h.is_err(), "HTTP with {what} was answered: {}", h.map(|r| r.status).unwrap());
        let g = match client(s.grpc, Some(t), None).await {
            Err(e) => Err(e),
            Ok(c) => c.robots().await.map_err(|e| e.to_string()),
        };
        assert!(g.is_err(), "gRPC with {what} was answered");
    }
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn certificates_are_reloaded_when_the_files_change() {
    let dir = scratch("reload");
    let first = Ca::new("first CA");
    let second = Ca::new("second CA");
    let mut config = Config { reload_interval_ms: 100, ..Default::default() };
    tls_config(&mut config, &dir, &first);
    let s = start(config).await;
    let trust_first = TlsClient { ca: Some(first.pem.clone()), identity: None };
    let trust_second = TlsClient { ca: Some(second.pem.clone()), identity: None };
    assert_eq!(http(s.http, Some(&trust_first), None, "GET", "/healthz", "").await.unwrap().status, 200);
    assert!(http(s.http, Some(&trust_second), None, "GET", "/healthz", "").await.is_err());
    // An open gRPC connection, made with the first certificate.
    let open = client(s.grpc, Some(&trust_first), None).await.unwrap();

    // A broken key is refused and the old pair stays.
    std::fs::write(dir.join("server.key"), "not a key").unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert_eq!(http(s.http, Some(&trust_first), None, "GET", "/healthz", "").await.unwrap().status, 200);

    // The second CA's pair: new connections on both listeners present it.
    let (cert, key) = second.leaf("renewed server", false);
    std::fs::write(dir.join("server.pem"), cert).unwrap();
    std::fs::write(dir.join("server.key"), key).unwrap();
    let t0 = Instant::now();
    loop {
        if http(s.http, Some(&trust_second), None, "GET", "/healthz", "").await.is_ok() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(5), "the new certificate is not served after 5 s");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(http(s.http, Some(&trust_first), None, "GET", "/healthz", "").await.is_err());
    let c = client(s.grpc, Some(&trust_second), None).await.expect("gRPC with the new certificate");
    assert!(c.robots().await.is_ok());
    // The connection made before the reload keeps working.
    assert!(open.robots().await.is_ok());
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------------
// Tokens
// ---------------------------------------------------------------------------------------------

/// Tokens "robots" (scope robots), "compute" (compute), "all" (robots, compute, metrics),
/// written to a token file; the secrets by name.
fn tokens_file(dir: &Path) -> (PathBuf, std::collections::HashMap<&'static str, String>) {
    let mut text = String::new();
    let mut secrets = std::collections::HashMap::new();
    for (name, scopes) in [
        ("robots", vec![Scope::Robots]),
        ("compute", vec![Scope::Compute]),
        ("all", vec![Scope::Robots, Scope::Compute, Scope::Metrics]),
    ] {
        let (secret, entry) = mint(name, &scopes).unwrap();
        text.push_str(&entry);
        secrets.insert(name, secret);
    }
    let path = dir.join("tokens.toml");
    std::fs::write(&path, text).unwrap();
    (path, secrets)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tokens_on_every_route_and_method() {
    let dir = scratch("tokens");
    let (path, secrets) = tokens_file(&dir);
    let mut config = Config::default();
    config.auth.tokens_file = Some(path);
    let s = start(config).await;
    let wrong = "hxs_this-is-not-a-token-of-this-server-0000000";
    let doc = http(s.http, None, Some(&secrets["robots"]), "GET", "/openapi.json", "").await.unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&doc.body).unwrap();
    assert_eq!(doc["components"]["securitySchemes"]["bearer"]["scheme"], "bearer", "{}", doc["components"]);

    // HTTP: every route of ROUTES, with the token it needs and the body it takes.
    let calibrate = crate::calibration_service::nominal_body(10);
    for (method, template) in hexaslide::service::http::ROUTES {
        let path = template.replace("{name}", "paper");
        let body = match *template {
            "/v1/evaluate" => EVALUATE,
            "/v1/fk" => FK,
            "/v1/plan" => PLAN,
            "/v1/gcode/translate" => r#"{"gcode":"G21 G0 X1\nM2"}"#,
            "/v1/capacity" => "{}",
            "/v1/calibrate" => calibrate.as_str(),
            "/v1/calibration/poses" => r#"{"count":3,"candidates":10}"#,
            "/v1/workspace" => {
                r#"{"grid":{"x":{"min":0,"max":0.1,"step":0.1},"y":{"min":0,"max":0.1,"step":0.1}}}"#
            }
            _ => "",
        };
        let (right, under): (Option<&str>, Option<&str>) = match *template {
            "/healthz" | "/readyz" | "/" | "/app.js" | "/app.css" => (None, None),
            "/openapi.json" => (Some("robots"), None),
            "/metrics" => (Some("all"), Some("compute")),
            t if t.starts_with("/v1/robots") => (Some("robots"), Some("compute")),
            _ => (Some("compute"), Some("robots")),
        };
        let call = |token: Option<String>| {
            let path = path.clone();
            async move { http(s.http, None, token.as_deref(), method, &path, body).await.unwrap() }
        };
        // The served document states what this loop finds (issue 26): open routes without
        // security, the others bearer with the scope whose token is let through.
        let op = &doc["paths"][*template][method.to_ascii_lowercase()];
        let documented = |status: &str| op["responses"].get(status).is_some();
        match right {
            None => {
                assert_eq!(op["security"], serde_json::json!([]), "{method} {template} is open: {op}");
                assert!(op.get("x-hexaslide-scope").is_none() && !documented("401"), "{template}: {op}");
            }
            Some(right) => {
                let scope = match *template {
                    "/openapi.json" => "any",
                    "/metrics" => "metrics",
                    _ => right,
                };
                assert_eq!(op["security"], serde_json::json!([{ "bearer": [] }]), "{template}: {op}");
                assert_eq!(op["x-hexaslide-scope"], scope, "{method} {template}");
                assert!(documented("401"), "{template}: {op}");
                assert_eq!(documented("403"), under.is_some(), "{template}: {op}");
            }
        }
        let Some(right) = right else {
            let r = call(None).await;
            assert_eq!(r.status, 200, "{method} {template} is open: {}", r.text());
            continue;
        };
        let what = format!("{method} {template}");
        let missing = call(None).await;
        assert_eq!(missing.status, 401, "{what} without a token: {}", missing.text());
        assert_eq!(missing.header("www-authenticate"), "Bearer realm=\"hexaslide\"", "{what}");
        assert_eq!(missing.header("content-type"), "application/problem+json", "{what}");
        let p: serde_json::Value = serde_json::from_slice(&missing.body).unwrap();
        assert_eq!(
            (p["type"].as_str(), p["field"].as_str()),
            (Some("urn:hexaslide:problem:unauthenticated"), Some("authorization")),
            "{what}"
        );
        let bad = call(Some(wrong.into())).await;
        assert_eq!(bad.status, 401, "{what} with a wrong token");
        assert!(bad.header("www-authenticate").contains("error=\"invalid_token\""), "{what}");
        assert!(!bad.text().contains(wrong), "the secret is never echoed: {}", bad.text());
        if let Some(under) = under {
            let r = call(Some(secrets[under].clone())).await;
            assert_eq!(r.status, 403, "{what} with the {under:?} token: {}", r.text());
            assert!(r.header("www-authenticate").contains("error=\"insufficient_scope\""), "{what}");
            assert!(r.text().contains(under) && !r.text().contains(&secrets[under]), "{}", r.text());
        }
        let ok = call(Some(secrets[right].clone())).await;
        assert_eq!(ok.status, 200, "{what} with the {right:?} token: {}", ok.text());
        let all = call(Some(secrets["all"].clone())).await;
        assert_eq!(all.status, 200, "{what} with the \"all\" token");
    }
    // A path that does not exist needs a token too (then 404).
    assert_eq!(http(s.http, None, None, "GET", "/nope", "").await.unwrap().status, 401);
    assert_eq!(http(s.http, None, Some(&secrets["robots"]), "GET", "/nope", "").await.unwrap().status, 404);

    // gRPC: every method, with no token, a wrong one, the other scope, the right scope.
    let expect =
        |method: &str| if matches!(method, "ListRobots" | "GetRobot") { "robots" } else { "compute" };
    let anonymous = call_every_method(&client(s.grpc, None, None).await.unwrap()).await;
    let wrong_token = call_every_method(&client(s.grpc, None, Some(wrong)).await.unwrap()).await;
    let robots = call_every_method(&client(s.grpc, None, Some(&secrets["robots"])).await.unwrap()).await;
    let compute = call_every_method(&client(s.grpc, None, Some(&secrets["compute"])).await.unwrap()).await;
    let all = call_every_method(&client(s.grpc, None, Some(&secrets["all"])).await.unwrap()).await;
    assert_eq!(anonymous.len(), 9);
    for i in 0..anonymous.len() {
        let m = anonymous[i].0;
        assert_eq!(anonymous[i].1, Code::Unauthenticated, "{m} without a token");
        assert_eq!(wrong_token[i].1, Code::Unauthenticated, "{m} with a wrong token");
        let (right, under) = if expect(m) == "robots" { (&robots, &compute) } else { (&compute, &robots) };
        assert_eq!(under[i].1, Code::PermissionDenied, "{m} with the other scope");
        assert_eq!(right[i].1, Code::Ok, "{m} with its scope");
        assert_eq!(all[i].1, Code::Ok, "{m} with every scope");
    }
    let st = client(s.grpc, None, None).await.unwrap().robots().await.unwrap_err();
    assert!(st.message().starts_with("authorization: missing"), "{}", st.message());

    // Health stays open on both listeners; so does reflection's absence of secrets...
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{}", s.grpc))
        .unwrap()
        .connect()
        .await
        .unwrap();
    assert_eq!(grpc_health(channel).await.unwrap(), 1, "gRPC health SERVING without a token");
    // ... and the metrics (a token with the scope metrics) name the tokens, never a secret.
    let m = http(s.http, None, Some(&secrets["all"]), "GET", "/metrics", "").await.unwrap().text();
    assert!(m.contains(r#"token="compute""#) && m.contains(r#"token="robots""#), "{m}");
    for secret in secrets.values() {
        assert!(!m.contains(secret.as_str()));
    }
    s.stop().await;

    // With tokens, /metrics needs the scope metrics (`[auth] protect_metrics = true` is the
    // same, kept so older files load).
    let mut config = Config::default();
    config.auth.tokens_file = Some(dir.join("tokens.toml"));
    config.auth.protect_metrics = Some(true);
    let s = start(config).await;
    assert_eq!(http(s.http, None, None, "GET", "/metrics", "").await.unwrap().status, 401);
    assert_eq!(
        http(s.http, None, Some(&secrets["compute"]), "GET", "/metrics", "").await.unwrap().status,
        403
    );
    assert_eq!(http(s.http, None, Some(&secrets["all"]), "GET", "/metrics", "").await.unwrap().status, 200);
    assert_eq!(http(s.http, None, None, "GET", "/healthz", "").await.unwrap().status, 200);
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_token_file_is_reloaded() {
    let dir = scratch("token-reload");
    let (path, secrets) = tokens_file(&dir);
    let mut config = Config::default();
    config.auth.tokens_file = Some(path.clone());
    config.reload_interval_ms = 100;
    let s = start(config).await;
    let status = |t: String| async move {
        http(s.http, None, Some(&t), "GET", "/v1/robots", "").await.unwrap().status
    };
    assert_eq!(status(secrets["robots"].clone()).await, 200);
    let (new_secret, entry) = mint("newcomer", &[Scope::Robots]).unwrap();
    std::fs::write(&path, entry).unwrap();
    let t0 = Instant::now();
    while status(new_secret.clone()).await != 200 {
        assert!(t0.elapsed() < Duration::from_secs(5), "the new token file is not in use after 5 s");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(status(secrets["robots"].clone()).await, 401, "a token removed from the file is refused");
    // A broken file keeps the tokens in use.
    std::fs::write(&path, "[[tokens]]\nname = 1\n").unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert_eq!(status(new_secret.clone()).await, 200);
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------------
// Rate limits
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn over_the_burst_is_429_or_resource_exhausted_with_a_retry_time() {
    // Per client address (no tokens): a bucket of 3, refilled at 0.5 per second.
    let mut config = Config::default();
    config.limits.rate_per_s = 0.5;
    config.limits.burst = 3;
    let s = start(config).await;
    for i in 0..3 {
        let r = http(s.http, None, None, "GET", "/v1/robots", "").await.unwrap();
        assert_eq!(r.status, 200, "request {i} is within the burst");
    }
    let r = http(s.http, None, None, "GET", "/v1/robots", "").await.unwrap();
    assert_eq!(r.status, 429, "{}", r.text());
    let retry: u64 = r.header("retry-after").parse().expect("a Retry-After in seconds");
    assert!((1..=2).contains(&retry), "Retry-After {retry}");
    assert!(r.text().contains("urn:hexaslide:problem:rate-limited"), "{}", r.text());
    // Health is not counted.
    assert_eq!(http(s.http, None, None, "GET", "/healthz", "").await.unwrap().status, 200);
    // gRPC shares the client's bucket: RESOURCE_EXHAUSTED with a google.rpc.RetryInfo.
    let c = client(s.grpc, None, None).await.unwrap();
    let st = c.robots().await.unwrap_err();
    assert_eq!(st.code(), Code::ResourceExhausted, "{st:?}");
    use tonic_types::StatusExt;
    let delay = st.get_details_retry_info().and_then(|r| r.retry_delay).expect("a RetryInfo");
    assert!(delay > Duration::ZERO && delay <= Duration::from_secs(2), "{delay:?}");
    s.stop().await;

    // Per token: each token has its own bucket.
    let dir = scratch("rate");
    let (path, secrets) = tokens_file(&dir);
    let mut config = Config::default();
    config.auth.tokens_file = Some(path);
    config.limits.rate_per_s = 0.5;
    config.limits.burst = 2;
    let s = start(config).await;
    let get = |t: &str| {
        let t = t.to_string();
        async move { http(s.http, None, Some(&t), "GET", "/v1/robots", "").await.unwrap().status }
    };
    assert_eq!((get(&secrets["robots"]).await, get(&secrets["robots"]).await), (200, 200));
    assert_eq!(get(&secrets["robots"]).await, 429);
    assert_eq!(get(&secrets["all"]).await, 200, "another token is not limited by the first");
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------------
// Slow and abusive clients
// ---------------------------------------------------------------------------------------------

/// Reads until EOF or an error; the time it took.
fn read_to_close(s: &mut std::net::TcpStream, limit: Duration) -> (Duration, Vec<u8>) {
    let t0 = Instant::now();
    s.set_read_timeout(Some(limit)).unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => return (t0.elapsed(), got),
            Ok(n) => got.extend_from_slice(&buf[..n]),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_trickling_client_is_disconnected_after_the_header_timeout() {
    let mut config = Config::default();
    config.limits.header_read_timeout_ms = 600;
    let s = start(config).await;
    let addr = s.http;
    let (elapsed, lines_sent) = tokio::task::spawn_blocking(move || {
        let mut c = std::net::TcpStream::connect(addr).unwrap();
        c.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n").unwrap();
        let t0 = Instant::now();
        let mut sent = 0;
        // One header line every 100 ms, for at most 5 s: the server must hang up long before.
        while t0.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(100));
            if c.write_all(format!("X-Trickle-{sent}: 1\r\n").as_bytes()).is_err() {
                break;
            }
            sent += 1;
            c.set_nonblocking(true).unwrap();
            let mut b = [0u8; 64];
            let closed = matches!(c.read(&mut b), Ok(0));
            c.set_nonblocking(false).unwrap();
            if closed {
                break;
            }
        }
        (t0.elapsed(), sent)
    })
    .await
    .unwrap();
    assert!(
        elapsed >= Duration::from_millis(400) && elapsed < Duration::from_secs(3),
        "disconnected after {elapsed:?} ({lines_sent} header lines)"
    );
    // A prompt client on the same server is served.
    assert_eq!(http(s.http, None, None, "GET", "/healthz", "").await.unwrap().status, 200);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_connections_are_closed_and_the_connection_cap_holds() {
    let mut config = Config::default();
    config.limits.idle_timeout_ms = 300;
    config.limits.max_connections = 2;
    let s = start(config).await;
    let addr = s.http;
    tokio::task::spawn_blocking(move || {
        // A keep-alive connection, answered, then idle: closed after about 300 ms.
        let mut a = std::net::TcpStream::connect(addr).unwrap();
        a.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
        let mut buf = [0u8; 1024];
        let n = a.read(&mut buf).unwrap();
        assert!(String::from_utf8_lossy(&buf[..n]).starts_with("HTTP/1.1 200"));
        let (idle, _) = read_to_close(&mut a, Duration::from_secs(5));
        assert!(idle >= Duration::from_millis(200) && idle < Duration::from_secs(3), "idle for {idle:?}");

        // The cap: two connections open, a third is closed at once; once one goes, a new
        // one is served.
        let mut one = std::net::TcpStream::connect(addr).unwrap();
        let _two = std::net::TcpStream::connect(addr).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        let mut three = std::net::TcpStream::connect(addr).unwrap();
        let (closed_after, got) = read_to_close(&mut three, Duration::from_secs(5));
        assert!(
            got.is_empty() && closed_after < Duration::from_millis(250),
            "third connection: {closed_after:?}"
        );
        one.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").unwrap();
        let (_, answer) = read_to_close(&mut one, Duration::from_secs(5));
        assert!(String::from_utf8_lossy(&answer).starts_with("HTTP/1.1 200"));
    })
    .await
    .unwrap();
    // The idle ones are gone by now: new connections are served.
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(http(s.http, None, None, "GET", "/healthz", "").await.unwrap().status, 200);
    s.stop().await;
}

/// Sends a request head and a body the way Python's urllib does (everything written before
/// anything is read, no `Expect: 100-continue`), then reads the answer.
fn send_like_urllib(
    addr: SocketAddr,
    head: &str,
    body_len: usize,
    chunked: bool,
) -> (String, Result<(), String>) {
    let mut c = std::net::TcpStream::connect(addr).unwrap();
    c.set_write_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut sent = c.write_all(head.as_bytes()).map_err(|e| e.to_string());
    let block = vec![b'x'; 1 << 20];
    let mut left = body_len;
    while left > 0 && sent.is_ok() {
        let n = left.min(block.len());
        sent = if chunked {
            c.write_all(format!("{n:x}\r\n").as_bytes())
                .and_then(|()| c.write_all(&block[..n]))
                .and_then(|()| c.write_all(b"\r\n"))
        } else {
            c.write_all(&block[..n])
        }
        .map_err(|e| e.to_string());
        left -= n;
    }
    if chunked && sent.is_ok() {
        sent = c.write_all(b"0\r\n\r\n").map_err(|e| e.to_string());
    }
    let (_, answer) = read_to_close(&mut c, Duration::from_secs(20));
    (String::from_utf8_lossy(&answer).into_owned(), sent)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_64_mib_body_without_expect_gets_a_readable_413() {
    let s = start(Config::default()).await; // limits.body_bytes: 16 MiB
    let addr = s.http;
    let len = 64 << 20;
    let (answer, sent) = tokio::task::spawn_blocking(move || {
        let head = format!(
            "POST /v1/evaluate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n\
             Content-Length: {len}\r\nUser-Agent: Python-urllib/3.11\r\nConnection: close\r\n\r\n"
        );
        send_like_urllib(addr, &head, len, false)
    })
    .await
    .unwrap();
    assert!(sent.is_ok(), "the whole 64 MiB body was taken: {sent:?}");
    assert!(answer.starts_with("HTTP/1.1 413"), "answer: {:.300}", answer);
    assert!(
        answer.contains("application/problem+json") && answer.contains("exceeds the limit of 16777216 bytes"),
        "{answer:.600}"
    );

    // Without a length (chunked), the limit is found while reading: the same answer.
    let (answer, sent) = tokio::task::spawn_blocking(move || {
        let head = "POST /v1/plan HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n\
                    Transfer-Encoding: chunked\r\n\r\n";
        send_like_urllib(addr, head, 24 << 20, true)
    })
    .await
    .unwrap();
    assert!(sent.is_ok(), "{sent:?}");
    assert!(answer.starts_with("HTTP/1.1 413"), "answer: {:.300}", answer);
    // A body within the limit on a fresh connection is still served.
    assert_eq!(http(s.http, None, None, "POST", "/v1/evaluate", EVALUATE).await.unwrap().status, 200);
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// Reflection, the safe default, `hexaslide token`
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reflection_v1_and_v1alpha_list_the_services() {
    let s = start(Config::default()).await;
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{}", s.grpc))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let want = ["hexaslide.v1.Hexaslide", "grpc.health.v1.Health"];

    use tonic_reflection::pb::v1;
    let req = v1::ServerReflectionRequest {
        host: String::new(),
        message_request: Some(v1::server_reflection_request::MessageRequest::ListServices(String::new())),
    };
    let mut c = v1::server_reflection_client::ServerReflectionClient::new(channel.clone());
    let answer =
        c.server_reflection_info(tokio_stream::iter(vec![req])).await.unwrap().into_inner().message().await;
    let Some(v1::server_reflection_response::MessageResponse::ListServicesResponse(list)) =
        answer.unwrap().unwrap().message_response
    else {
        panic!("v1: not a service list")
    };
    let names: BTreeSet<String> = list.service.into_iter().map(|s| s.name).collect();
    for w in want.iter().chain(&["grpc.reflection.v1.ServerReflection"]) {
        assert!(names.contains(*w), "v1 lists {names:?}, not {w}");
    }

    use tonic_reflection::pb::v1alpha;
    let req = v1alpha::ServerReflectionRequest {
        host: String::new(),
        message_request: Some(
            v1alpha::server_reflection_request::MessageRequest::ListServices(String::new()),
        ),
    };
    let mut c = v1alpha::server_reflection_client::ServerReflectionClient::new(channel);
    let answer =
        c.server_reflection_info(tokio_stream::iter(vec![req])).await.unwrap().into_inner().message().await;
    let Some(v1alpha::server_reflection_response::MessageResponse::ListServicesResponse(list)) =
        answer.unwrap().unwrap().message_response
    else {
        panic!("v1alpha: not a service list")
    };
    let names: BTreeSet<String> = list.service.into_iter().map(|s| s.name).collect();
    for w in want {
        assert!(names.contains(w), "v1alpha lists {names:?}, not {w}");
    }
    s.stop().await;
}

#[test]
fn a_public_address_needs_tls_and_tokens_or_insecure() {
    let mut c = Config { http: "0.0.0.0:8080".parse().unwrap(), ..Default::default() };
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("http = 0.0.0.0:8080")
            && e.contains("without TLS")
            && e.contains("without tokens")
            && e.contains("insecure = true"),
        "{e}"
    );
    assert!(!e.contains("grpc ="), "the gRPC listener is on loopback: {e}");
    c.tls.cert = Some("cert.pem".into());
    c.tls.key = Some("key.pem".into());
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("without tokens") && !e.contains("without TLS"), "{e}");
    c.auth.tokens_file = Some("tokens.toml".into());
    c.validate().expect("TLS and tokens: allowed");
    let c = Config { grpc: "[::]:50051".parse().unwrap(), insecure: true, ..Default::default() };
    c.validate().expect("insecure = true allows it");
    assert_eq!(c.exposure().len(), 1);
    // A TLS half-configuration names the missing field.
    let mut c = Config::default();
    c.tls.cert = Some("cert.pem".into());
    assert!(c.validate().unwrap_err().to_string().starts_with("tls.key: missing"));
    // The keys of the file.
    let c = Config::from_toml_str(
        "insecure = true\nreload_interval_ms = 0\n[tls]\ncert = \"c.pem\"\nkey = \"k.pem\"\nclient_ca = \"ca.pem\"\n\
         [auth]\ntokens_file = \"t.toml\"\nprotect_metrics = true\n\
         [limits]\nrate_per_s = 5.5\nburst = 7\nmax_connections = 9\nheader_read_timeout_ms = 100\nidle_timeout_ms = 200\n\
         [http2]\nmax_concurrent_streams = 10\nmax_header_list_size = 4096\nkeepalive_interval_ms = 0\nkeepalive_timeout_ms = 5\n",
    )
    .unwrap();
    assert_eq!((c.limits.burst, c.limits.max_connections, c.http2.max_concurrent_streams), (7, 9, 10));
    assert!(c.http2.keepalive_interval().is_none() && c.auth.protect_metrics == Some(true));
    let e = Config::from_toml_str("[tls]\ncertificate = \"c.pem\"\n").unwrap_err();
    assert_eq!(e.field, "tls.certificate", "{e}");
    let mut c = Config::default();
    c.limits.rate_per_s = f64::NAN;
    assert!(c.validate().unwrap_err().to_string().starts_with("limits.rate_per_s"));

    // The command refuses it too, and says how to allow it.
    let bin = env!("CARGO_BIN_EXE_hexaslide");
    let out = std::process::Command::new(bin)
        .args(["serve", "--http", "0.0.0.0:0", "--grpc", "127.0.0.1:0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--insecure") && err.contains("0.0.0.0:0"), "{err}");
}

#[test]
fn the_token_command_prints_a_loadable_entry_and_the_secret_once() {
    let bin = env!("CARGO_BIN_EXE_hexaslide");
    let out = std::process::Command::new(bin)
        .args(["token", "--name", "cell-3", "--scope", "robots,compute"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let entry = String::from_utf8(out.stdout).unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    let secret = stderr.trim().strip_prefix("secret: ").expect("`secret: ...` on standard error");
    assert!(!entry.contains(secret), "the entry never holds the secret");
    let tokens = Tokens::from_toml_str(&entry).expect("the entry loads as a token file");
    let p = tokens.verify(secret).expect("the secret is the entry's");
    assert_eq!((&*p.name, p.scopes.len()), ("cell-3", 2));
    let bad =
        std::process::Command::new(bin).args(["token", "--name", "x", "--scope", "plan"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--scope: unknown scope \"plan\""));
}

/// A free loopback port (bound, then released: the server binds it right after).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sighup_reloads_the_token_file_of_a_running_server() {
    let dir = scratch("sighup");
    let (path, secrets) = tokens_file(&dir);
    let (http_port, grpc_port) = (free_port(), free_port());
    // No polling (reload_interval_ms = 0): only SIGHUP reloads.
    std::fs::write(
        dir.join("service.toml"),
        format!(
            "http = \"127.0.0.1:{http_port}\"\ngrpc = \"127.0.0.1:{grpc_port}\"\nreload_interval_ms = 0\n\
             [auth]\ntokens_file = \"tokens.toml\"\n"
        ),
    )
    .unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hexaslide"))
        .args(["serve", "--config", dir.join("service.toml").to_str().unwrap()])
        .env("RUST_LOG", "warn")
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let addr: SocketAddr = format!("127.0.0.1:{http_port}").parse().unwrap();
    let status = |t: String| async move {
        http(addr, None, Some(&t), "GET", "/v1/robots", "").await.map(|r| r.status).unwrap_or(0)
    };
    let t0 = Instant::now();
    while status(secrets["robots"].clone()).await != 200 {
        assert!(t0.elapsed() < Duration::from_secs(10), "the server did not come up");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (new_secret, entry) = mint("after-sighup", &[Scope::Robots]).unwrap();
    std::fs::write(&path, entry).unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(status(new_secret.clone()).await, 401, "no reload without SIGHUP (polling is off)");
    let pid = child.id().to_string();
    let kill = |sig: &str| std::process::Command::new("kill").args([sig, &pid]).status().unwrap();
    assert!(kill("-HUP").success());
    let t0 = Instant::now();
    while status(new_secret.clone()).await != 200 {
        assert!(t0.elapsed() < Duration::from_secs(5), "SIGHUP did not reload the token file");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(status(secrets["robots"].clone()).await, 401);
    assert!(child.try_wait().unwrap().is_none(), "SIGHUP does not end the server");
    assert!(kill("-TERM").success());
    let code = tokio::task::spawn_blocking(move || child.wait().unwrap()).await.unwrap();
    assert!(code.success(), "{code:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_readme_documents_every_configuration_key_and_variable() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = &readme[readme.find("### Configuration").expect("a Configuration section")..];
    let start = section.find("```toml\n").expect("a TOML block") + "```toml\n".len();
    let block = &section[start..start + section[start..].find("```").unwrap()];
    // The block is the defaults.
    let c = Config::from_toml_str(block).unwrap_or_else(|e| panic!("the README's configuration: {e}"));
    assert_eq!(c, Config::default(), "the README's configuration block is not the defaults");
    // Its commented-out keys are real keys too.
    let uncommented: Vec<&str> = block
        .lines()
        .map(|l| l.trim_start().strip_prefix("# ").filter(|r| r.contains(" = ")).unwrap_or(l))
        .collect();
    let c = Config::from_toml_str(&uncommented.join("\n")).unwrap_or_else(|e| panic!("uncommented: {e}"));
    assert!(c.tls.client_ca.is_some() && c.auth.tokens_file.is_some() && c.robot_dir.is_some());
    for (var, key) in hexaslide::service::config::ENV_VARS {
        assert!(
            readme.contains(&format!("`{var}`")) || readme.contains(var),
            "the README does not name {var}"
        );
        let leaf = key.rsplit('.').next().unwrap();
        assert!(block.contains(&format!("{leaf} =")), "the configuration block has no {key}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_tls_and_token_files_are_refused_at_start_naming_the_field() {
    let dir = scratch("bad-files");
    let ca = Ca::new("test CA");
    let mut config = Config {
        http: "127.0.0.1:0".parse().unwrap(),
        grpc: "127.0.0.1:0".parse().unwrap(),
        ..Default::default()
    };
    tls_config(&mut config, &dir, &ca);
    let bind = |c: Config| async move { Server::bind(c).await.map(|_| ()).unwrap_err().to_string() };
    // A key of another pair.
    std::fs::write(dir.join("other.key"), ca.leaf("other", false).1).unwrap();
    let mut c = config.clone();
    c.tls.key = Some(dir.join("other.key"));
    let e = bind(c).await;
    assert!(e.starts_with("tls.key") && e.contains("not a usable pair"), "{e}");
    // Not a certificate; a missing file; not a CA file.
    std::fs::write(dir.join("junk.pem"), "hello").unwrap();
    let mut c = config.clone();
    c.tls.cert = Some(dir.join("junk.pem"));
    let e = bind(c).await;
    assert!(e.starts_with("tls.cert") && e.contains("no CERTIFICATE"), "{e}");
    let mut c = config.clone();
    c.tls.key = Some(dir.join("missing.key"));
    let e = bind(c).await;
    assert!(e.starts_with("tls.key") && e.contains("missing.key"), "{e}");
    let mut c = config.clone();
    c.tls.client_ca = Some(dir.join("junk.pem"));
    let e = bind(c).await;
    assert!(e.starts_with("tls.client_ca"), "{e}");
    // A token file with a bad digest.
    std::fs::write(
        dir.join("tokens.toml"),
        "[[tokens]]\nname = \"a\"\nsha256 = \"xyz\"\nscopes = [\"robots\"]\n",
    )
    .unwrap();
    let mut c = config.clone();
    c.auth.tokens_file = Some(dir.join("tokens.toml"));
    let e = bind(c).await;
    assert!(e.starts_with("auth.tokens_file") && e.contains("tokens[0].sha256"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The server's first HTTP/2 SETTINGS frame on a cleartext connection (prior knowledge), as
/// (identifier, value) pairs, and the open socket.
fn h2_settings(addr: SocketAddr) -> (Vec<(u16, u32)>, std::net::TcpStream) {
    let mut c = std::net::TcpStream::connect(addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    c.write_all(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n").unwrap();
    c.write_all(&[0, 0, 0, 4, 0, 0, 0, 0, 0]).unwrap(); // an empty SETTINGS frame
    let mut head = [0u8; 9];
    c.read_exact(&mut head).unwrap();
    assert_eq!(head[3], 4, "the server's first frame is SETTINGS");
    let len = (usize::from(head[0]) << 16) | (usize::from(head[1]) << 8) | usize::from(head[2]);
    let mut payload = vec![0u8; len];
    c.read_exact(&mut payload).unwrap();
    let pairs = payload
        .chunks(6)
        .map(|p| (u16::from_be_bytes([p[0], p[1]]), u32::from_be_bytes([p[2], p[3], p[4], p[5]])))
        .collect();
    (pairs, c)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http2_limits_are_set_on_both_listeners_and_idle_http2_connections_close() {
    let mut config = Config::default();
    config.http2.max_concurrent_streams = 7;
    config.http2.max_header_list_size = 4096;
    config.limits.idle_timeout_ms = 300;
    let s = start(config).await;
    let (http, grpc) = (s.http, s.grpc);
    tokio::task::spawn_blocking(move || {
        for (name, addr) in [("HTTP", http), ("gRPC", grpc)] {
            let (settings, mut c) = h2_settings(addr);
            // SETTINGS_MAX_CONCURRENT_STREAMS (3) and SETTINGS_MAX_HEADER_LIST_SIZE (6).
            assert!(settings.contains(&(3, 7)), "{name}: {settings:?}");
            assert!(settings.contains(&(6, 4096)), "{name}: {settings:?}");
            // No request on it: closed after the idle timeout (pings do not count).
            let (after, _) = read_to_close(&mut c, Duration::from_secs(5));
            assert!(
                after >= Duration::from_millis(150) && after < Duration::from_secs(3),
                "{name}: {after:?}"
            );
        }
    })
    .await
    .unwrap();
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_stalls_the_tls_handshake_is_disconnected() {
    let dir = scratch("tls-stall");
    let ca = Ca::new("test CA");
    let mut config = Config::default();
    config.limits.header_read_timeout_ms = 300;
    tls_config(&mut config, &dir, &ca);
    let s = start(config).await;
    let addrs = [s.http, s.grpc];
    tokio::task::spawn_blocking(move || {
        for addr in addrs {
            let mut c = std::net::TcpStream::connect(addr).unwrap();
            c.write_all(&[0x16, 0x03, 0x01]).unwrap(); // the start of a ClientHello, then nothing
            let (after, _) = read_to_close(&mut c, Duration::from_secs(5));
            assert!(
                after >= Duration::from_millis(200) && after < Duration::from_secs(3),
                "{addr}: {after:?}"
            );
        }
    })
    .await
    .unwrap();
    let tls = TlsClient { ca: Some(ca.pem.clone()), identity: None };
    assert_eq!(http(s.http, Some(&tls), None, "GET", "/healthz", "").await.unwrap().status, 200);
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_rate_limited_server_documents_429_and_no_security_without_tokens() {
    let mut config = Config::default();
    config.limits.rate_per_s = 0.5;
    config.limits.burst = 2;
    let s = start(config).await;
    let r = http(s.http, None, None, "GET", "/openapi.json", "").await.unwrap();
    assert_eq!(r.status, 200, "{}", r.text());
    let doc: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
    let plan = &doc["paths"]["/v1/plan"]["post"];
    assert!(plan["responses"].get("429").is_some() && plan.get("security").is_none(), "{plan}");
    assert!(plan["responses"].get("401").is_none(), "{plan}");
    // What the document says: the second request after the burst of 2 is refused with 429.
    http(s.http, None, None, "GET", "/v1/robots", "").await.unwrap();
    let r = http(s.http, None, None, "GET", "/v1/robots", "").await.unwrap();
    assert_eq!(r.status, 429, "{}", r.text());
    s.stop().await;
}
