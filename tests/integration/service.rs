//! The network service (`src/service/`), end to end: the real server on 127.0.0.1:0 (both
//! listeners, in this process), called through `hexaslide-client` over gRPC and through a plain
//! HTTP/1.1 client over JSON. Expected numbers come from calling the library directly on the same
//! inputs; the HTTP answers must be the CLI's JSON byte for byte, the gRPC numbers bitwise equal.
//! Every error class has its test on both wires; then health, reflection, metrics, the OpenAPI
//! document against the router, the README's curl examples, shutdown draining and configuration.

use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::time::Duration;

use bytes::Bytes;
use hexaslide::api::evaluate::{DEFAULT_MAX_SAMPLES, SampleIn};
use hexaslide::api::{self, EvaluateRequest, FkRequest, RobotFile, RobotRef, Robots};
use hexaslide::service::{Config, Problem, Server};
use hexaslide_client::{Client, Code, pb};
use http_body_util::{BodyExt, Full};
use serde_json::Value;
use tokio::sync::oneshot;

const HOME: [f64; 6] = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];

// ---------------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------------

/// A server running in this process, stopped (and drained) on drop of `stop` or by [`Self::stop`].
pub(crate) struct Running {
    pub(crate) http: SocketAddr,
    pub(crate) grpc: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    done: tokio::task::JoinHandle<anyhow::Result<()>>,
}

impl Running {
    pub(crate) fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.http)
    }

    pub(crate) async fn client(&self) -> Client {
        Client::connect(format!("http://{}", self.grpc)).await.expect("connect over gRPC")
    }

    /// Signals shutdown and waits for the server to finish draining.
    pub(crate) async fn stop(mut self) {
        let _ = self.stop.take().expect("not stopped yet").send(());
        tokio::time::timeout(Duration::from_secs(10), &mut self.done)
            .await
            .expect("the server stops within 10 s")
            .expect("the server task does not panic")
            .expect("the server exits cleanly");
    }
}

/// Starts a server with `config` on ephemeral loopback ports.
pub(crate) async fn start(mut config: Config) -> Running {
    config.http = "127.0.0.1:0".parse().unwrap();
    config.grpc = "127.0.0.1:0".parse().unwrap();
    let server = Server::bind(config).await.expect("bind");
    let (http, grpc) = (server.http_addr(), server.grpc_addr());
    let (tx, rx) = oneshot::channel::<()>();
    let done = tokio::spawn(server.serve(async move {
        let _ = rx.await;
    }));
    Running { http, grpc, stop: Some(tx), done }
}

pub(crate) async fn start_default() -> Running {
    start(Config::default()).await
}

/// An HTTP answer.
pub(crate) struct Reply {
    pub(crate) status: u16,
    pub(crate) headers: hyper::HeaderMap,
    pub(crate) body: Vec<u8>,
}

impl Reply {
    pub(crate) fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.body)))
    }

    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    fn content_type(&self) -> &str {
        self.headers.get("content-type").and_then(|v| v.to_str().ok()).unwrap_or("")
    }

    /// The problem document, checking the media type and that `status` matches.
    pub(crate) fn problem(&self) -> Problem {
        assert_eq!(
            self.content_type(),
            "application/problem+json",
            "error body of {}: {}",
            self.status,
            self.text()
        );
        let p: Problem = serde_json::from_slice(&self.body).expect("a problem document");
        assert_eq!(p.status, self.status, "problem status vs HTTP status");
        p
    }
}

async fn http(method: &str, url: &str, body: Option<Vec<u8>>) -> Reply {
    let client = hyper_util::client::legacy::Client::builder(hyper_util::rt::TokioExecutor::new())
        .build_http::<Full<Bytes>>();
    let req = hyper::Request::builder()
        .method(method)
        .uri(url)
        .header("content-type", "application/json")
        .body(Full::new(Bytes::from(body.unwrap_or_default())))
        .unwrap();
    let res = client.request(req).await.unwrap_or_else(|e| panic!("{method} {url}: {e}"));
    let status = res.status().as_u16();
    let headers = res.headers().clone();
    let body = res.into_body().collect().await.expect("read the body").to_bytes().to_vec();
    Reply { status, headers, body }
}

pub(crate) async fn post(url: &str, body: &str) -> Reply {
    http("POST", url, Some(body.as_bytes().to_vec())).await
}

pub(crate) async fn get(url: &str) -> Reply {
    http("GET", url, None).await
}

/// What the CLI prints for this evaluate request (compact JSON and a newline).
fn library_evaluate(text: &str) -> (EvaluateRequest, String) {
    let req: EvaluateRequest = api::from_json(text).expect("a valid request");
    let resp = api::evaluate(&Robots::builtin(), &req, DEFAULT_MAX_SAMPLES).expect("the library answers");
    (req, serde_json::to_string(&resp).unwrap() + "\n")
}

/// The protobuf form of a JSON-contract request, written here independently of
/// `service::convert` (so that the converter is tested, not reused).
fn pb_request(req: &EvaluateRequest) -> pb::EvaluateRequest {
    let wrench =
        |w: &api::evaluate::WrenchDto| pb::Wrench { force: w.force.to_vec(), moment: w.moment.to_vec() };
    let robot = match &req.robot {
        RobotRef::Name(n) => hexaslide_client::robot_named(n.clone()),
        RobotRef::Inline(_) => panic!("inline robots are converted in the robot test"),
    };
    pb::EvaluateRequest {
        robot,
        link_model: match req.link_model {
            api::evaluate::LinkModelDto::Slender => pb::LinkModel::Slender as i32,
            api::evaluate::LinkModelDto::Exact => pb::LinkModel::Exact as i32,
        },
        friction: Some(req.friction),
        link_inertia: Some(req.link_inertia),
        wrench: req.wrench.as_ref().map(wrench),
        payload: req.payload.as_ref().map(|p| {
            let v: Value = serde_json::to_value(p).unwrap();
            pb::Body {
                mass: p.mass,
                cg: p.cg.to_vec(),
                inertia: v["inertia"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|x| x.as_array().cloned().unwrap_or_else(|| vec![x.clone()]))
                    .map(|x| x.as_f64().unwrap())
                    .collect(),
            }
        }),
        contributions: req.contributions,
        sample_columns: None,
        include: req
            .include
            .as_ref()
            .map(|g| pb::Groups { groups: g.iter().map(|g| g.as_str().to_string()).collect() }),
        friction_tolerance: req.friction_tolerance,
        samples: req
            .samples
            .iter()
            .map(|s: &SampleIn| pb::SampleIn {
                t: s.t,
                pose: s.pose.to_vec(),
                velocity: s.velocity.to_vec(),
                acceleration: s.acceleration.to_vec(),
                wrench: s.wrench.as_ref().map(wrench),
            })
            .collect(),
    }
}

fn flat3(v: &[[f64; 3]; 6]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Asserts the gRPC answer carries exactly the library's numbers.
fn assert_same_numbers(lib: &api::EvaluateResponse, got: &pb::EvaluateResponse) {
    assert_eq!(got.samples.len(), lib.samples.len());
    assert_eq!((got.ok, got.violation_count), (lib.ok, lib.violation_count.map(|n| n as u64)));
    for (i, (l, g)) in lib.samples.iter().zip(&got.samples).enumerate() {
        let what = |f: &str| format!("sample {i}: {f} over gRPC differs from the library");
        assert_eq!(bits(&g.force), bits(&l.force), "{}", what("force"));
        assert_eq!(bits(&g.slider_position), bits(&l.slider_position), "{}", what("slider_position"));
        assert_eq!(bits(&g.slider_velocity), bits(&l.slider_velocity), "{}", what("slider_velocity"));
        assert_eq!(
            bits(&g.slider_acceleration),
            bits(&l.slider_acceleration),
            "{}",
            what("slider_acceleration")
        );
        assert_eq!(g.reactions.is_some(), l.reactions.is_some(), "{}", what("reactions presence"));
        if let (Some(r), Some(lr)) = (&g.reactions, &l.reactions) {
            assert_eq!(bits(&r.f_a), bits(&flat3(&lr.f_a)), "{}", what("reactions.f_a"));
            assert_eq!(bits(&r.normal), bits(&flat3(&lr.normal)), "{}", what("reactions.normal"));
        }
        assert_eq!(
            bits(&g.stroke_margin),
            bits(l.stroke_margin.as_ref().map_or(&[][..], |m| &m[..])),
            "{}",
            what("stroke_margin")
        );
        match (&g.contributions, &l.contributions) {
            (Some(gc), Some(lc)) => {
                assert_eq!(bits(&gc.link_inertia), bits(&lc.link_inertia), "{}", what("contributions"));
                assert_eq!(bits(&gc.s_friction), bits(&lc.s_friction), "{}", what("contributions"));
            }
            (None, None) => {}
            _ => panic!("{}", what("contributions presence")),
        }
        assert_eq!(g.friction.is_some(), l.friction.is_some(), "{}", what("friction presence"));
        assert_eq!(g.violations.len(), l.violations.as_ref().map_or(0, Vec::len), "{}", what("violations"));
    }
}

/// A sample list on the paper's 100 mm circle (20 rpm), `n` samples at 5 ms.
fn circle_samples(n: usize) -> String {
    let w = 2.0 * std::f64::consts::PI * 20.0 / 60.0;
    let samples: Vec<String> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.005;
            let (s, c) = (w * t).sin_cos();
            format!(
                r#"{{"t":{t},"pose":[{},{},{},0,0,0],"velocity":[{},{},0,0,0,0],"acceleration":[{},{},0,0,0,0]}}"#,
                0.1 * c,
                0.1 * s,
                HOME[2],
                -0.1 * w * s,
                0.1 * w * c,
                -0.1 * w * w * c,
                -0.1 * w * w * s
            )
        })
        .collect();
    samples.join(",")
}

fn status_of<T: std::fmt::Debug>(r: Result<T, hexaslide_client::Status>) -> hexaslide_client::Status {
    r.expect_err("the call fails")
}

// ---------------------------------------------------------------------------------------------
// 1. Same numbers over HTTP, gRPC and the library
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_gives_the_library_numbers_over_http_and_grpc() {
    let s = start_default().await;
    let client = s.client().await;
    let requests = [
        // The README's evaluate request (all options).
        r#"{"robot":"paper","link_model":"slender","friction":true,"link_inertia":true,"contributions":true,
           "friction_tolerance":1e-10,"wrench":{"force":[0,0,0],"moment":[0,0,0]},
           "payload":{"mass":2.0,"cg":[0,0,-0.05],"inertia":[0.01,0.01,0.005]},
           "samples":[{"t":0.0,"pose":[0.1,0,0.930172230640337,0,0,0],"velocity":[0,0.10472,0,0,0,0],
                       "acceleration":[-0.10966,0,0,0,0,0],"wrench":{"force":[0,0,50]}}]}"#
            .to_string(),
        // Exact link model, no friction, no contributions, tilted poses.
        r#"{"link_model":"exact","friction":false,"contributions":false,"samples":[
            {"t":0.5,"pose":[0.02,-0.03,0.95,0.05,-0.04,0.1],"velocity":[0.1,0,0.05,0.2,0,0.1]},
            {"t":1.0,"pose":[0,0,0.9,0,0.1,0],"acceleration":[0,0,2,0,0,1]}]}"#
            .to_string(),
        // More samples than one chunk of the server's deadline checks (256): the chunks join up.
        format!(r#"{{"samples":[{}]}}"#, circle_samples(600)),
    ];
    for text in &requests {
        let (req, cli_json) = library_evaluate(text);
        let reply = post(&s.url("/v1/evaluate"), text).await;
        assert_eq!(reply.status, 200, "{}", reply.text());
        assert_eq!(reply.content_type(), "application/json");
        assert!(reply.headers.contains_key("x-request-id"), "every answer has a request id");
        assert!(
            reply.text() == cli_json,
            "the HTTP body is not the CLI's JSON byte for byte (request {text:.80})"
        );

        let lib = api::evaluate(&Robots::builtin(), &req, DEFAULT_MAX_SAMPLES).unwrap();
        let got = client.evaluate(pb_request(&req)).await.expect("gRPC evaluate");
        assert_same_numbers(&lib, &got);
        assert_eq!(got.robot, "paper");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fk_gives_the_library_numbers_over_http_and_grpc() {
    let s = start_default().await;
    let text = r#"{"slider_position":[0.36,0.34,0.35,0.355,0.345,0.35],"tolerance":1e-13}"#;
    let req: FkRequest = api::from_json(text).unwrap();
    let lib = api::forward(&Robots::builtin(), &req).unwrap();
    let reply = post(&s.url("/v1/fk"), text).await;
    assert_eq!(reply.status, 200, "{}", reply.text());
    assert_eq!(reply.text(), serde_json::to_string(&lib).unwrap() + "\n", "the CLI's JSON");

    let got = s
        .client()
        .await
        .fk(pb::FkRequest {
            slider_position: req.slider_position.to_vec(),
            tolerance: Some(1e-13),
            ..Default::default()
        })
        .await
        .expect("gRPC fk");
    assert_eq!(bits(&got.pose), bits(&lib.pose), "pose over gRPC");
    assert_eq!((got.iterations, got.residual.to_bits()), (lib.iterations as u64, lib.residual.to_bits()));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robots_are_listed_and_served_as_robot_files() {
    // A robot directory with a second machine (the paper's, renamed and with other limits).
    let dir = std::env::temp_dir().join(format!("hexaslide-service-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut file = RobotFile::from_spec(hexaslide::model::Robot::paper().spec());
    file.name = "shop".into();
    file.limits.force = 250.0;
    std::fs::write(dir.join("shop.toml"), toml::to_string(&file).unwrap()).unwrap();
    let config = Config { robot_dir: Some(dir.clone()), ..Config::default() };
    let s = start(config).await;

    let reply = get(&s.url("/v1/robots")).await;
    assert_eq!(reply.status, 200);
    assert_eq!(reply.json(), serde_json::json!({ "robots": ["paper", "shop"] }));

    // GET /v1/robots/{name} is `hexaslide robot NAME --format json`.
    let reply = get(&s.url("/v1/robots/paper")).await;
    assert_eq!(reply.status, 200);
    let paper = RobotFile::from_spec(hexaslide::model::Robot::paper().spec());
    assert_eq!(reply.text(), serde_json::to_string_pretty(&paper).unwrap() + "\n");
    let shop: RobotFile = serde_json::from_slice(&get(&s.url("/v1/robots/shop")).await.body).unwrap();
    assert_eq!(shop, file);

    let client = s.client().await;
    assert_eq!(client.robots().await.unwrap(), ["paper", "shop"]);
    let got = client.get_robot("shop").await.unwrap();
    assert_eq!(hexaslide::service::convert::robot_file(&got, "").unwrap(), file);
    assert_eq!(got.limits.unwrap().force, Some(250.0));

    // The loaded robot is usable by name, and so is an inline one over gRPC.
    let reply = post(
        &s.url("/v1/evaluate"),
        r#"{"robot":"shop","samples":[{"pose":[0,0,0.930172230640337,0,0,0]}]}"#,
    )
    .await;
    assert_eq!((reply.status, reply.json()["robot"].clone()), (200, Value::from("shop")));
    let mut inline = client.get_robot("paper").await.unwrap();
    inline.name = "inline".into();
    let r = client
        .evaluate(pb::EvaluateRequest {
            robot: Some(pb::RobotRef { robot: Some(pb::robot_ref::Robot::Inline(inline)) }),
            samples: vec![hexaslide_client::sample(0.0, HOME)],
            ..Default::default()
        })
        .await
        .unwrap();
    assert_eq!(r.robot, "inline");
    s.stop().await;
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------------
// 2. Errors: every class on both wires
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invalid_input_is_400_or_invalid_argument_naming_the_field() {
    let s = start_default().await;
    let client = s.client().await;
    let cases = [
        (r#"{"samples":[{"pose":[0,0,0.93,0,0]}]}"#, "samples[0].pose"),
        (r#"{"samples":[{"pose":[0,0,0.93,0,0,0],"velocty":[0,0,0,0,0,0]}]}"#, "samples[0].velocty"),
        (r#"{"samples":[]}"#, "samples"),
        (r#"{"friction_tolerance":-1,"samples":[{"pose":[0,0,0.93,0,0,0]}]}"#, "friction_tolerance"),
        (r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}"#, "samples"),
        ("not json", ""),
        ("", ""),
    ];
    for (text, field) in cases {
        let reply = post(&s.url("/v1/evaluate"), text).await;
        assert_eq!(reply.status, 400, "{text}: {}", reply.text());
        let p = reply.problem();
        assert_eq!(p.kind, "urn:hexaslide:problem:invalid-input");
        assert_eq!(p.field, field, "{text}");
        // The same field and message as the CLI (`api::from_json`, then `api::evaluate`).
        let cli = api::from_json::<EvaluateRequest>(text)
            .and_then(|r| api::evaluate(&Robots::builtin(), &r, DEFAULT_MAX_SAMPLES).map(|_| ()))
            .unwrap_err();
        let cli_detail = if cli.field.is_empty() {
            cli.message.clone()
        } else {
            format!("{}: {}", cli.field, cli.message)
        };
        assert_eq!(p.detail, cli_detail, "{text}");
    }
    // fk too.
    let reply = post(&s.url("/v1/fk"), r#"{"slider_position":[0.35,0.35],"max_iterations":5}"#).await;
    assert_eq!((reply.status, reply.problem().field), (400, "slider_position".to_string()));
    let reply =
        post(&s.url("/v1/fk"), r#"{"slider_position":[0.35,0.35,0.35,0.35,0.35,0.35],"max_iterations":0}"#)
            .await;
    assert_eq!((reply.status, reply.problem().field), (400, "max_iterations".to_string()));

    // gRPC: INVALID_ARGUMENT with the same detail, and a BadRequest naming the field.
    let st = status_of(
        client
            .evaluate(pb::EvaluateRequest {
                samples: vec![pb::SampleIn { pose: vec![0.0, 0.0, 0.93, 0.0, 0.0], ..Default::default() }],
                ..Default::default()
            })
            .await,
    );
    assert_eq!(st.code(), Code::InvalidArgument);
    assert_eq!(st.message(), "samples[0].pose: invalid length 5, expected an array of length 6");
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("samples[0].pose"));
    let st = status_of(client.evaluate(pb::EvaluateRequest::default()).await);
    assert_eq!((st.code(), st.message()), (Code::InvalidArgument, "samples: must hold at least one sample"));
    let mut nan = hexaslide_client::sample(0.0, HOME);
    nan.pose[1] = f64::NAN;
    let st =
        status_of(client.evaluate(pb::EvaluateRequest { samples: vec![nan], ..Default::default() }).await);
    assert_eq!(
        (st.code(), hexaslide_client::bad_field(&st).as_deref()),
        (Code::InvalidArgument, Some("samples[0].pose[1]"))
    );
    let st = status_of(
        client
            .fk(pb::FkRequest {
                slider_position: vec![0.35; 6],
                max_iterations: Some(0),
                ..Default::default()
            })
            .await,
    );
    assert_eq!(
        (st.code(), hexaslide_client::bad_field(&st).as_deref()),
        (Code::InvalidArgument, Some("max_iterations"))
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_robot_is_404_or_not_found() {
    let s = start_default().await;
    let reply =
        post(&s.url("/v1/evaluate"), r#"{"robot":"nope","samples":[{"pose":[0,0,0.93,0,0,0]}]}"#).await;
    assert_eq!(reply.status, 404, "{}", reply.text());
    let p = reply.problem();
    assert_eq!((p.kind.as_str(), p.field.as_str()), ("urn:hexaslide:problem:not-found", "robot"));
    assert_eq!(p.detail, "robot: no robot named \"nope\"; known robots: paper");
    let reply = get(&s.url("/v1/robots/nope")).await;
    assert_eq!((reply.status, reply.problem().field), (404, "name".to_string()));

    let client = s.client().await;
    let st = status_of(
        client
            .evaluate(pb::EvaluateRequest {
                robot: hexaslide_client::robot_named("nope"),
                samples: vec![hexaslide_client::sample(0.0, HOME)],
                ..Default::default()
            })
            .await,
    );
    assert_eq!((st.code(), st.message()), (Code::NotFound, p.detail.as_str()));
    assert_eq!(status_of(client.get_robot("nope").await).code(), Code::NotFound);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unreachable_pose_is_422_or_failed_precondition() {
    let s = start_default().await;
    let text = r#"{"samples":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,3,0,0,0]}]}"#;
    let reply = post(&s.url("/v1/evaluate"), text).await;
    assert_eq!(reply.status, 422, "{}", reply.text());
    let p = reply.problem();
    assert_eq!((p.kind.as_str(), p.field.as_str()), ("urn:hexaslide:problem:infeasible", "samples[1].pose"));
    let cli = api::evaluate(&Robots::builtin(), &api::from_json(text).unwrap(), 10).unwrap_err();
    assert_eq!(p.detail, format!("{}: {}", cli.field, cli.message));

    let st = status_of(
        s.client()
            .await
            .evaluate(pb::EvaluateRequest {
                samples: vec![
                    hexaslide_client::sample(0.0, HOME),
                    hexaslide_client::sample(0.0, [0.0, 0.0, 3.0, 0.0, 0.0, 0.0]),
                ],
                ..Default::default()
            })
            .await,
    );
    assert_eq!((st.code(), st.message()), (Code::FailedPrecondition, p.detail.as_str()));
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("samples[1].pose"));

    // An error in a later chunk names the sample's index in the whole request.
    let mut many: Vec<String> = (0..700).map(|_| r#"{"pose":[0,0,0.93,0,0,0]}"#.to_string()).collect();
    many[650] = r#"{"pose":[0,0,3,0,0,0]}"#.into();
    let reply = post(&s.url("/v1/evaluate"), &format!(r#"{{"samples":[{}]}}"#, many.join(","))).await;
    assert_eq!((reply.status, reply.problem().field), (422, "samples[650].pose".to_string()));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn body_over_the_limit_is_413_or_resource_exhausted() {
    let mut config = Config::default();
    config.limits.body_bytes = 4096;
    let s = start(config).await;
    let big = format!(r#"{{"samples":[{}]}}"#, vec![r#"{"pose":[0,0,0.93,0,0,0]}"#; 200].join(","));
    assert!(big.len() > 4096);
    let reply = post(&s.url("/v1/evaluate"), &big).await;
    assert_eq!(reply.status, 413, "{}", reply.text());
    let p = reply.problem();
    assert_eq!(p.kind, "urn:hexaslide:problem:too-large");
    assert!(p.detail.contains("4096 bytes"), "{}", p.detail);
    assert_eq!(post(&s.url("/v1/fk"), &big).await.status, 413);
    assert_eq!(post(&s.url("/v1/plan"), &big).await.status, 413);

    let st = status_of(
        s.client()
            .await
            .evaluate(pb::EvaluateRequest {
                samples: vec![hexaslide_client::sample(0.0, HOME); 200],
                ..Default::default()
            })
            .await,
    );
    assert_eq!(st.code(), Code::ResourceExhausted, "{}", st.message());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn samples_over_the_limit_are_refused_before_any_work() {
    let mut config = Config::default();
    config.limits.max_samples = 10;
    // One worker that is kept busy: a refused request must not need it.
    config.limits.workers = 1;
    let s = start(config).await;
    let eleven = format!(r#"{{"samples":[{}]}}"#, [r#"{"pose":[0,0,0.93,0,0,0]}"#; 11].join(","));
    let reply = post(&s.url("/v1/evaluate"), &eleven).await;
    assert_eq!(reply.status, 413, "{}", reply.text());
    let p = reply.problem();
    assert_eq!((p.kind.as_str(), p.field.as_str()), ("urn:hexaslide:problem:too-large", "samples"));
    assert_eq!(p.detail, "samples: 11 samples exceed the server's limit of 10 per request");
    let ten = format!(r#"{{"samples":[{}]}}"#, [r#"{"pose":[0,0,0.93,0,0,0]}"#; 10].join(","));
    assert_eq!(post(&s.url("/v1/evaluate"), &ten).await.status, 200);

    let client = s.client().await;
    let st = status_of(
        client
            .evaluate(pb::EvaluateRequest {
                samples: vec![hexaslide_client::sample(0.0, HOME); 11],
                ..Default::default()
            })
            .await,
    );
    assert_eq!((st.code(), st.message()), (Code::ResourceExhausted, p.detail.as_str()));
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("samples"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_over_its_time_budget_is_504_or_deadline_exceeded() {
    let mut config = Config::default();
    // Far more work than the budget in any build: a release build evaluates the 10,000 samples
    // in about 15 ms, a debug build in over a second.
    config.limits.timeout_ms = 5;
    let s = start(config).await;
    let slow = format!(r#"{{"link_model":"exact","samples":[{}]}}"#, circle_samples(10_000));
    let t0 = std::time::Instant::now();
    let reply = post(&s.url("/v1/evaluate"), &slow).await;
    assert_eq!(reply.status, 504, "{}", reply.text().chars().take(300).collect::<String>());
    let p = reply.problem();
    assert_eq!(p.kind, "urn:hexaslide:problem:timeout");
    assert!(t0.elapsed() < Duration::from_secs(2), "the answer comes at the deadline, not after the work");

    let req: EvaluateRequest = api::from_json(&slow).unwrap();
    let st = status_of(s.client().await.evaluate(pb_request(&req)).await);
    assert_eq!(st.code(), Code::DeadlineExceeded, "{}", st.message());
    // The timed-out computations stop at their next chunk and free the worker: a small request
    // fits again soon.
    let mut status = 0;
    for _ in 0..100 {
        status = post(&s.url("/v1/evaluate"), r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}]}"#).await.status;
        if status == 200 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(status, 200, "a small request fits in the budget once the worker is free");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overload_is_503_or_resource_exhausted() {
    let mut config = Config::default();
    config.limits.workers = 1;
    config.limits.max_pending = 1;
    // Long enough (hundreds of ms in a debug build, tens in release) that the probes below
    // meet it running, whatever the machine's load.
    config.limits.body_bytes = 16 << 20;
    let s = start(config).await;
    let slow = format!(r#"{{"link_model":"exact","samples":[{}]}}"#, circle_samples(5000));
    let url = s.url("/v1/evaluate");
    // The probes below may hold the one admission slot at the instant this request arrives;
    // it is then refused like any other and simply tries again.
    let busy = tokio::spawn(async move {
        for _ in 0..100 {
            let status = post(&url, &slow).await.status;
            if status != 503 {
                return status;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        503
    });
    // While the one admitted request runs, others are refused at once.
    let mut refused = None;
    let mut grpc_code = None;
    let client = s.client().await;
    for _ in 0..200 {
        let r = get(&s.url("/healthz")).await;
        assert_eq!(r.status, 200, "health is not a computation and is never refused");
        let reply = post(&s.url("/v1/fk"), r#"{"slider_position":[0.35,0.35,0.35,0.35,0.35,0.35]}"#).await;
        if reply.status == 503 {
            assert_eq!(reply.headers.get("retry-after").map(|v| v.to_str().unwrap()), Some("1"));
            refused = Some(reply.problem());
            let st = client.fk(pb::FkRequest { slider_position: vec![0.35; 6], ..Default::default() }).await;
            grpc_code = st.err().map(|st| st.code());
            break;
        }
        if busy.is_finished() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    assert_eq!(busy.await.unwrap(), 200, "the admitted request completes");
    let p = refused.expect("a request beyond max_pending is refused while the first runs");
    assert_eq!(p.kind, "urn:hexaslide:problem:overloaded");
    if let Some(code) = grpc_code {
        assert_eq!(code, Code::ResourceExhausted);
    }
    s.stop().await;
}

/// A short two-move plan (linear, then an arc back to the start) and its protobuf twin.
const PLAN: &str = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.05,0,0.93,0,0,0]},
    {"pose":[0,0,0.93,0,0,0],"move":"arc","center":[0.025,0,0.93],"normal":[0,0,1]}],
    "limits":{"velocity":[0.1,0.1,0.1,1,1,1],"acceleration":[1,1,1,10,10,10]},"sample_period":0.01}"#;

fn pb_plan() -> pb::PlanRequest {
    let waypoint = |pose: [f64; 6]| pb::Waypoint { pose: pose.to_vec(), ..Default::default() };
    let mut arc = waypoint([0.0, 0.0, 0.93, 0.0, 0.0, 0.0]);
    arc.r#move = pb::Move::Arc as i32;
    arc.center = vec![0.025, 0.0, 0.93];
    arc.normal = vec![0.0, 0.0, 1.0];
    pb::PlanRequest {
        waypoints: vec![
            waypoint([0.0, 0.0, 0.93, 0.0, 0.0, 0.0]),
            waypoint([0.05, 0.0, 0.93, 0.0, 0.0, 0.0]),
            arc,
        ],
        limits: Some(pb::PoseLimits {
            velocity: vec![0.1, 0.1, 0.1, 1.0, 1.0, 1.0],
            acceleration: vec![1.0, 1.0, 1.0, 10.0, 10.0, 10.0],
            ..Default::default()
        }),
        sample_period: Some(0.01),
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_gives_the_library_numbers_over_http_and_grpc() {
    let s = start_default().await;
    let req: api::plan::PlanRequest = api::from_json(PLAN).unwrap();
    let lib = api::plan::run_plan(&Robots::builtin(), &req, 1_000_000).expect("the library plans it");
    assert!(lib.samples.len() > 20, "a real trajectory ({} samples)", lib.samples.len());
    let reply = post(&s.url("/v1/plan"), PLAN).await;
    assert_eq!(reply.status, 200, "{}", reply.text());
    assert!(reply.text() == serde_json::to_string(&lib).unwrap() + "\n", "the HTTP body is the CLI's JSON");

    let client = s.client().await;
    let got = client.plan(pb_plan()).await.expect("gRPC plan");
    assert_eq!(
        (got.duration.to_bits(), got.sample_count),
        (lib.duration.to_bits(), lib.samples.len() as u64)
    );
    let cols = got.samples.as_ref().unwrap();
    let column =
        |f: fn(&api::plan::PlanSampleOut) -> [f64; 6]| lib.samples.iter().flat_map(f).collect::<Vec<_>>();
    assert_eq!(bits(&cols.t), bits(&lib.samples.iter().map(|x| x.t).collect::<Vec<_>>()), "t");
    assert_eq!(bits(&cols.pose), bits(&column(|x| x.pose.unwrap())), "pose");
    assert_eq!(bits(&cols.slider_position), bits(&column(|x| x.slider_position)), "slider_position");
    assert_eq!(bits(&cols.force), bits(&column(|x| x.force)), "force over gRPC, bitwise");
    let checks = got.checks.as_ref().unwrap();
    assert_eq!((checks.ok, checks.violations.len()), (lib.checks.ok, lib.checks.violations.len()));
    assert_eq!(bits(&checks.peak_force), bits(&lib.checks.peak_force));
    let pieces: Value = serde_json::from_str(&got.trajectory.as_ref().unwrap().pieces_json).unwrap();
    // Both sides through the same text round trip (serde_json's float parsing may differ from
    // the value by one ulp).
    let lib_pieces: Value =
        serde_json::from_str(&serde_json::to_string(&lib.trajectory.pieces).unwrap()).unwrap();
    assert_eq!(pieces, lib_pieces);

    // PlanStream: a header, then chunks that join up to the same columns.
    let mut req = pb_plan();
    req.chunk_samples = Some(7);
    let stream = client.plan_stream(req).await.expect("gRPC plan stream");
    let (header, joined) = hexaslide_client::collect_plan(stream).await.unwrap();
    assert_eq!(header.sample_count, got.sample_count);
    assert_eq!(bits(&joined.force), bits(&cols.force));
    assert_eq!(bits(&joined.t), bits(&cols.t));
    let mut req = pb_plan();
    req.chunk_samples = Some(7);
    let mut stream = client.plan_stream(req).await.unwrap();
    let mut sizes = Vec::new();
    while let Some(chunk) = stream.message().await.unwrap() {
        if let Some(pb::plan_chunk::Chunk::Samples(c)) = chunk.chunk {
            assert_eq!(c.first_index as usize, sizes.iter().sum::<usize>(), "chunks in order");
            sizes.push(c.t.len());
        }
    }
    assert!(sizes.iter().all(|&n| n <= 7) && sizes.len() > 1, "{sizes:?}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_errors_on_both_wires() {
    let mut config = Config::default();
    config.limits.max_samples = 1000;
    let s = start(config).await;
    let client = s.client().await;

    // Invalid: one waypoint.
    let one = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#;
    let reply = post(&s.url("/v1/plan"), one).await;
    assert_eq!((reply.status, reply.problem().field), (400, "waypoints".to_string()), "{}", reply.text());
    let mut req = pb_plan();
    req.waypoints.truncate(1);
    let st = status_of(client.plan(req).await);
    assert_eq!(
        (st.code(), hexaslide_client::bad_field(&st).as_deref()),
        (Code::InvalidArgument, Some("waypoints"))
    );
    let mut req = pb_plan();
    req.timing = pb::Timing::Coordinate as i32;
    req.limits = None;
    let st = status_of(client.plan(req).await);
    assert_eq!(
        (st.code(), st.message(), hexaslide_client::bad_field(&st).as_deref()),
        (Code::InvalidArgument, r#"limits: required with "timing": "coordinate""#, Some("limits"))
    );

    // Rejected under "reject": 422 / FAILED_PRECONDITION carrying the violations (coordinate
    // timing: the machine's limits are only checked, and this plan breaks them).
    let fast = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0.5]}],"timing":"coordinate",
        "limits":{"velocity":[0.1,0.1,0.1,100,100,100],"acceleration":[1,1,1,1000,1000,1000]},"on_violation":"reject"}"#;
    let reply = post(&s.url("/v1/plan"), fast).await;
    assert_eq!(reply.status, 422, "{}", reply.text());
    let p = reply.problem();
    assert_eq!(p.kind, "urn:hexaslide:problem:infeasible");
    let violations = p.details.expect("the violations").as_array().cloned().unwrap();
    assert!(!violations.is_empty() && violations[0].get("worst_value").is_some(), "{violations:?}");
    let mut req = pb_plan();
    req.waypoints = vec![
        pb::Waypoint { pose: vec![0.0, 0.0, 0.93, 0.0, 0.0, 0.0], ..Default::default() },
        pb::Waypoint { pose: vec![0.0, 0.0, 0.93, 0.0, 0.0, 0.5], ..Default::default() },
    ];
    req.limits = Some(pb::PoseLimits {
        velocity: vec![0.1, 0.1, 0.1, 100.0, 100.0, 100.0],
        acceleration: vec![1.0, 1.0, 1.0, 1000.0, 1000.0, 1000.0],
        ..Default::default()
    });
    req.sample_period = None;
    req.timing = pb::Timing::Coordinate as i32;
    req.on_violation = pb::OnViolation::Reject as i32;
    let st = status_of(client.plan(req.clone()).await);
    assert_eq!((st.code(), st.message()), (Code::FailedPrecondition, p.detail.as_str()));
    use tonic_types::StatusExt;
    let info = st.get_error_details().error_info().cloned().expect("an ErrorInfo with the violations");
    let grpc_violations: Value = serde_json::from_str(&info.metadata["details"]).unwrap();
    assert_eq!(grpc_violations.as_array().unwrap().len(), violations.len());
    // A stream that fails fails before its first message: no partial trajectory.
    assert_eq!(status_of(client.plan_stream(req).await).code(), Code::FailedPrecondition);

    // Over the sample limit (1000 here): refused once the duration is known, before sampling.
    let many = PLAN.replace(r#""sample_period":0.01"#, r#""sample_period":0.0001"#);
    let reply = post(&s.url("/v1/plan"), &many).await;
    assert_eq!(reply.status, 413, "{}", reply.text());
    let p = reply.problem();
    assert_eq!((p.kind.as_str(), p.field.as_str()), ("urn:hexaslide:problem:too-large", "sample_period"));
    let mut req = pb_plan();
    req.sample_period = Some(0.0001);
    let st = status_of(client.plan(req).await);
    assert_eq!((st.code(), st.message()), (Code::ResourceExhausted, p.detail.as_str()));
    s.stop().await;
}

/// `PLAN` with `extra` members added at its end (`extra` starts with a comma) and, when
/// `limits` is false, without its limits.
fn plan_with(extra: &str, limits: bool) -> String {
    let mut text = PLAN.trim_end().trim_end_matches('}').to_string();
    if !limits {
        text =
            text.replace(r#""limits":{"velocity":[0.1,0.1,0.1,1,1,1],"acceleration":[1,1,1,10,10,10]},"#, "");
        assert!(!text.contains("limits"), "{text}");
    }
    format!("{text}{extra}}}")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_timing_limits_and_slider_force_on_both_wires() {
    let s = start_default().await;
    let client = s.client().await;
    let url = s.url("/v1/plan");
    // 400 for a value out of its own bounds, 422 for a slider limit above the robot's (a check
    // against another field, issue 11 item 8).
    let refused = |reply: Reply| {
        let p = reply.problem();
        let over_the_robot = p.detail.contains("exceeds the robot's");
        let want = if over_the_robot { (422, "infeasible") } else { (400, "invalid-input") };
        assert_eq!(reply.status, want.0, "{}", p.detail);
        assert_eq!(p.kind, format!("urn:hexaslide:problem:{}", want.1));
        (p.field, p.detail)
    };
    let required = r#"required with "timing": "coordinate""#;

    // HTTP: the timing is "machine" or "coordinate" and nothing else.
    let (field, detail) = refused(post(&url, &plan_with(r#","timing":"fastest""#, true)).await);
    assert_eq!(field, "timing");
    assert!(
        detail.starts_with("timing: unknown variant `fastest`, expected `machine` or `coordinate`"),
        "{detail}"
    );
    let (field, _) = refused(post(&url, &plan_with(r#","timing":null"#, true)).await);
    assert_eq!(field, "timing");
    // Coordinate timing needs its limits.
    let (field, detail) = refused(post(&url, &plan_with(r#","timing":"coordinate""#, false)).await);
    assert_eq!((field.as_str(), detail), ("limits", format!("limits: {required}")));
    let only_acceleration = r#","timing":"coordinate","limits":{"acceleration":[1,1,1,10,10,10]}"#;
    let (field, detail) = refused(post(&url, &plan_with(only_acceleration, false)).await);
    assert_eq!((field.as_str(), detail), ("limits.velocity", format!("limits.velocity: {required}")));
    let only_velocity =
        r#","timing":"coordinate","limits":{"velocity":[0.1,0.1,0.1,1,1,1],"jerk":[9,9,9,9,9,9]}"#;
    let (field, detail) = refused(post(&url, &plan_with(only_velocity, false)).await);
    assert_eq!((field.as_str(), detail), ("limits.acceleration", format!("limits.acceleration: {required}")));
    // slider_limits.force: > 0, and under machine timing at most the robot's 400 N.
    for (force, message) in [
        ("0", "limit must be finite and > 0, got 0".to_string()),
        ("-1", "limit must be finite and > 0, got -1".to_string()),
        ("-0.5", "limit must be finite and > 0, got -0.5".to_string()),
        (
            "401",
            "401 N exceeds the robot's force limit 400 N (a request may only tighten the robot's limits)"
                .to_string(),
        ),
    ] {
        for timing in ["", r#","timing":"machine""#] {
            let body = plan_with(&format!(r#"{timing},"slider_limits":{{"force":{force}}}"#), true);
            let (field, detail) = refused(post(&url, &body).await);
            assert_eq!(
                (field.as_str(), detail),
                ("slider_limits.force", format!("slider_limits.force: {message}"))
            );
        }
    }
    let (field, _) = refused(post(&url, &plan_with(r#","slider_limits":{"force":"strong"}"#, true)).await);
    assert_eq!(field, "slider_limits.force");
    let (field, _) =
        refused(post(&url, &plan_with(r#","slider_limits":{"velocity":1.5000001}"#, true)).await);
    assert_eq!(field, "slider_limits.velocity");
    let (field, _) = refused(post(&url, &plan_with(r#","slider_limits":{"acceleration":25}"#, true)).await);
    assert_eq!(field, "slider_limits.acceleration");
    // Above the robot's limit under coordinate timing too: the request's limits are the answer's.
    let (field, _) = refused(
        post(&url, &plan_with(r#","timing":"coordinate","slider_limits":{"force":401}"#, true)).await,
    );
    assert_eq!(field, "slider_limits.force");

    // Accepted: the answer names the timing used (default machine).
    for (extra, timing) in [
        ("", "machine"),
        (r#","timing":"machine""#, "machine"),
        (r#","timing":"machine","slider_limits":{"velocity":1.5,"acceleration":20,"force":400}"#, "machine"),
        (r#","timing":"coordinate""#, "coordinate"),
        // Coordinate timing judges by the request's force limit (and times rapid moves by it).
        (r#","timing":"coordinate","slider_limits":{"force":399}"#, "coordinate"),
    ] {
        let reply = post(&url, &plan_with(extra, true)).await;
        assert_eq!(reply.status, 200, "{extra}: {}", reply.text());
        let v = reply.json();
        assert_eq!(v["timing"], timing, "{extra}");
        assert!(v["sample_count"].as_u64().unwrap() > 2, "{extra}");
    }

    // gRPC: the same fields, the same errors.
    let bad = |st: hexaslide_client::Status| {
        let want = if st.message().contains("exceeds the robot's") {
            Code::FailedPrecondition
        } else {
            Code::InvalidArgument
        };
        assert_eq!(st.code(), want, "{}", st.message());
        (hexaslide_client::bad_field(&st), st.message().to_string())
    };
    let mut req = pb_plan();
    req.timing = pb::Timing::Coordinate as i32;
    req.limits.as_mut().unwrap().velocity.clear();
    let (field, message) = bad(status_of(client.plan(req).await));
    assert_eq!(
        (field.as_deref(), message),
        (Some("limits.velocity"), format!("limits.velocity: {required}"))
    );
    let mut req = pb_plan();
    req.timing = pb::Timing::Coordinate as i32;
    req.limits.as_mut().unwrap().acceleration.clear();
    let (field, _) = bad(status_of(client.plan_stream(req).await));
    assert_eq!(field.as_deref(), Some("limits.acceleration"));
    let mut req = pb_plan();
    req.limits.as_mut().unwrap().velocity.truncate(5);
    let (field, _) = bad(status_of(client.plan(req).await));
    assert_eq!(field.as_deref(), Some("limits.velocity"), "a wrong length is still an error");
    let mut req = pb_plan();
    req.timing = 7;
    let (field, message) = bad(status_of(client.plan(req).await));
    assert_eq!((field.as_deref(), message.as_str()), (Some("timing"), "timing: unknown timing 7"));
    for force in [0.0, -1.0, f64::NAN, f64::INFINITY, 400.5] {
        let mut req = pb_plan();
        req.slider_limits = Some(pb::SliderLimits { force: Some(force), ..Default::default() });
        let (field, message) = bad(status_of(client.plan(req).await));
        assert_eq!(field.as_deref(), Some("slider_limits.force"), "{force}: {message}");
    }
    let mut req = pb_plan();
    req.slider_limits = Some(pb::SliderLimits { force: Some(500.0), ..Default::default() });
    let (_, message) = bad(status_of(client.plan(req).await));
    assert_eq!(
        message,
        "slider_limits.force: 500 N exceeds the robot's force limit 400 N (a request may only tighten the robot's limits)"
    );
    let mut req = pb_plan();
    req.limits.as_mut().unwrap().velocity[2] = f64::INFINITY;
    let (field, _) = bad(status_of(client.plan(req).await));
    assert_eq!(field.as_deref(), Some("limits.velocity[2]"), "an explicit infinity is no \"absent\"");

    // The answers carry the timing used, and equal the JSON's.
    let json = post(&url, &plan_with(r#","timing":"coordinate""#, true)).await.json();
    for (timing, want) in [
        (pb::Timing::Unspecified, pb::Timing::Machine),
        (pb::Timing::Machine, pb::Timing::Machine),
        (pb::Timing::Coordinate, pb::Timing::Coordinate),
    ] {
        let mut req = pb_plan();
        req.timing = timing as i32;
        req.slider_limits = Some(pb::SliderLimits { force: Some(399.0), ..Default::default() });
        let got = client.plan(req.clone()).await.expect("gRPC plan");
        assert_eq!(got.timing, want as i32, "{timing:?}");
        let (header, _) =
            hexaslide_client::collect_plan(client.plan_stream(req).await.unwrap()).await.unwrap();
        assert_eq!(header.timing, want as i32, "{timing:?} (PlanStream header)");
        if want == pb::Timing::Coordinate {
            assert_eq!(got.duration, json["duration"].as_f64().unwrap());
            assert_eq!(got.sample_count, json["sample_count"].as_u64().unwrap());
        }
    }
    s.stop().await;
}

/// Needs the core's machine timing: today's core refuses the infinite coordinate limits that
/// stand for "no limit".
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_machine_timing_without_limits_on_both_wires() {
    let s = start_default().await;
    let reply = post(&s.url("/v1/plan"), &plan_with("", false)).await;
    assert_eq!(reply.status, 200, "{}", reply.text());
    let v = reply.json();
    assert_eq!(
        (v["timing"].as_str(), v["checks"]["ok"].as_bool()),
        (Some("machine"), Some(true)),
        "{}",
        v["checks"]
    );
    let mut req = pb_plan();
    req.limits = None;
    let got = s.client().await.plan(req).await.expect("gRPC plan without limits");
    assert_eq!(got.timing, pb::Timing::Machine as i32);
    assert_eq!(got.duration, v["duration"].as_f64().unwrap());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nothing_a_client_sends_gives_a_500() {
    let s = start_default().await;
    let cases: &[(&str, &str, &str)] = &[
        ("GET", "/nope", ""),
        ("PUT", "/v1/evaluate", "{}"),
        ("DELETE", "/v1/robots", ""),
        ("POST", "/v1/evaluate", "\u{0}\u{1}"),
        ("POST", "/v1/evaluate", r#"{"samples":[{"pose":[1e400,0,0,0,0,0]}]}"#),
        ("POST", "/v1/evaluate", r#"{"robot":{"name":"x"},"samples":[{"pose":[0,0,0.93,0,0,0]}]}"#),
        (
            "POST",
            "/v1/evaluate",
            r#"{"samples":[{"pose":[0,0,0.93,0,0,0],"acceleration":[1e300,0,0,0,0,0]}]}"#,
        ),
        ("POST", "/v1/fk", r#"{"slider_position":[0,0,0,0,0,0],"max_iterations":1}"#),
        ("POST", "/v1/fk", r#"{"slider_position":[9,9,9,9,9,9],"initial":[0,0,5,0,0,0]}"#),
        ("GET", "/v1/robots/%FF", ""),
        ("POST", "/v1/plan", "{}"),
        (
            "POST",
            "/v1/plan",
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0]}],"limits":{"velocity":[0,0,0,0,0,0],"acceleration":[1,1,1,1,1,1]}}"#,
        ),
        (
            "POST",
            "/v1/plan",
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,5,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
        ),
        (
            "POST",
            "/v1/plan",
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.1,0,0.93,0,0,0],"move":"arc"}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
        ),
    ];
    for &(method, path, body) in cases {
        let reply = http(method, &s.url(path), Some(body.as_bytes().to_vec())).await;
        assert!(
            (400..500).contains(&reply.status),
            "{method} {path} {body:?}: {} {}",
            reply.status,
            reply.text()
        );
        reply.problem();
    }
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// 3. Health, reflection, metrics, OpenAPI, README
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_reflection_and_the_healthcheck_command() {
    let s = start_default().await;
    assert_eq!((get(&s.url("/healthz")).await.status, get(&s.url("/readyz")).await.status), (200, 200));

    let channel = tonic::transport::Endpoint::from_shared(format!("http://{}", s.grpc))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel.clone());
    for service in ["", "hexaslide.v1.Hexaslide"] {
        let r = health.check(tonic_health::pb::HealthCheckRequest { service: service.into() }).await.unwrap();
        assert_eq!(
            r.into_inner().status(),
            tonic_health::pb::health_check_response::ServingStatus::Serving,
            "{service:?}"
        );
    }

    use tonic_reflection::pb::v1::{
        ServerReflectionRequest, server_reflection_client::ServerReflectionClient,
        server_reflection_request::MessageRequest, server_reflection_response::MessageResponse,
    };
    let mut reflection = ServerReflectionClient::new(channel);
    let req = ServerReflectionRequest {
        host: String::new(),
        message_request: Some(MessageRequest::ListServices(String::new())),
    };
    let mut answers =
        reflection.server_reflection_info(tokio_stream::iter(vec![req])).await.unwrap().into_inner();
    let answer = answers.message().await.unwrap().expect("one answer");
    let Some(MessageResponse::ListServicesResponse(list)) = answer.message_response else {
        panic!("not a service list: {answer:?}")
    };
    let names: BTreeSet<String> = list.service.into_iter().map(|s| s.name).collect();
    for want in ["hexaslide.v1.Hexaslide", "grpc.health.v1.Health", "grpc.reflection.v1.ServerReflection"] {
        assert!(names.contains(want), "reflection lists {names:?}, not {want}");
    }

    // `hexaslide healthcheck` as a process, as a container's HEALTHCHECK runs it.
    let bin = env!("CARGO_BIN_EXE_hexaslide");
    let grpc = s.grpc.to_string();
    let http_addr = s.http.to_string();
    let ok = tokio::task::spawn_blocking(move || {
        let run = |args: &[&str]| std::process::Command::new(bin).args(args).output().unwrap().status.code();
        (run(&["healthcheck", "--grpc", &grpc]), run(&["healthcheck", "--http", &http_addr]))
    })
    .await
    .unwrap();
    assert_eq!(ok, (Some(0), Some(0)));
    s.stop().await;
    // Nothing listens any more: unhealthy.
    let gone = tokio::task::spawn_blocking(move || {
        std::process::Command::new(bin)
            .args(["healthcheck", "--http", "127.0.0.1:9"])
            .output()
            .unwrap()
            .status
            .code()
    })
    .await
    .unwrap();
    assert_eq!(gone, Some(1));
}

/// The value of a Prometheus sample line starting with `prefix` (labels included).
fn metric(text: &str, prefix: &str) -> Option<f64> {
    text.lines().find(|l| l.starts_with(prefix)).and_then(|l| l.rsplit(' ').next()?.parse().ok())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_requests_samples_and_violations() {
    let s = start_default().await;
    // 100 m/s² downwards at home: far over the 400 N force limit.
    let text = r#"{"samples":[{"pose":[0,0,0.930172230640337,0,0,0],"acceleration":[0,0,100,0,0,0]},{"pose":[0,0,0.93,0,0,0]}]}"#;
    let reply = post(&s.url("/v1/evaluate"), text).await;
    assert_eq!(reply.status, 200);
    assert!(reply.json()["violation_count"].as_u64().unwrap() > 0, "the request breaks a limit");
    assert_eq!(post(&s.url("/v1/evaluate"), "{").await.status, 400);
    s.client().await.robots().await.unwrap();
    assert_eq!(post(&s.url("/v1/plan"), PLAN).await.status, 200);

    let m = get(&s.url("/metrics")).await;
    assert_eq!(m.status, 200);
    assert!(m.content_type().starts_with("text/plain"), "{}", m.content_type());
    let m = m.text();
    let at_least_one = |prefix: &str| {
        let v = metric(&m, prefix).unwrap_or_else(|| panic!("no {prefix} in\n{m}"));
        assert!(v >= 1.0, "{prefix} = {v}");
    };
    at_least_one(r#"hexaslide_requests_total{transport="http",route="/v1/evaluate",status="200",token="-"}"#);
    at_least_one(r#"hexaslide_requests_total{transport="http",route="/v1/evaluate",status="400",token="-"}"#);
    at_least_one(
        r#"hexaslide_requests_total{transport="grpc",route="/hexaslide.v1.Hexaslide/ListRobots",status="Ok",token="-"}"#,
    );
    at_least_one(r#"hexaslide_request_duration_seconds_count{transport="http",route="/v1/evaluate"}"#);
    at_least_one(
        r#"hexaslide_request_duration_seconds_bucket{transport="http",route="/v1/evaluate",le="30"}"#,
    );
    at_least_one(r#"hexaslide_samples_total{call="evaluate"}"#);
    at_least_one(r#"hexaslide_samples_total{call="plan"}"#);
    at_least_one(r#"hexaslide_violations_total{kind="force"}"#);
    // The force violations counted are those the answers carry, whole (the first request) or
    // computed a chunk at a time as they are sent (over 2,048 samples).
    let forces = |answer: &Value| {
        answer["samples"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|s| s["violations"].as_array().unwrap().clone())
            .filter(|v| v["kind"] == "force")
            .count() as f64
    };
    let force_metric = |m: &str| metric(m, r#"hexaslide_violations_total{kind="force"}"#).unwrap();
    let sample = r#"{"pose":[0,0,0.930172230640337,0,0,0],"acceleration":[0,0,100,0,0,0]}"#;
    let long = format!(r#"{{"samples":[{}]}}"#, vec![sample; 2100].join(","));
    let streamed = post(&s.url("/v1/evaluate"), &long).await;
    assert_eq!(streamed.status, 200);
    let m2 = get(&s.url("/metrics")).await.text();
    assert!(forces(&streamed.json()) >= 2100.0);
    assert_eq!(force_metric(&m2) - force_metric(&m), forces(&streamed.json()), "{m2}");
    s.stop().await;
}

/// The keys of a JSON object, sorted.
fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object().unwrap_or_else(|| panic!("not an object: {v}")).keys().cloned().collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn openapi_documents_exactly_the_served_routes() {
    let s = start_default().await;
    let doc = get(&s.url("/openapi.json")).await.json();
    assert_eq!(doc["openapi"], "3.1.0");
    let documented: BTreeSet<(String, String)> = doc["paths"]
        .as_object()
        .unwrap()
        .iter()
        .flat_map(|(path, ops)| keys(ops).into_iter().map(move |m| (m.to_uppercase(), path.clone())))
        .collect();
    let routed: BTreeSet<(String, String)> =
        hexaslide::service::http::ROUTES.iter().map(|(m, p)| (m.to_string(), p.to_string())).collect();
    assert_eq!(documented, routed, "the OpenAPI paths are the router's");
    assert!(doc["components"].get("securitySchemes").is_none() && doc.get("security").is_none());
    // The issue's endpoints are all there.
    for want in [
        ("POST", "/v1/plan"),
        ("POST", "/v1/evaluate"),
        ("POST", "/v1/fk"),
        ("GET", "/v1/robots"),
        ("GET", "/v1/robots/{name}"),
        ("GET", "/openapi.json"),
        ("GET", "/healthz"),
        ("GET", "/metrics"),
    ] {
        assert!(routed.contains(&(want.0.to_string(), want.1.to_string())), "{want:?} is not served");
    }
    // Every documented operation is served (no route-level 404 or 405), and other methods are 405.
    for (method, path) in &documented {
        let path = path.replace("{name}", "paper");
        let body = (method == "POST").then(|| b"{}".to_vec());
        let reply = http(method, &s.url(&path), body).await;
        // Tokens off (the default): no token is asked for, and the document asks for none,
        // nor documents a 401, 403 or 429 (issue 26).
        assert!(
            !matches!(reply.status, 401 | 403 | 429),
            "{method} {path} without a token: {}",
            reply.status
        );
        let op = &doc["paths"][path.replace("paper", "{name}")][method.to_lowercase()];
        assert!(op.get("security").is_none() && op.get("x-hexaslide-scope").is_none(), "{op}");
        for status in ["401", "403", "429"] {
            assert!(op["responses"].get(status).is_none(), "{method} {path} documents {status}");
        }
        if reply.status >= 400 {
            let kind = reply.problem().kind;
            assert!(
                !kind.ends_with("no-route") && !kind.ends_with("method-not-allowed"),
                "{method} {path}: {kind}"
            );
        }
        let other = if method == "GET" { "DELETE" } else { "GET" };
        assert_eq!(http(other, &s.url(&path), None).await.status, 405, "{other} {path}");
    }
    // Every `$ref` resolves.
    let text = doc.to_string();
    for r in text.split("\"#/components/schemas/").skip(1) {
        let name = &r[..r.find('"').unwrap()];
        assert!(doc["components"]["schemas"].get(name).is_some(), "dangling $ref {name}");
    }
    // The documented properties are those of live answers.
    let schemas = &doc["components"]["schemas"];
    let answer =
        post(&s.url("/v1/evaluate"), r#"{"samples":[{"pose":[0,0,0.930172230640337,0,0,0]}]}"#).await.json();
    assert_eq!(keys(&schemas["EvaluateResponse"]["properties"]), keys(&answer));
    let sample = &answer["samples"][0];
    // The motor numbers are in the answers of robots with drives only (tests/integration/drive.rs
    // checks them against a driven robot's answers).
    let motor = ["motor_torque", "motor_speed", "motor_position"].map(String::from);
    let mut sample_keys = keys(sample);
    sample_keys.extend(motor.clone());
    assert_eq!(
        keys(&schemas["SampleOut"]["properties"]),
        sample_keys,
        "SampleOut (friction and contributions on)"
    );
    for part in ["reactions", "friction", "contributions", "links"] {
        assert_eq!(
            keys(&schemas["SampleOut"]["properties"][part]["properties"]),
            keys(&sample[part]),
            "{part}"
        );
    }
    assert_eq!(keys(&schemas["Singularity"]["properties"]), keys(&sample["singularity"]));
    let fk = post(&s.url("/v1/fk"), r#"{"slider_position":[0.35,0.35,0.35,0.35,0.35,0.35]}"#).await.json();
    assert_eq!(keys(&schemas["FkResponse"]["properties"]), keys(&fk));
    let robot = get(&s.url("/v1/robots/paper")).await.json();
    // `tool` is in robot files that carry one only (the paper machine has none).
    let mut robot_keys = keys(&robot);
    robot_keys.insert("tool".into());
    robot_keys.insert("drive".into());
    assert_eq!(keys(&schemas["RobotFile"]["properties"]), robot_keys);
    let plan = post(&s.url("/v1/plan"), PLAN).await.json();
    // `blocks` is in G-code plans only.
    let mut plan_keys = keys(&plan);
    plan_keys.insert("blocks".into());
    assert_eq!(keys(&schemas["PlanResponse"]["properties"]), plan_keys);
    let gplan = post(&s.url("/v1/plan"), r#"{"gcode":"G21 G1 X1 F600\nG4 P0.1\nM2","sample_period":0.01}"#)
        .await
        .json();
    assert_eq!(keys(&schemas["PlanResponse"]["properties"]), keys(&gplan));
    assert_eq!(keys(&schemas["Block"]["properties"]), keys(&gplan["blocks"][0]));
    let translation =
        post(&s.url("/v1/gcode/translate"), r#"{"gcode":"G21 G4 P1\nG3 X1 Y1 I1 F1\nS5"}"#).await.json();
    assert_eq!(keys(&schemas["TranslateResponse"]["properties"]), keys(&translation));
    assert_eq!(keys(&schemas["GcodeWarning"]["properties"]), keys(&translation["warnings"][0]));
    let source = &schemas["TranslateResponse"]["properties"]["source_map"]["items"]["properties"];
    assert_eq!(keys(source), keys(&translation["source_map"][0]), "a dwell entry has every member");
    assert_eq!(
        keys(&schemas["Waypoint"]["properties"]),
        keys(
            &serde_json::json!({"pose":0,"move":0,"center":0,"normal":0,"turns":0,"radius_tolerance":0,"feed":0,"blend_tolerance":0,"dwell":0})
        )
    );
    let plan_sample = &schemas["PlanResponse"]["properties"]["samples"]["items"]["properties"];
    let mut plan_sample_keys = keys(&plan["samples"][0]);
    plan_sample_keys.extend(motor);
    assert_eq!(keys(plan_sample), plan_sample_keys);
    assert_eq!(keys(&schemas["PlanResponse"]["properties"]["checks"]["properties"]), keys(&plan["checks"]));
    let piece = &plan["trajectory"]["pieces"][0];
    assert_eq!(keys(&schemas["Piece"]["properties"]), keys(piece));
    let phase_schema = &schemas["Piece"]["properties"]["phases"]["items"];
    assert_eq!(keys(&phase_schema["properties"]), keys(&piece["phases"][0]));
    let binding = piece["phases"].as_array().unwrap().iter().find_map(|p| p["binding"].as_object()).unwrap();
    assert_eq!(keys(&schemas["Binding"]["properties"]), binding.keys().cloned().collect());
    // The documented enums hold the values the answers and the wire types use.
    let plan_request = &schemas["PlanRequest"]["properties"];
    assert_eq!(plan_request["timing"]["enum"], serde_json::json!(["machine", "coordinate"]));
    assert_eq!(plan_request["timing"]["default"], "machine");
    assert_eq!(
        schemas["PlanResponse"]["properties"]["timing"]["enum"],
        serde_json::json!(["machine", "coordinate"])
    );
    assert!(plan_request["limits"]["required"].as_array().unwrap().is_empty(), "limits' fields are optional");
    assert!(
        !schemas["PlanRequest"]["required"].as_array().unwrap().contains(&serde_json::json!("limits")),
        "limits is optional"
    );
    assert_eq!(plan_request["slider_limits"]["properties"]["force"]["exclusiveMinimum"], 0);
    assert_eq!(
        keys(&plan_request["slider_limits"]["properties"]),
        ["acceleration", "force", "jerk", "velocity"].map(String::from).into()
    );
    let limit_enum = &schemas["Binding"]["properties"]["limit"]["enum"];
    assert_eq!(*limit_enum, serde_json::json!(["velocity", "acceleration", "jerk", "force"]));
    assert_eq!(
        schemas["Binding"]["properties"]["source"]["enum"],
        serde_json::json!(["coordinate", "feed", "slider"])
    );
    // A problem with every member: a plan rejected for its violations.
    let reject = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0.5]}],"timing":"coordinate",
        "limits":{"velocity":[0.1,0.1,0.1,100,100,100],"acceleration":[1,1,1,1000,1000,1000]},"on_violation":"reject"}"#;
    let problem = post(&s.url("/v1/plan"), reject).await.json();
    let gcode_problem = post(&s.url("/v1/gcode/translate"), r#"{"gcode":"G21 G0 X#1"}"#).await.json();
    let mut all = keys(&problem);
    all.extend(keys(&gcode_problem));
    assert_eq!(keys(&schemas["Problem"]["properties"]), all);
    s.stop().await;
}

/// One `curl` line of the README: method, path, body, expected status.
#[derive(Debug)]
pub(crate) struct Curl {
    pub(crate) method: String,
    pub(crate) path: String,
    pub(crate) body: Option<String>,
    pub(crate) status: u16,
}

/// The `curl` commands of the README's service section. Rules (the README states them): one
/// command per line, the URL `http://127.0.0.1:8080/...`, a body as `-d '...'`, and a comment
/// `# -> NNN` where the expected status is not 200.
pub(crate) fn readme_curls() -> Vec<Curl> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("## Service (HTTP/JSON and gRPC)").expect("the README has a service section");
    let section = &readme[start..];
    let end = section[3..].find("\n## ").map_or(section.len(), |i| i + 3);
    let mut out = Vec::new();
    for line in section[..end].lines().map(str::trim).filter(|l| l.starts_with("curl ")) {
        let url_at = line.find("http://127.0.0.1:8080").unwrap_or_else(|| panic!("no URL in {line}"));
        let url = line[url_at..].split_whitespace().next().unwrap().trim_matches('\'').trim_matches('"');
        let path = url["http://127.0.0.1:8080".len()..].to_string();
        let body = line.find("-d '").map(|i| {
            let rest = &line[i + 4..];
            rest[..rest.find('\'').expect("closing quote")].to_string()
        });
        let method = match line.find("-X ") {
            Some(i) => line[i + 3..].split_whitespace().next().unwrap().to_string(),
            None if body.is_some() => "POST".into(),
            None => "GET".into(),
        };
        let status =
            line.find("# -> ").map_or(200, |i| line[i + 5..i + 8].parse().expect("a status after # ->"));
        out.push(Curl { method, path, body, status });
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_curl_examples_run() {
    let curls = readme_curls();
    assert!(curls.len() >= 9, "found only {} curl examples", curls.len());
    let s = start_default().await;
    for c in &curls {
        let reply = http(&c.method, &s.url(&c.path), c.body.clone().map(String::into_bytes)).await;
        assert_eq!(
            reply.status,
            c.status,
            "README: curl {} {} {:?}: {}",
            c.method,
            c.path,
            c.body,
            reply.text()
        );
    }
    // Every route has an example.
    for (method, template) in hexaslide::service::http::ROUTES {
        let prefix = template.split('{').next().unwrap();
        assert!(
            curls.iter().any(|c| c.method == *method
                && (c.path == *template
                    || (template.contains('{')
                        && c.path.starts_with(prefix)
                        && c.path.len() > prefix.len()))),
            "the README has no curl example for {method} {template}"
        );
    }
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// 4. Shutdown and configuration
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_drains_in_flight_requests() {
    let mut config = Config::default();
    config.shutdown.drain_delay_ms = 300;
    let s = start(config).await;
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{}", s.grpc))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    let slow = format!(r#"{{"samples":[{}]}}"#, circle_samples(300));
    let url = s.url("/v1/evaluate");
    let in_flight = tokio::spawn(async move { post(&url, &slow).await });
    tokio::time::sleep(Duration::from_millis(30)).await;
    let ready_url = s.url("/readyz");
    let Running { stop, done, .. } = s;
    stop.unwrap().send(()).unwrap();
    tokio::time::sleep(Duration::from_millis(50)).await;
    // Draining: not ready, NOT_SERVING, and the request in flight still completes.
    let r = get(&ready_url).await;
    assert_eq!((r.status, r.json()), (503, serde_json::json!({ "status": "draining" })));
    let h = health.check(tonic_health::pb::HealthCheckRequest { service: String::new() }).await.unwrap();
    assert_eq!(h.into_inner().status(), tonic_health::pb::health_check_response::ServingStatus::NotServing);
    let reply = in_flight.await.unwrap();
    assert_eq!(reply.status, 200, "the in-flight request is answered");
    assert_eq!(reply.json()["samples"].as_array().unwrap().len(), 300);
    tokio::time::timeout(Duration::from_secs(10), done).await.expect("stops").unwrap().unwrap();
}

#[test]
fn configuration_file_and_environment() {
    let text = r#"
        http = "0.0.0.0:9000"
        grpc = "0.0.0.0:9001"
        robot_dir = "robots"
        reflection = false
        log_format = "json"
        [limits]
        body_bytes = 1000
        max_samples = 5
        timeout_ms = 100
        workers = 3
        max_pending = 7
        [shutdown]
        drain_delay_ms = 5
        timeout_ms = 50
    "#;
    let c = Config::from_toml_str(text).expect("valid");
    assert_eq!(c.http, "0.0.0.0:9000".parse().unwrap());
    assert_eq!((c.limits.max_samples, c.limits.worker_count(), c.shutdown.timeout_ms), (5, 3, 50));
    assert!(!c.reflection);
    // Defaults need no file.
    let d = Config::from_toml_str("").unwrap();
    assert_eq!(d, Config::default());
    assert_eq!((d.http.to_string(), d.grpc.to_string()), ("127.0.0.1:8080".into(), "127.0.0.1:50051".into()));
    // Errors name the field.
    let e = Config::from_toml_str("[limits]\nmax_sample = 3\n").unwrap_err();
    assert_eq!(e.field, "limits.max_sample", "{e}");
    assert!(e.message.contains("max_sample"), "{e}");
    let e = Config::from_toml_str("[limits]\nmax_samples = \"many\"\n").unwrap_err();
    assert_eq!(e.field, "limits.max_samples", "{e}");
    // Environment overrides.
    let mut c = Config::default();
    let env = |k: &str| match k {
        "HEXASLIDE_HTTP" => Some("127.0.0.1:1234".to_string()),
        "HEXASLIDE_MAX_SAMPLES" => Some("42".to_string()),
        "HEXASLIDE_LOG_FORMAT" => Some("json".to_string()),
        _ => None,
    };
    c.apply_env(env).unwrap();
    assert_eq!((c.http.port(), c.limits.max_samples), (1234, 42));
    let err = c.apply_env(|k| (k == "HEXASLIDE_TIMEOUT_MS").then(|| "soon".to_string())).unwrap_err();
    assert!(err.to_string().contains("HEXASLIDE_TIMEOUT_MS"), "{err}");
    // Zero limits are refused.
    let mut z = Config::default();
    z.limits.max_samples = 0;
    assert!(z.validate().unwrap_err().to_string().contains("limits.max_samples"));
    // A relative robot_dir is relative to the file; a bad robot file names itself.
    let dir = std::env::temp_dir().join(format!("hexaslide-service-config-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    std::fs::write(dir.join("service.toml"), "robot_dir = \"robots\"\n").unwrap();
    std::fs::write(dir.join("robots/bad.toml"), "name = \"bad\"\n").unwrap();
    let c = Config::from_file(&dir.join("service.toml")).unwrap();
    assert_eq!(c.robot_dir.as_deref(), Some(dir.join("robots").as_path()));
    let err = c.load_robots().unwrap_err().to_string();
    assert!(err.contains("bad.toml") && err.contains("missing field"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Not a check: the figures of the README's service speed table.
/// `cargo test --release --test integration wire_sizes -- --ignored --nocapture`
#[test]
#[ignore = "a measurement; run it in release with --ignored --nocapture"]
fn wire_sizes_and_encode_times_of_a_10000_sample_answer() {
    use prost::Message;
    let text = format!(r#"{{"samples":[{}]}}"#, circle_samples(10_000));
    let req: EvaluateRequest = api::from_json(&text).unwrap();
    let best = |f: &mut dyn FnMut()| {
        (0..5)
            .map(|_| {
                let t = std::time::Instant::now();
                f();
                t.elapsed()
            })
            .min()
            .unwrap()
    };
    let mut resp = None;
    let compute = best(&mut || resp = Some(api::evaluate(&Robots::builtin(), &req, usize::MAX).unwrap()));
    let resp = resp.unwrap();
    let mut json = Vec::new();
    let json_encode = best(&mut || json = serde_json::to_vec(&resp).unwrap());
    let json_decode = best(&mut || {
        serde_json::from_slice::<api::EvaluateResponse>(&json).unwrap();
    });
    let mut proto = Vec::new();
    let proto_encode =
        best(&mut || proto = hexaslide::service::convert::evaluate_response(&resp).encode_to_vec());
    let proto_decode = best(&mut || {
        pb::EvaluateResponse::decode(proto.as_slice()).unwrap();
    });
    println!("10,000-sample evaluate answer (friction and contributions on): computed in {compute:?}");
    println!("  JSON:     {} bytes, encode {json_encode:?}, decode {json_decode:?}", json.len());
    println!(
        "  protobuf: {} bytes, encode {proto_encode:?} (conversion included), decode {proto_decode:?}",
        proto.len()
    );
    // A plan of about 10,000 samples: ten waypoints, 1 kHz.
    let plan_text = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.05,0,0.93,0,0,0]},{"pose":[0.05,0.05,0.93,0,0,0]},
        {"pose":[0,0.05,0.93,0,0,0]},{"pose":[-0.05,0.05,0.93,0,0,0]},{"pose":[-0.05,0,0.93,0,0,0]},{"pose":[-0.05,-0.05,0.93,0,0,0]},
        {"pose":[0,-0.05,0.93,0,0,0]},{"pose":[0.05,-0.05,0.93,0,0,0]},{"pose":[0.05,0,0.93,0,0,0]}],
        "timing":"coordinate","limits":{"velocity":[0.049,0.049,0.049,1,1,1],"acceleration":[0.5,0.5,0.5,5,5,5]}}"#;
    let plan_req: api::plan::PlanRequest = api::from_json(plan_text).unwrap();
    let mut plan = None;
    let plan_compute =
        best(&mut || plan = Some(api::plan::run_plan(&Robots::builtin(), &plan_req, 1_000_000).unwrap()));
    let plan = plan.unwrap();
    let plan_json_encode = best(&mut || json = serde_json::to_vec(&plan).unwrap());
    let plan_proto_encode =
        best(&mut || proto = hexaslide::service::convert::plan_response(&plan).encode_to_vec());
    println!("{}-sample plan answer: planned in {plan_compute:?}", plan.samples.len());
    println!("  JSON:     {} bytes, encode {plan_json_encode:?}", json.len());
    println!("  protobuf: {} bytes, encode {plan_proto_encode:?} (conversion included)", proto.len());
}

/// Every answer names the replica that gave it (`x-hexaslide-instance`: the host name, a
/// container's id under Docker), on both wires and for errors too, so that a client behind a
/// load balancer can tell who answered (docker/test.sh counts answers per replica with it).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_answer_names_the_replica() {
    let s = start_default().await;
    let expected = hexaslide::service::telemetry::instance().expect("a usable host name").clone();
    for reply in [get(&s.url("/healthz")).await, post(&s.url("/v1/evaluate"), "{}").await] {
        assert_eq!(reply.headers.get("x-hexaslide-instance"), Some(&expected), "HTTP {}", reply.status);
    }
    let want = expected.to_str().ok();
    let client = s.client().await;
    let ok = client.raw().list_robots(pb::ListRobotsRequest {}).await.expect("ListRobots");
    assert_eq!(ok.metadata().get("x-hexaslide-instance").and_then(|v| v.to_str().ok()), want);
    let err = client.raw().get_robot(pb::GetRobotRequest { name: "nope".into() }).await.unwrap_err();
    assert_eq!(err.code(), Code::NotFound);
    assert_eq!(err.metadata().get("x-hexaslide-instance").and_then(|v| v.to_str().ok()), want);
    s.stop().await;
}
