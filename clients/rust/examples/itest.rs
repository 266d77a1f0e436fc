//! Integration-test driver for a HexaSlide deployment behind a load balancer (the compose
//! stack of `docker/`): it talks gRPC (through `hexaslide-client`) and HTTP/1.1 JSON (a small
//! keep-alive client over a plain socket) to the balancer, and tells which replica answered
//! each call from the `x-hexaslide-instance` header every answer carries.
//!
//! Two modes, both bounded in requests and time:
//!
//! - `--smoke`: every call once over each wire (robots, the mounted robot file, evaluate, fk,
//!   plan, PlanStream, health, readiness, metrics, OpenAPI, errors with their field), the
//!   gRPC and HTTP answers compared number for number. Ends with `smoke: N passed, M failed`.
//! - stream (the default): `--requests N` one-sample Evaluate calls per wire, at most `--rate`
//!   per second per wire, from `--concurrency` callers per wire, with no retries in the
//!   client: what it counts is what the balancer delivered. Prints `progress` lines about
//!   every second, then per wire the successes, the failures (first messages), the latency
//!   percentiles and the answers per replica. Every answer must carry the same forces
//!   (bit for bit, across replicas and wires).
//!
//! A token for a server with `[auth] tokens_file` comes from the environment variable
//! `HEXASLIDE_TOKEN`, or from the file named by `HEXASLIDE_TOKEN_FILE` (so it is not on the
//! command line): sent as `Authorization: Bearer` on HTTP and as `authorization` metadata on
//! gRPC.
//!
//! Exit status 0 when failures <= `--max-failures` (default 0) and at least
//! `--expect-instances` replicas (default 1) answered on each wire, else 1.
//!
//! ```sh
//! itest --grpc http://lb:50051 --http lb:8080 --robot demo-hexaglide --smoke
//! itest --grpc http://lb:50051 --http lb:8080 --requests 2000 --rate 200 --concurrency 4
//! ```

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hexaslide_client::{Client, ClientConfig, Code, pb};

const HOME: [f64; 6] = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];
const INSTANCE: &str = "x-hexaslide-instance";
/// Hard caps, whatever the flags say.
const MAX_REQUESTS: u64 = 100_000;
const MAX_SECONDS: u64 = 600;

#[derive(Debug, Clone)]
struct Args {
    grpc: String,
    http: String,
    robot: String,
    smoke: bool,
    requests: u64,
    rate: f64,
    concurrency: usize,
    deadline: Duration,
    timeout: Duration,
    max_failures: u64,
    expect_instances: usize,
}

fn usage() -> ! {
    eprintln!(
        "usage: itest [--grpc URL] [--http HOST:PORT] [--robot NAME] [--smoke]\n             \
         [--requests N] [--rate PER_S] [--concurrency C] [--deadline-s S] [--timeout-s S]\n             \
         [--max-failures F] [--expect-instances K]"
    );
    std::process::exit(2)
}

fn parse_args() -> Args {
    let mut a = Args {
        grpc: "http://127.0.0.1:50051".into(),
        http: "127.0.0.1:8080".into(),
        robot: "paper".into(),
        smoke: false,
        requests: 1000,
        rate: 200.0,
        concurrency: 4,
        deadline: Duration::from_secs(120),
        timeout: Duration::from_secs(10),
        max_failures: 0,
        expect_instances: 1,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "--smoke" {
            a.smoke = true;
            continue;
        }
        if flag == "--help" || flag == "-h" {
            usage();
        }
        let Some(v) = it.next() else { usage() };
        let num = |v: &str| -> f64 {
            v.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0).unwrap_or_else(|| {
                eprintln!("{flag}: not a number >= 0: {v}");
                usage()
            })
        };
        match flag.as_str() {
            "--grpc" => a.grpc = v,
            "--http" => a.http = v,
            "--robot" => a.robot = v,
            "--requests" => a.requests = (num(&v) as u64).min(MAX_REQUESTS),
            "--rate" => a.rate = num(&v).max(0.1),
            "--concurrency" => a.concurrency = (num(&v) as usize).clamp(1, 64),
            "--deadline-s" => a.deadline = Duration::from_secs_f64(num(&v).min(MAX_SECONDS as f64)),
            "--timeout-s" => a.timeout = Duration::from_secs_f64(num(&v).clamp(0.1, 120.0)),
            "--max-failures" => a.max_failures = num(&v) as u64,
            "--expect-instances" => a.expect_instances = num(&v) as usize,
            _ => usage(),
        }
    }
    a
}

fn main() -> std::process::ExitCode {
    let args = parse_args();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("a tokio runtime");
    let ok = if args.smoke { rt.block_on(smoke(&args)) } else { rt.block_on(stream(&args)) };
    if ok { std::process::ExitCode::SUCCESS } else { std::process::ExitCode::from(1) }
}

// ---------------------------------------------------------------------------------------------
// HTTP/1.1 over a plain socket (keep-alive, Content-Length or chunked answers)
// ---------------------------------------------------------------------------------------------

/// The access token: `HEXASLIDE_TOKEN`, else the first line of the file `HEXASLIDE_TOKEN_FILE`
/// (the compose stack mounts the client secrets and names the token file), if any.
fn token() -> Option<String> {
    std::env::var("HEXASLIDE_TOKEN").ok().filter(|t| !t.trim().is_empty()).or_else(|| {
        let path = std::env::var_os("HEXASLIDE_TOKEN_FILE")?;
        let text = std::fs::read_to_string(path).ok()?;
        text.lines().next().map(|l| l.trim().to_string()).filter(|t| !t.is_empty())
    })
}

struct HttpReply {
    status: u16,
    headers: Vec<(String, String)>,
    body: String,
}

impl HttpReply {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(k, _)| k.eq_ignore_ascii_case(name)).map(|(_, v)| v.as_str())
    }
}

struct HttpConn {
    host: String,
    timeout: Duration,
    conn: Option<BufReader<TcpStream>>,
}

impl HttpConn {
    fn new(host: &str, timeout: Duration) -> Self {
        Self { host: host.to_string(), timeout, conn: None }
    }

    fn connect(&self) -> Result<BufReader<TcpStream>, String> {
        let addr = self
            .host
            .to_socket_addrs()
            .map_err(|e| format!("resolving {}: {e}", self.host))?
            .next()
            .ok_or_else(|| format!("{}: no address", self.host))?;
        let s =
            TcpStream::connect_timeout(&addr, self.timeout).map_err(|e| format!("connect {addr}: {e}"))?;
        s.set_read_timeout(Some(self.timeout)).map_err(|e| e.to_string())?;
        s.set_write_timeout(Some(self.timeout)).map_err(|e| e.to_string())?;
        let _ = s.set_nodelay(true);
        Ok(BufReader::new(s))
    }

    /// One request; on any error the connection is dropped (the next call reconnects) and the
    /// error is returned: no retry here.
    fn request(&mut self, method: &str, path: &str, body: Option<&str>) -> Result<HttpReply, String> {
        let r = self.try_request(method, path, body);
        if r.is_err() {
            self.conn = None;
        }
        r
    }

    fn try_request(&mut self, method: &str, path: &str, body: Option<&str>) -> Result<HttpReply, String> {
        if self.conn.is_none() {
            self.conn = Some(self.connect()?);
        }
        let conn = self.conn.as_mut().expect("connected");
        let body = body.unwrap_or("");
        let auth = token().map(|t| format!("Authorization: Bearer {t}\r\n")).unwrap_or_default();
        let head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\n{auth}Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            self.host,
            body.len()
        );
        let s = conn.get_mut();
        s.write_all(head.as_bytes())
            .and_then(|()| s.write_all(body.as_bytes()))
            .map_err(|e| format!("send: {e}"))?;

        let mut line = String::new();
        if conn.read_line(&mut line).map_err(|e| format!("read status: {e}"))? == 0 {
            return Err("connection closed before an answer".into());
        }
        let status: u16 = line
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| format!("bad status line {line:?}"))?;
        let mut headers = Vec::new();
        loop {
            let mut h = String::new();
            if conn.read_line(&mut h).map_err(|e| format!("read header: {e}"))? == 0 {
                return Err("connection closed in the headers".into());
            }
            let h = h.trim_end();
            if h.is_empty() {
                break;
            }
            if let Some((k, v)) = h.split_once(':') {
                headers.push((k.trim().to_string(), v.trim().to_string()));
            }
        }
        let get =
            |name: &str| headers.iter().find(|(k, _)| k.eq_ignore_ascii_case(name)).map(|(_, v)| v.clone());
        let mut raw = Vec::new();
        if get("transfer-encoding").is_some_and(|v| v.eq_ignore_ascii_case("chunked")) {
            loop {
                let mut size = String::new();
                conn.read_line(&mut size).map_err(|e| format!("read chunk size: {e}"))?;
                let n = usize::from_str_radix(size.trim().split(';').next().unwrap_or(""), 16)
                    .map_err(|_| format!("bad chunk size {size:?}"))?;
                let mut chunk = vec![0; n + 2];
                conn.read_exact(&mut chunk).map_err(|e| format!("read chunk: {e}"))?;
                if n == 0 {
                    break;
                }
                raw.extend_from_slice(&chunk[..n]);
            }
        } else if let Some(n) = get("content-length") {
            let n: usize = n.parse().map_err(|_| format!("bad content-length {n:?}"))?;
            raw.resize(n, 0);
            conn.read_exact(&mut raw).map_err(|e| format!("read body: {e}"))?;
        } else {
            conn.read_to_end(&mut raw).map_err(|e| format!("read body: {e}"))?;
            self.conn = None;
        }
        if get("connection").is_some_and(|v| v.eq_ignore_ascii_case("close")) {
            self.conn = None;
        }
        Ok(HttpReply { status, headers, body: String::from_utf8_lossy(&raw).into_owned() })
    }
}

/// The numbers of the first JSON array after `"key":` in `json` (enough for the flat arrays of
/// the evaluate answer; no JSON library in this crate's dependencies).
fn json_numbers(json: &str, key: &str) -> Option<Vec<f64>> {
    let pat = format!("\"{key}\":[");
    let start = json.find(&pat)? + pat.len();
    let end = start + json[start..].find(']')?;
    json[start..end].split(',').map(|x| x.trim().parse::<f64>().ok()).collect()
}

fn evaluate_body(robot: &str) -> String {
    format!(
        "{{\"robot\":\"{robot}\",\"contributions\":false,\"samples\":[{{\"t\":0,\"pose\":[{}]}}]}}",
        HOME.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
    )
}

fn evaluate_request(robot: &str) -> pb::EvaluateRequest {
    pb::EvaluateRequest {
        robot: hexaslide_client::robot_named(robot),
        contributions: Some(false),
        samples: vec![hexaslide_client::sample(0.0, HOME)],
        ..Default::default()
    }
}

fn plan_request(robot: &str) -> pb::PlanRequest {
    let mut far = HOME;
    far[0] = 0.05;
    pb::PlanRequest {
        robot: hexaslide_client::robot_named(robot),
        waypoints: vec![
            pb::Waypoint { pose: HOME.to_vec(), ..Default::default() },
            pb::Waypoint { pose: far.to_vec(), ..Default::default() },
            pb::Waypoint {
                pose: HOME.to_vec(),
                r#move: pb::Move::Arc as i32,
                center: vec![0.025, 0.0, HOME[2]],
                ..Default::default()
            },
        ],
        limits: Some(pb::PoseLimits {
            velocity: vec![0.1, 0.1, 0.1, 1.0, 1.0, 1.0],
            acceleration: vec![1.0, 1.0, 1.0, 10.0, 10.0, 10.0],
            ..Default::default()
        }),
        sample_period: Some(0.01),
        chunk_samples: Some(20),
        ..Default::default()
    }
}

fn plan_body(robot: &str) -> String {
    format!(
        "{{\"robot\":\"{robot}\",\"waypoints\":[{{\"pose\":[0,0,{z:?},0,0,0]}},{{\"pose\":[0.05,0,{z:?},0,0,0]}},\
         {{\"pose\":[0,0,{z:?},0,0,0],\"move\":\"arc\",\"center\":[0.025,0,{z:?}]}}],\
         \"limits\":{{\"velocity\":[0.1,0.1,0.1,1,1,1],\"acceleration\":[1,1,1,10,10,10]}},\"sample_period\":0.01}}",
        z = HOME[2]
    )
}

// ---------------------------------------------------------------------------------------------
// Smoke: every call once on each wire
// ---------------------------------------------------------------------------------------------

struct Tally {
    passed: u32,
    failed: u32,
}

impl Tally {
    fn check(&mut self, name: &str, r: Result<String, String>) {
        match r {
            Ok(note) => {
                self.passed += 1;
                println!("ok   {name}{}{note}", if note.is_empty() { "" } else { ": " });
            }
            Err(e) => {
                self.failed += 1;
                println!("FAIL {name}: {e}");
            }
        }
    }
}

fn instance_of<T>(r: &tonic::Response<T>) -> String {
    r.metadata().get(INSTANCE).and_then(|v| v.to_str().ok()).unwrap_or("?").to_string()
}

async fn smoke(a: &Args) -> bool {
    let mut t = Tally { passed: 0, failed: 0 };
    let config = ClientConfig { timeout: Some(a.timeout), token: token(), ..Default::default() };
    let client = match Client::connect_with(a.grpc.clone(), &config).await {
        Ok(c) => Some(c),
        Err(e) => {
            t.check("grpc connect", Err(e.to_string()));
            None
        }
    };
    let mut grpc_force = None;
    if let Some(c) = &client {
        let robot = a.robot.clone();
        t.check(
            "grpc ListRobots",
            c.robots().await.map_err(|s| s.to_string()).and_then(|names| {
                if names.contains(&robot) && names.iter().any(|n| n == "paper") {
                    Ok(format!("{names:?}"))
                } else {
                    Err(format!("{names:?} lacks {robot:?} or \"paper\""))
                }
            }),
        );
        t.check(
            "grpc GetRobot",
            c.get_robot(robot.clone()).await.map_err(|s| s.to_string()).and_then(|r| {
                if r.name == robot { Ok(String::new()) } else { Err(format!("answered robot {:?}", r.name)) }
            }),
        );
        let r = c.raw().evaluate(evaluate_request(&robot)).await;
        t.check(
            "grpc Evaluate",
            r.map_err(|s| s.to_string()).and_then(|r| {
                let who = instance_of(&r);
                let e = r.into_inner();
                let s = e.samples.first().ok_or("no sample")?;
                if s.force.len() != 6 || !s.force.iter().all(|f| f.is_finite()) {
                    return Err(format!("force {:?}", s.force));
                }
                grpc_force = Some((s.force.clone(), s.slider_position.clone()));
                Ok(format!("force {:?} N (replica {who})", s.force))
            }),
        );
        if let Some((_, lambda)) = &grpc_force {
            let fk = c
                .fk(pb::FkRequest {
                    robot: hexaslide_client::robot_named(robot.clone()),
                    slider_position: lambda.clone(),
                    ..Default::default()
                })
                .await;
            t.check(
                "grpc ForwardKinematics",
                fk.map_err(|s| s.to_string()).and_then(|f| {
                    let err = f.pose.iter().zip(HOME).map(|(p, h)| (p - h).abs()).fold(0.0, f64::max);
                    if err < 1e-9 {
                        Ok(format!("home again within {err:e}"))
                    } else {
                        Err(format!("pose {:?}", f.pose))
                    }
                }),
            );
        }
        let plan = c.plan(plan_request(&robot)).await;
        let plan_count = plan.as_ref().ok().map(|p| p.sample_count);
        t.check(
            "grpc Plan",
            plan.map_err(|s| s.to_string()).map(|p| format!("{} samples, {} s", p.sample_count, p.duration)),
        );
        let streamed = match c.plan_stream(plan_request(&robot)).await {
            Ok(s) => hexaslide_client::collect_plan(s).await.map_err(|s| s.to_string()),
            Err(s) => Err(s.to_string()),
        };
        t.check(
            "grpc PlanStream",
            streamed.and_then(|(h, cols)| {
                if Some(h.sample_count) == plan_count && cols.t.len() as u64 == h.sample_count {
                    Ok(format!("{} samples in chunks of 20", h.sample_count))
                } else {
                    Err(format!(
                        "header {} samples, {} received, Plan said {plan_count:?}",
                        h.sample_count,
                        cols.t.len()
                    ))
                }
            }),
        );
        let bad = pb::EvaluateRequest {
            samples: vec![pb::SampleIn { pose: vec![0.0; 5], ..Default::default() }],
            ..Default::default()
        };
        t.check(
            "grpc invalid request",
            match c.evaluate(bad).await {
                Ok(_) => Err("accepted a 5-number pose".into()),
                Err(s)
                    if s.code() == Code::InvalidArgument
                        && hexaslide_client::bad_field(&s).as_deref() == Some("samples[0].pose") =>
                {
                    Ok("INVALID_ARGUMENT on samples[0].pose".into())
                }
                Err(s) => {
                    Err(format!("{:?} {} {:?}", s.code(), s.message(), hexaslide_client::bad_field(&s)))
                }
            },
        );
        t.check(
            "grpc unknown robot",
            match c.evaluate(evaluate_request("no-such-robot")).await {
                Err(s) if s.code() == Code::NotFound => Ok("NOT_FOUND".into()),
                other => Err(format!("{:?}", other.map(|_| ()))),
            },
        );
    }

    // HTTP/JSON.
    let host = a.http.clone();
    let robot = a.robot.clone();
    let timeout = a.timeout;
    let (http_results, http_force) = tokio::task::spawn_blocking(move || {
        let mut c = HttpConn::new(&host, timeout);
        let mut out: Vec<(String, Result<String, String>)> = Vec::new();
        let mut force = None;
        let robot_q = format!("\"{robot}\"");
        let eval = evaluate_body(&robot);
        let plan = plan_body(&robot);
        let bad = "{\"samples\":[{\"pose\":[0,0,0.93,0,0]}]}";
        let fk = "{\"slider_position\":[0.35,0.35,0.35,0.35,0.35,0.35]}";
        let robot_path = format!("/v1/robots/{robot}");
        let cases: [(&str, &str, Option<&str>, u16, &str); 10] = [
            ("GET", "/healthz", None, 200, "ok"),
            ("GET", "/readyz", None, 200, "ready"),
            ("GET", "/v1/robots", None, 200, &robot_q),
            ("GET", &robot_path, None, 200, &robot_q),
            ("POST", "/v1/evaluate", Some(&eval), 200, "\"force\""),
            ("POST", "/v1/fk", Some(fk), 200, "\"pose\""),
            ("POST", "/v1/plan", Some(&plan), 200, "\"sample_count\""),
            ("GET", "/openapi.json", None, 200, "\"openapi\""),
            ("GET", "/metrics", None, 200, "hexaslide_requests_total"),
            ("POST", "/v1/evaluate", Some(bad), 400, "\"field\":\"samples[0].pose\""),
        ];
        for (method, path, body, status, needle) in cases {
            let r = c.request(method, path, body).and_then(|r| {
                let head = r.body.chars().take(200).collect::<String>();
                if r.status != status {
                    return Err(format!("status {} (want {status}): {head}", r.status));
                }
                if !r.body.contains(needle) {
                    return Err(format!("no {needle:?} in {head}"));
                }
                if status >= 400 && r.header("content-type") != Some("application/problem+json") {
                    return Err(format!("content-type {:?}", r.header("content-type")));
                }
                Ok(r)
            });
            let name = format!("http {method} {path} -> {status}");
            match r {
                Ok(r) => {
                    if path == "/v1/evaluate" && status == 200 {
                        force = json_numbers(&r.body, "force");
                    }
                    out.push((name, Ok(format!("replica {}", r.header(INSTANCE).unwrap_or("?")))));
                }
                Err(e) => out.push((name, Err(e))),
            }
        }
        (out, force)
    })
    .await
    .expect("the HTTP checks do not panic");
    for (name, r) in http_results {
        t.check(&name, r);
    }
    if let Some((g, _)) = &grpc_force {
        t.check(
            "gRPC and HTTP forces identical",
            match &http_force {
                Some(h) if h.iter().zip(g).all(|(a, b)| a.to_bits() == b.to_bits()) && h.len() == g.len() => {
                    Ok("bit for bit".into())
                }
                other => Err(format!("gRPC {g:?}, HTTP {other:?}")),
            },
        );
    }
    println!("smoke: {} passed, {} failed", t.passed, t.failed);
    t.failed == 0
}

// ---------------------------------------------------------------------------------------------
// Stream: N paced requests per wire, no client retries
// ---------------------------------------------------------------------------------------------

#[derive(Default)]
struct WireStats {
    ok: u64,
    failed: u64,
    latencies: Vec<Duration>,
    by_instance: BTreeMap<String, u64>,
    errors: BTreeMap<String, u64>,
    mismatches: u64,
}

impl WireStats {
    fn record(
        &mut self,
        r: Result<(String, Vec<f64>), String>,
        took: Duration,
        reference: &Mutex<Option<Vec<f64>>>,
    ) {
        match r {
            Ok((who, force)) => {
                let mut reference = reference.lock().expect("not poisoned");
                let same = match reference.as_ref() {
                    None => {
                        *reference = Some(force);
                        true
                    }
                    Some(f) => {
                        f.len() == force.len()
                            && f.iter().zip(&force).all(|(a, b)| a.to_bits() == b.to_bits())
                    }
                };
                if same {
                    self.ok += 1;
                    self.latencies.push(took);
                    *self.by_instance.entry(who).or_default() += 1;
                } else {
                    self.failed += 1;
                    self.mismatches += 1;
                    *self.errors.entry(format!("different forces from replica {who}")).or_default() += 1;
                }
            }
            Err(e) => {
                self.failed += 1;
                *self.errors.entry(e).or_default() += 1;
            }
        }
    }

    fn merge(&mut self, o: WireStats) {
        self.ok += o.ok;
        self.failed += o.failed;
        self.mismatches += o.mismatches;
        self.latencies.extend(o.latencies);
        for (k, v) in o.by_instance {
            *self.by_instance.entry(k).or_default() += v;
        }
        for (k, v) in o.errors {
            *self.errors.entry(k).or_default() += v;
        }
    }

    fn report(&mut self, wire: &str, requests: u64) {
        self.latencies.sort();
        let pct = |p: f64| -> f64 {
            if self.latencies.is_empty() {
                return 0.0;
            }
            let i = ((self.latencies.len() as f64 * p) as usize).min(self.latencies.len() - 1);
            self.latencies[i].as_secs_f64() * 1e3
        };
        let not_sent = requests.saturating_sub(self.ok + self.failed);
        println!(
            "{wire}: {requests} requests: {} ok, {} failed, {not_sent} not sent (deadline); latency p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
            self.ok,
            self.failed,
            pct(0.5),
            pct(0.99),
            pct(1.0)
        );
        let replicas: Vec<String> = self.by_instance.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!("{wire}: answered by {} replicas: {}", self.by_instance.len(), replicas.join(" "));
        for (e, n) in self.errors.iter().take(5) {
            println!("{wire}: error x{n}: {e}");
        }
    }
}

struct Shared {
    next: AtomicU64,
    done: AtomicU64,
    failed: AtomicU64,
    stop: AtomicBool,
}

impl Shared {
    fn new() -> Arc<Self> {
        Arc::new(Self {
            next: AtomicU64::new(0),
            done: AtomicU64::new(0),
            failed: AtomicU64::new(0),
            stop: AtomicBool::new(false),
        })
    }

    /// The next request's index and when to send it (paced), or None when all are taken or
    /// the deadline passed.
    fn take(&self, a: &Args, start: Instant) -> Option<Instant> {
        if self.stop.load(Ordering::Relaxed) {
            return None;
        }
        let n = self.next.fetch_add(1, Ordering::Relaxed);
        if n >= a.requests {
            return None;
        }
        let at = start + Duration::from_secs_f64(n as f64 / a.rate);
        (at < start + a.deadline).then_some(at)
    }

    fn finish(&self, ok: bool) {
        self.done.fetch_add(1, Ordering::Relaxed);
        if !ok {
            self.failed.fetch_add(1, Ordering::Relaxed);
        }
    }
}

async fn stream(a: &Args) -> bool {
    let start = Instant::now();
    let config = ClientConfig { timeout: Some(a.timeout), token: token(), ..Default::default() };
    // One HTTP/2 connection to the balancer, shared by the gRPC callers: the balancer spreads
    // its streams over the replicas.
    let client = match Client::connect_with(a.grpc.clone(), &config).await {
        Ok(c) => c,
        Err(e) => {
            println!("grpc: {e}");
            println!("itest: 0 passed, {} failed", 2 * a.requests);
            return false;
        }
    };
    let grpc_shared = Shared::new();
    let http_shared = Shared::new();
    let reference: Arc<Mutex<Option<Vec<f64>>>> = Arc::new(Mutex::new(None));

    let mut grpc_tasks = Vec::new();
    for _ in 0..a.concurrency {
        let (client, shared, reference, a) =
            (client.clone(), grpc_shared.clone(), reference.clone(), a.clone());
        grpc_tasks.push(tokio::spawn(async move {
            let mut stats = WireStats::default();
            let request = evaluate_request(&a.robot);
            while let Some(at) = shared.take(&a, start) {
                tokio::time::sleep_until(at.into()).await;
                let t = Instant::now();
                let r = client.raw().evaluate(request.clone()).await;
                let r = r.map_err(|s| format!("{:?}: {}", s.code(), s.message())).and_then(|r| {
                    let who = instance_of(&r);
                    let s = r.into_inner().samples.into_iter().next().ok_or("no sample")?;
                    Ok((who, s.force))
                });
                shared.finish(r.is_ok());
                stats.record(r, t.elapsed(), &reference);
            }
            stats
        }));
    }
    let mut http_threads = Vec::new();
    for _ in 0..a.concurrency {
        let (shared, reference, a) = (http_shared.clone(), reference.clone(), a.clone());
        http_threads.push(std::thread::spawn(move || {
            let mut stats = WireStats::default();
            let mut conn = HttpConn::new(&a.http, a.timeout);
            let body = evaluate_body(&a.robot);
            while let Some(at) = shared.take(&a, start) {
                if let Some(wait) = at.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
                let t = Instant::now();
                let r = conn.request("POST", "/v1/evaluate", Some(&body)).and_then(|r| {
                    if r.status != 200 {
                        return Err(format!(
                            "HTTP {}: {}",
                            r.status,
                            r.body.chars().take(120).collect::<String>()
                        ));
                    }
                    let who = r.header(INSTANCE).unwrap_or("?").to_string();
                    let force = json_numbers(&r.body, "force").ok_or("no force in the answer")?;
                    Ok((who, force))
                });
                shared.finish(r.is_ok());
                stats.record(r, t.elapsed(), &reference);
            }
            stats
        }));
    }

    // Progress about every second, until both wires are done (bounded by the deadline plus
    // one request timeout).
    let progress = {
        let (g, h, requests) = (grpc_shared.clone(), http_shared.clone(), a.requests);
        let hard_end = start + a.deadline + a.timeout + Duration::from_secs(5);
        tokio::spawn(async move {
            loop {
                tokio::time::sleep(Duration::from_secs(1)).await;
                let (gd, hd) = (g.done.load(Ordering::Relaxed), h.done.load(Ordering::Relaxed));
                println!(
                    "progress t={:.1}s grpc={gd} http={hd} failed={}",
                    start.elapsed().as_secs_f64(),
                    g.failed.load(Ordering::Relaxed) + h.failed.load(Ordering::Relaxed)
                );
                if (gd >= requests && hd >= requests) || Instant::now() > hard_end {
                    g.stop.store(true, Ordering::Relaxed);
                    h.stop.store(true, Ordering::Relaxed);
                    break;
                }
            }
        })
    };

    let mut grpc = WireStats::default();
    for t in grpc_tasks {
        grpc.merge(t.await.expect("a gRPC caller does not panic"));
    }
    let mut http = tokio::task::spawn_blocking(move || {
        let mut http = WireStats::default();
        for t in http_threads {
            http.merge(t.join().expect("an HTTP caller does not panic"));
        }
        http
    })
    .await
    .expect("joined");
    progress.abort();

    grpc.report("grpc", a.requests);
    http.report("http", a.requests);
    let failed = grpc.failed + http.failed;
    let passed = grpc.ok + http.ok;
    let not_sent = (2 * a.requests).saturating_sub(passed + failed);
    let enough = grpc.by_instance.len() >= a.expect_instances && http.by_instance.len() >= a.expect_instances;
    println!(
        "itest: {passed} passed, {failed} failed ({not_sent} not sent; {:.1} s; failures allowed {}; replicas expected per wire {}{})",
        start.elapsed().as_secs_f64(),
        a.max_failures,
        a.expect_instances,
        if enough { "" } else { ", NOT MET" }
    );
    failed <= a.max_failures && not_sent == 0 && enough
}
