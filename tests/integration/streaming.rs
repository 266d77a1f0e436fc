//! Streamed plans (`POST /v1/plan` with `Accept: text/csv` or `application/x-ndjson`, gRPC
//! `PlanStream`) against the real server on loopback, over real HTTP/1.1: a plan longer than the
//! whole-body sample cap streams with the row count its duration and period give (computed
//! here), with the numbers of the library's whole answer; the Accept negotiation (406 for types
//! the endpoint cannot give); the 413 of a whole body naming the limit, the plan's exact count
//! and the ways out. The server's memory while it streams a long plan is measured by the Python
//! client's tests on the release server (clients/python/tests: the server's peak RSS).

use bytes::Bytes;
use hexaslide::api::{self, Robots};
use hexaslide::service::Config;
use http_body_util::{BodyExt, Full};
use serde_json::Value;

use crate::service::{Running, start};

/// 60 mm along x at 0.5 mm/s and back, coordinate timing: two trapezoids of
/// 0.06/0.0005 + 0.0005/0.01 = 120.05 s each, 240.1 s of motion.
const LONG: &str = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.06,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0]}],
    "timing":"coordinate","limits":{"velocity":[0.0005,0.0005,0.0005,0.01,0.01,0.01],
    "acceleration":[0.01,0.01,0.01,0.1,0.1,0.1]},"sample_period":0.01}"#;
/// Its duration, from the trapezoids.
const LONG_DURATION: f64 = 2.0 * (0.06 / 0.0005 + 0.0005 / 0.01);

/// The whole-body cap of these tests' server (the long plan has 24,011 samples). It also bounds
/// the check grid (duration / cap), which keeps the debug build's checks short.
const CAP: usize = 5_000;

async fn server() -> Running {
    let mut c = Config::default();
    c.limits.max_samples = CAP;
    start(c).await
}

/// The number of samples of a plan of `duration` at `period`: every period from 0 below the end
/// (1e-9 periods of slack, the planner's), then the end.
fn count(duration: f64, period: f64) -> usize {
    let mut n = 0usize;
    while (n as f64) * period < duration - 1e-9 * period {
        n += 1;
    }
    n + 1
}

struct Reply {
    status: u16,
    content_type: String,
    body: Vec<u8>,
}

async fn post(url: &str, accept: &str, body: &str) -> Reply {
    let client = hyper_util::client::legacy::Client::builder(hyper_util::rt::TokioExecutor::new())
        .build_http::<Full<Bytes>>();
    let req = hyper::Request::builder()
        .method("POST")
        .uri(url)
        .header("content-type", "application/json")
        .header("accept", accept)
        .body(Full::new(Bytes::from(body.to_string())))
        .unwrap();
    let res = client.request(req).await.unwrap_or_else(|e| panic!("POST {url}: {e}"));
    let status = res.status().as_u16();
    let content_type = res.headers().get("content-type").map_or("", |v| v.to_str().unwrap()).to_string();
    let body = res.into_body().collect().await.expect("the whole body").to_bytes().to_vec();
    Reply { status, content_type, body }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_over_the_whole_body_cap_streams_as_csv_and_ndjson_with_every_row() {
    let s = server().await;
    let url = s.url("/v1/plan");

    // The whole body is refused, naming the limit, its value, the plan's count and the ways out.
    let whole = post(&url, "application/json", LONG).await;
    assert_eq!(whole.status, 413, "{}", String::from_utf8_lossy(&whole.body));
    let p: Value = serde_json::from_slice(&whole.body).unwrap();
    assert_eq!(p["field"], "sample_period");
    let detail = p["detail"].as_str().unwrap();

    // NDJSON: a header line (the answer without samples), then one sample per line.
    let nd = post(&url, "application/x-ndjson", LONG).await;
    assert_eq!((nd.status, nd.content_type.as_str()), (200, "application/x-ndjson"));
    let text = String::from_utf8(nd.body).unwrap();
    let mut lines = text.lines();
    let header: Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert!(
        header.get("samples").is_some_and(|s| s.as_array().unwrap().is_empty()),
        "no samples in the header"
    );
    let (duration, period) =
        (header["duration"].as_f64().unwrap(), header["sample_period"].as_f64().unwrap());
    assert_eq!(period, 0.01);
    assert!((duration - LONG_DURATION).abs() < 1e-9, "duration {duration}");
    let n = count(LONG_DURATION, period);
    assert!(n > CAP, "{n} samples: over the cap");
    assert_eq!(header["sample_count"].as_u64().unwrap() as usize, n);
    let samples: Vec<Value> = lines.map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(samples.len(), n, "one line per sample");
    for (k, s) in samples.iter().enumerate().take(n - 1) {
        assert_eq!(s["t"].as_f64().unwrap(), k as f64 * period, "sample {k}");
    }
    assert_eq!(samples[n - 1]["t"].as_f64().unwrap(), duration, "the last sample at the end");

    // The 413 counts what the plan has, and a coarser period it names fits.
    assert!(
        detail.contains(&format!("the plan has {n} samples"))
            && detail.contains(&format!("limits.max_samples = {CAP}"))
            && detail.contains("coarser sample_period")
            && detail.contains("Accept: text/csv or application/x-ndjson")
            && detail.contains("PlanStream"),
        "{detail}"
    );
    let fits: f64 = detail.split("(at least ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(count(duration, fits) <= CAP && fits < 2.0 * duration / CAP as f64, "{fits} s");
    let coarser = LONG.replace("\"sample_period\":0.01", &format!("\"sample_period\":{fits}"));
    let ok = post(&url, "application/json", &coarser).await;
    assert_eq!(ok.status, 200, "the period the 413 names: {}", String::from_utf8_lossy(&ok.body));

    // The samples: the trapezoid's pose (x = v t - v²/2a in the first cruise) and, at that
    // state, the library's inverse dynamics (api::evaluate).
    let (v, a) = (0.0005, 0.01);
    for k in [10, 1000, 6000, 11000] {
        let t = k as f64 * period;
        let pose = &samples[k]["pose"];
        assert!((pose[0].as_f64().unwrap() - (v * t - v * v / (2.0 * a))).abs() < 1e-12, "sample {k}: x");
        let ev = format!(
            r#"{{"samples":[{{"t":{t},"pose":{},"velocity":{},"acceleration":{}}}],"contributions":false}}"#,
            pose, samples[k]["velocity"], samples[k]["acceleration"]
        );
        let lib = api::evaluate(&Robots::builtin(), &api::from_json(&ev).unwrap(), 10).unwrap();
        for (key, want) in
            [("slider_position", lib.samples[0].slider_position), ("force", lib.samples[0].force)]
        {
            for (leg, w) in want.iter().enumerate() {
                let got = samples[k][key][leg].as_f64().unwrap();
                assert!((got - w).abs() <= 1e-9 * w.abs().max(1.0), "sample {k} {key}[{leg}]: {got} vs {w}");
            }
        }
    }

    // CSV: the CLI's columns with units, one row per sample, times the multiples of the period.
    let csv = post(&url, "text/csv", LONG).await;
    assert_eq!(csv.status, 200);
    assert!(csv.content_type.starts_with("text/csv"), "{}", csv.content_type);
    let text = String::from_utf8(csv.body).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    let mut want = vec!["t_s".to_string()];
    let pose = ["x_m", "y_m", "z_m", "psi_rad", "theta_rad", "phi_rad"];
    want.extend(pose.map(String::from));
    want.extend(["vx", "vy", "vz"].map(|c| format!("{c}_m_per_s")));
    want.extend(["vpsi", "vtheta", "vphi"].map(|c| format!("{c}_rad_per_s")));
    want.extend(["ax", "ay", "az"].map(|c| format!("{c}_m_per_s2")));
    want.extend(["apsi", "atheta", "aphi"].map(|c| format!("{c}_rad_per_s2")));
    for (q, unit) in [
        ("slider_position", "m"),
        ("slider_velocity", "m_per_s"),
        ("slider_acceleration", "m_per_s2"),
        ("force", "N"),
    ] {
        want.extend((1..=6).map(|l| format!("{q}_{l}_{unit}")));
    }
    assert_eq!(rows[0], want.join(","));
    assert_eq!(rows.len(), n + 1, "a header and one row per sample");
    for (k, row) in rows[1..].iter().enumerate() {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), 43, "row {k}");
        if k + 1 < n {
            assert_eq!(cells[0], format!("{}.{:02}", k / 100, k % 100), "row {k}: t");
        }
        if k % 997 == 0 || k + 1 == n {
            let force_1: f64 = cells[37].parse().unwrap();
            assert_eq!(
                force_1,
                samples[k]["force"][0].as_f64().unwrap(),
                "row {k}: force_1 as in the NDJSON"
            );
        }
    }
    assert_eq!(rows[n].split(',').next().unwrap().parse::<f64>().unwrap(), duration);

    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn accept_is_negotiated_and_refused_by_name() {
    let s = server().await;
    let url = s.url("/v1/plan");
    let small =
        r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"sample_period":0.01}"#;
    for (accept, want) in [
        ("text/csv", "text/csv"),
        ("application/x-ndjson", "application/x-ndjson"),
        ("text/*", "text/csv"),
        ("*/*", "application/json"),
        ("text/html, application/x-ndjson;q=0.5", "application/x-ndjson"),
        ("*/*;q=0.9, text/csv;q=0.9", "text/csv"),
        ("application/json, text/csv", "application/json"),
    ] {
        let r = post(&url, accept, small).await;
        assert_eq!(r.status, 200, "Accept: {accept}");
        assert!(r.content_type.starts_with(want), "Accept: {accept}: {}", r.content_type);
    }
    for accept in ["text/html", "application/xml, text/plain", "text/csv;q=0"] {
        let r = post(&url, accept, small).await;
        assert_eq!(r.status, 406, "Accept: {accept}");
        let p: Value = serde_json::from_slice(&r.body).unwrap();
        let detail = p["detail"].as_str().unwrap();
        assert_eq!(p["field"], "accept");
        let first = accept.split([',', ';']).next().unwrap();
        assert!(
            detail.contains(first) && detail.contains("text/csv") && detail.contains("application/x-ndjson"),
            "{detail}"
        );
    }
    // The CSV is the CLI's `plan --csv` (one code).
    let csv = post(&url, "text/csv", small).await;
    let cli = crate::cli::run(&["plan", "--input", "-", "--csv"], small);
    assert!(cli.status.success(), "{}", String::from_utf8_lossy(&cli.stderr));
    assert_eq!(String::from_utf8(cli.stdout).unwrap(), String::from_utf8(csv.body).unwrap());
    // An error is a whole problem answer, also when a stream was asked for.
    let r = post(&url, "text/csv", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]}]}"#).await;
    assert_eq!((r.status, r.content_type.as_str()), (400, "application/problem+json"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_plan_stream_is_not_capped_by_the_whole_body_limit() {
    let s = server().await;
    let client = s.client().await;
    let req: api::plan::PlanRequest = api::from_json(LONG).unwrap();
    let pb_req = hexaslide_client::pb::PlanRequest {
        waypoints: req
            .waypoints
            .as_ref()
            .unwrap()
            .iter()
            .map(|w| hexaslide_client::pb::Waypoint {
                pose: w.pose.to_vec(),
                feed: w.feed,
                ..Default::default()
            })
            .collect(),
        sample_period: Some(0.01),
        chunk_samples: Some(700),
        timing: hexaslide_client::pb::Timing::Coordinate as i32,
        limits: Some(hexaslide_client::pb::PoseLimits {
            velocity: vec![0.0005, 0.0005, 0.0005, 0.01, 0.01, 0.01],
            acceleration: vec![0.01, 0.01, 0.01, 0.1, 0.1, 0.1],
            ..Default::default()
        }),
        ..Default::default()
    };
    let whole = client.plan(pb_req.clone()).await;
    assert_eq!(whole.unwrap_err().code(), hexaslide_client::Code::ResourceExhausted);
    let mut stream = client.plan_stream(pb_req).await.expect("a stream");
    let mut header = None;
    let mut rows = 0usize;
    while let Some(chunk) = stream.message().await.expect("a chunk") {
        match chunk.chunk.unwrap() {
            hexaslide_client::pb::plan_chunk::Chunk::Header(h) => header = Some(h),
            hexaslide_client::pb::plan_chunk::Chunk::Samples(c) => {
                assert_eq!(c.first_index as usize, rows);
                assert!(c.t.len() <= 700);
                rows += c.t.len();
            }
        }
    }
    let h = header.expect("a header");
    assert!((h.duration - LONG_DURATION).abs() < 1e-9);
    assert_eq!(rows, count(LONG_DURATION, 0.01));
    assert_eq!(rows, h.sample_count as usize);
    assert!(rows > CAP);
    s.stop().await;
}

/// 60 mm along x, coordinate timing at 0.5 m/s (about 0.17 s), under a request slider speed of
/// 0.05 m/s that `slow_down` keeps by stretching the move about tenfold.
fn stretched(policy: &str, period: f64) -> String {
    format!(
        r#"{{"waypoints":[{{"pose":[0,0,0.93,0,0,0]}},{{"pose":[0.06,0,0.93,0,0,0]}}],"timing":"coordinate",
        "limits":{{"velocity":[0.5,0.5,0.5,1,1,1],"acceleration":[10,10,10,100,100,100]}},
        "slider_limits":{{"velocity":0.05}},"on_violation":"{policy}","sample_period":{period}}}"#
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_413_counts_the_samples_of_the_stretched_plan() {
    let s = server().await;
    let url = s.url("/v1/plan");
    let period = 0.0001;
    // Unstretched ("report"), the move fits the cap at this period.
    let report = post(&url, "application/x-ndjson", &stretched("report", period)).await;
    assert_eq!(report.status, 200, "{}", String::from_utf8_lossy(&report.body));
    let head: Value =
        serde_json::from_str(std::str::from_utf8(&report.body).unwrap().lines().next().unwrap()).unwrap();
    let unstretched = head["sample_count"].as_u64().unwrap() as usize;
    assert_eq!(unstretched, count(head["duration"].as_f64().unwrap(), period));
    assert!(unstretched < CAP, "{unstretched} samples unstretched");
    // Stretched, it does not: the whole answer is refused with the stretched plan's count,
    // which the streamed answer of the same request has, line for line.
    let whole = post(&url, "application/json", &stretched("slow_down", period)).await;
    assert_eq!(whole.status, 413, "{}", String::from_utf8_lossy(&whole.body));
    let detail =
        serde_json::from_slice::<Value>(&whole.body).unwrap()["detail"].as_str().unwrap().to_string();
    let nd = post(&url, "application/x-ndjson", &stretched("slow_down", period)).await;
    assert_eq!(nd.status, 200);
    let text = String::from_utf8(nd.body).unwrap();
    let head: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let duration = head["duration"].as_f64().unwrap();
    let n = count(duration, period);
    assert!(n > CAP && duration > 5.0 * unstretched as f64 * period, "{n} samples over {duration} s");
    assert_eq!(head["sample_count"].as_u64().unwrap() as usize, n);
    assert_eq!(text.lines().count(), n + 1, "a header line, then one line per sample");
    assert!(detail.contains(&format!("the plan has {n} samples ({duration} s")), "{n}: {detail}");
    // The library (the command line's plan) refuses it with the same count.
    let req = api::from_json(&stretched("slow_down", period)).unwrap();
    let e = api::plan::run_plan(&Robots::builtin(), &req, CAP).unwrap_err();
    assert!(e.message.starts_with(&format!("{n} samples over")), "{n}: {}", e.message);
    // At a period where even the unstretched move is over the cap, both still count the
    // stretched plan (its duration does not depend on the period), not the unstretched one.
    let fine = 0.00002;
    assert!(count(unstretched as f64 * period, fine) > CAP);
    let n = count(duration, fine);
    let whole = post(&url, "application/json", &stretched("slow_down", fine)).await;
    assert_eq!(whole.status, 413);
    let detail =
        serde_json::from_slice::<Value>(&whole.body).unwrap()["detail"].as_str().unwrap().to_string();
    assert!(detail.contains(&format!("the plan has {n} samples ({duration} s")), "{n}: {detail}");
    let req = api::from_json(&stretched("slow_down", fine)).unwrap();
    let e = api::plan::run_plan(&Robots::builtin(), &req, CAP).unwrap_err();
    assert!(e.message.starts_with(&format!("{n} samples over")), "{n}: {}", e.message);
    s.stop().await;
}
