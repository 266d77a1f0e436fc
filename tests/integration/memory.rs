//! Answers cannot pile up in memory (issue 30, part 2), through the release-style server (the
//! `hexaslide serve` binary, a child process on loopback, so that its peak RSS is its own):
//! long evaluate answers that their clients never read, six on six HTTP/1.1 connections and six
//! streams on one HTTP/2 connection, take the server's peak RSS up by far less than the answers
//! themselves (bounded by `limits.answer_memory_bytes`), their connections are closed once
//! nothing could be written for `limits.write_timeout_ms`, the answer memory is given back and
//! the server answers the next request. A streamed evaluate answer is, joined, the command
//! line's whole answer; a bad sample early is an error status, a bad sample late cuts the body.
//!
//! Expected values: the sizes of the answers read whole in the test, the limits set here, the
//! `hexaslide evaluate` command line's JSON (another encoder: the whole answer at once).

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use bytes::Bytes;
use http_body_util::{BodyExt, Full};
use hyper_util::rt::{TokioExecutor, TokioIo};

use super::cancel::{request, serve};

const BUDGET: usize = 64 << 20;
const WRITE_TIMEOUT_MS: u64 = 3000;

/// An evaluate request of `n` samples on a 20 mm circle about home; sample `bad` (if any) is
/// 1 m above the workspace (unreachable).
fn evaluate_body(n: usize, bad: Option<usize>) -> String {
    let samples: Vec<String> = (0..n)
        .map(|k| {
            let a = k as f64 * 1e-3;
            let z = if Some(k) == bad { 1.93 } else { 0.93 };
            format!(r#"{{"pose":[{:.6},{:.6},{z},0,0,0]}}"#, 0.02 * a.cos(), 0.02 * a.sin())
        })
        .collect();
    format!(r#"{{"samples":[{}]}}"#, samples.join(","))
}

/// The peak resident set of a process (bytes), from /proc/PID/status.
fn peak_rss(pid: u32) -> usize {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).expect("VmHWM in /proc/PID/status");
    line.split_whitespace().nth(1).unwrap().parse::<usize>().unwrap() * 1024
}

/// Starts the peak resident set again from the current one (proc(5), clear_refs "5").
fn reset_peak_rss(pid: u32) {
    std::fs::write(format!("/proc/{pid}/clear_refs"), "5").expect("write /proc/PID/clear_refs");
}

/// A metric's value in the server's Prometheus text (0 when absent).
fn metric(http: SocketAddr, name: &str) -> f64 {
    let (status, text) = request(http, "GET", "/metrics", "").expect("/metrics answers");
    assert_eq!(status, 200, "{text}");
    text.lines()
        .filter(|l| l.split(['{', ' ']).next() == Some(name))
        .map(|l| l.rsplit(' ').next().unwrap().parse::<f64>().unwrap())
        .sum()
}

/// One raw HTTP/1.1 POST, read whole: status, head and the body (chunks joined).
fn post(http: SocketAddr, path: &str, body: &str) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(http).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(300))).unwrap();
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let at = raw.windows(4).position(|w| w == b"\r\n\r\n").expect("a head") + 4;
    let head = String::from_utf8_lossy(&raw[..at]).to_lowercase();
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    let body =
        if head.contains("transfer-encoding: chunked") { dechunk(&raw[at..]) } else { raw[at..].to_vec() };
    (status, head, body)
}

/// The data of a chunked body, as far as it goes (a cut body has no last chunk).
fn dechunk(mut raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(eol) = raw.windows(2).position(|w| w == b"\r\n") {
        let size = usize::from_str_radix(std::str::from_utf8(&raw[..eol]).unwrap().trim(), 16).unwrap();
        let data = &raw[eol + 2..];
        out.extend_from_slice(&data[..size.min(data.len())]);
        if size == 0 || data.len() < size + 2 {
            break;
        }
        raw = &data[size + 2..];
    }
    out
}

/// Whether the server closed `s` (end of stream or reset once the bytes already received are
/// read), rather than holding it open (the read times out).
fn closed_by_server(mut s: TcpStream) -> bool {
    s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut buf = vec![0; 1 << 20];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => return false,
            Err(_) => return true,
        }
    }
}

fn server() -> super::cancel::Served {
    serve(&[
        ("HEXASLIDE_ANSWER_MEMORY_BYTES", &BUDGET.to_string()),
        ("HEXASLIDE_WRITE_TIMEOUT_MS", &WRITE_TIMEOUT_MS.to_string()),
        // Six 30,000-sample answers on two workers of a debug build: no deadline in the way.
        ("HEXASLIDE_TIMEOUT_MS", "600000"),
    ])
}

#[test]
fn unread_http1_answers_stay_within_the_answer_memory_and_their_connections_close() {
    let s = server();
    let pid = s.child.id();
    let body = evaluate_body(30_000, None);
    let (status, head, answer) = post(s.http, "/v1/evaluate", &body);
    assert_eq!(status, 200, "{head}");
    assert!(head.contains("transfer-encoding: chunked"), "a 30,000-sample answer streams: {head}");
    let one = answer.len();
    assert!(6 * one > 8 * BUDGET, "six answers ({} MB) are far over the budget", (6 * one) >> 20);
    // Bounded: the answer memory (the encoded bytes waiting), plus per request what is being
    // computed and encoded outside it (a chunk of 2,048 samples) and the allocator's slack;
    // without the bound the six answers would be held whole.

    reset_peak_rss(pid);
    let before = peak_rss(pid);
    let t0 = Instant::now();
    let unread: Vec<TcpStream> = (0..6)
        .map(|_| {
            let mut c = TcpStream::connect(s.http).unwrap();
            write!(
                c,
                "POST /v1/evaluate HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
                body.len()
            )
            .unwrap();
            c
        })
        .collect();
    // The answers are computed while there is room, then wait for their clients; after the
    // write timeout with nothing written, their connections are closed.
    while metric(s.http, "hexaslide_write_timeouts_total") < 6.0 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "six write timeouts: {}",
            metric(s.http, "hexaslide_write_timeouts_total")
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    let grew = peak_rss(pid).saturating_sub(before);
    eprintln!("HTTP/1.1: one answer {} MB, peak RSS grew {} MB with six unread", one >> 20, grew >> 20);
    assert!(grew < 6 * one / 3, "peak RSS grew {} MB, six answers are {} MB", grew >> 20, (6 * one) >> 20);
    for c in unread {
        assert!(closed_by_server(c), "the server closed the unread connection");
    }
    assert_eq!(metric(s.http, "hexaslide_answer_memory_bytes"), 0.0, "the answer memory is given back");
    let (status, _, again) = post(s.http, "/v1/evaluate", &body);
    assert_eq!((status, again.len()), (200, one), "the next request is answered whole");
}

#[test]
fn unread_http2_streams_stay_within_the_answer_memory_and_their_connection_closes() {
    let s = server();
    let pid = s.child.id();
    let body = evaluate_body(30_000, None);
    let (status, _, answer) = post(s.http, "/v1/evaluate", &body);
    assert_eq!(status, 200);
    let one = answer.len();
    reset_peak_rss(pid);
    let before = peak_rss(pid);
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let closed_after = rt.block_on(async {
        let io = TokioIo::new(tokio::net::TcpStream::connect(s.http).await.unwrap());
        let (mut tx, conn) = hyper::client::conn::http2::handshake(TokioExecutor::new(), io).await.unwrap();
        let conn = tokio::spawn(conn);
        let mut pending = Vec::new();
        for _ in 0..6 {
            let req = hyper::Request::post(format!("http://{}/v1/evaluate", s.http))
                .header("content-type", "application/json")
                .body(Full::new(Bytes::from(body.clone())))
                .unwrap();
            tx.ready().await.unwrap();
            pending.push(tx.send_request(req));
        }
        // The answers' heads arrive as their first 8 MiB are computed; no body is read. A
        // stream whose body waits for the client with nothing written for the write timeout
        // closes the whole connection, so heads computed later may not arrive.
        let mut bodies = Vec::new();
        for p in pending {
            if let Ok(res) = p.await {
                assert_eq!(res.status(), 200);
                bodies.push(res.into_body());
            }
        }
        assert!(!bodies.is_empty(), "the first answers' heads arrive");
        let t0 = Instant::now();
        tokio::time::timeout(Duration::from_secs(120), conn)
            .await
            .expect("the server closes the connection")
            .ok();
        let after = t0.elapsed();
        // The bodies end early: what was received before the close, not the whole answers.
        for b in bodies {
            let got = b.collect().await.map(|c| c.to_bytes().len()).unwrap_or(0);
            assert!(got < one, "an unread stream was cut");
        }
        after
    });
    let grew = peak_rss(pid).saturating_sub(before);
    eprintln!(
        "HTTP/2: one answer {} MB, peak RSS grew {} MB with six unread streams, closed {closed_after:?} after the heads",
        one >> 20,
        grew >> 20
    );
    assert!(grew < 6 * one / 3, "peak RSS grew {} MB, six answers are {} MB", grew >> 20, (6 * one) >> 20);
    assert!(metric(s.http, "hexaslide_write_timeouts_total") >= 1.0, "closed by the write timeout");
    assert_eq!(metric(s.http, "hexaslide_answer_memory_bytes"), 0.0, "the answer memory is given back");
    assert_eq!(post(s.http, "/v1/evaluate", &body).0, 200, "the next request is answered");
}

#[test]
fn a_streamed_evaluate_is_the_whole_answer_and_a_bad_sample_is_an_error_or_a_cut() {
    let s = server();
    let body = evaluate_body(5_000, None);
    let (status, head, streamed) = post(s.http, "/v1/evaluate", &body);
    assert_eq!(status, 200, "{head}");
    assert!(head.contains("transfer-encoding: chunked"), "5,000 samples (over 8 MiB) stream: {head}");
    let dir = std::env::temp_dir().join(format!("hexaslide-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("evaluate.json");
    std::fs::write(&file, &body).unwrap();
    let cli = std::process::Command::new(env!("CARGO_BIN_EXE_hexaslide"))
        .args(["evaluate", "--input", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(cli.status.success(), "{}", String::from_utf8_lossy(&cli.stderr));
    let a: serde_json::Value = serde_json::from_slice(&streamed).expect("the streamed answer is JSON");
    let b: serde_json::Value = serde_json::from_slice(&cli.stdout).unwrap();
    assert_eq!(a, b, "the streamed answer is the command line's");
    assert_eq!(a["samples"].as_array().unwrap().len(), 5_000);

    // Early (within the first 8 MiB): an error status naming the sample.
    let (status, _, text) = post(s.http, "/v1/evaluate", &evaluate_body(5_000, Some(100)));
    let text = String::from_utf8_lossy(&text);
    assert_eq!(status, 422, "{text}");
    assert!(text.contains("samples[100].pose"), "{text}");
    // Late: the body ends before its end (not JSON); what came is the samples before it.
    let (status, _, cut) = post(s.http, "/v1/evaluate", &evaluate_body(5_000, Some(4_500)));
    assert_eq!(status, 200);
    assert!(serde_json::from_slice::<serde_json::Value>(&cut).is_err(), "a cut body is not JSON");
    assert!(cut.len() < streamed.len(), "the cut body is shorter");
    assert!(streamed.starts_with(&cut), "what came is the whole answer's start");
    let _ = std::fs::remove_dir_all(dir);
}

/// The README's peak-RSS table under the issue's abuse cases, on the server's defaults (512
/// MiB answer memory, 30 s write timeout): run it on a release build,
/// `cargo build --release --bin hexaslide && HEXASLIDE_SERVER_BIN=target/release/hexaslide
/// cargo test --test integration memory::peak_rss_under_abuse -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement for the README (minutes)"]
fn peak_rss_under_abuse() {
    let bin =
        std::env::var("HEXASLIDE_SERVER_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_hexaslide").into());
    let s = super::cancel::serve_binary(&bin, &[]);
    let pid = s.child.id();
    let http = s.http;
    let mut rows = Vec::new();
    let mut case = |name: &str, run: &mut dyn FnMut()| {
        reset_peak_rss(pid);
        let before = peak_rss(pid);
        let t0 = Instant::now();
        run();
        let grew = peak_rss(pid).saturating_sub(before);
        assert_eq!(request(http, "GET", "/healthz", "").map(|r| r.0), Some(200), "{name}: served after");
        rows.push(format!("| {name} | {} MB | {:.0} s |", grew >> 20, t0.elapsed().as_secs_f64()));
    };
    let wait_timeouts = |n: f64| {
        let t0 = Instant::now();
        while metric(http, "hexaslide_write_timeouts_total") < n && t0.elapsed() < Duration::from_secs(300) {
            std::thread::sleep(Duration::from_millis(500));
        }
    };
    let big = evaluate_body(100_000, None);
    case("four 100,000-sample evaluates (3.2 MB each) never read, HTTP/1.1", &mut || {
        let held: Vec<TcpStream> = (0..4)
            .map(|_| {
                let mut c = TcpStream::connect(http).unwrap();
                let head = format!(
                    "POST /v1/evaluate HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
                    big.len()
                );
                c.write_all(head.as_bytes()).unwrap();
                c.write_all(big.as_bytes()).unwrap();
                c
            })
            .collect();
        wait_timeouts(4.0);
        drop(held);
    });
    case("six such evaluates on one HTTP/2 connection, never read", &mut || {
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        rt.block_on(async {
            let io = TokioIo::new(tokio::net::TcpStream::connect(http).await.unwrap());
            let (mut tx, conn) =
                hyper::client::conn::http2::handshake(TokioExecutor::new(), io).await.unwrap();
            let conn = tokio::spawn(conn);
            let mut pending = Vec::new();
            for _ in 0..6 {
                let req = hyper::Request::post(format!("http://{http}/v1/evaluate"))
                    .header("content-type", "application/json")
                    .body(Full::new(Bytes::from(big.clone())))
                    .unwrap();
                tx.ready().await.unwrap();
                pending.push(tx.send_request(req));
            }
            let mut bodies = Vec::new();
            for p in pending {
                if let Ok(r) = p.await {
                    bodies.push(r.into_body());
                }
            }
            // Until the server's write timeout has closed the six streams (or the connection).
            let t0 = Instant::now();
            while !conn.is_finished()
                && metric(http, "hexaslide_write_timeouts_total") < 10.0
                && t0.elapsed() < Duration::from_secs(300)
            {
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
            drop(bodies);
        });
    });
    case("three 10 MB G-code programs to /v1/plan", &mut || {
        let mut g = String::from("G21 G90\\nG1 F3000 X0 Y0 Z0\\n");
        let mut k = 0;
        while g.len() < 10_000_000 {
            g.push_str(&format!("G1 X{:.3} Y{:.3}\\n", (k % 2) as f64 * 20.0, (k % 1000) as f64 * 0.02));
            k += 1;
        }
        let body = format!(r#"{{"gcode": "{g}"}}"#);
        let threads: Vec<_> = (0..3)
            .map(|_| {
                let body = body.clone();
                std::thread::spawn(move || request(http, "POST", "/v1/plan", &body).map(|r| r.0))
            })
            .collect();
        for t in threads {
            assert_eq!(t.join().unwrap(), Some(413), "refused by limits.max_moves");
        }
    });
    case("1,024 idle connections from one address", &mut || {
        let held: Vec<_> = (0..1024).filter_map(|_| TcpStream::connect(http).ok()).collect();
        std::thread::sleep(Duration::from_secs(2));
        drop(held);
    });
    case("1,000 unfinished 400 KB header blocks", &mut || {
        let pad = "a".repeat(400 << 10);
        let held: Vec<_> = (0..1000)
            .filter_map(|_| {
                let mut c = TcpStream::connect(http).ok()?;
                c.set_write_timeout(Some(Duration::from_millis(200))).ok()?;
                let _ = write!(c, "GET /healthz HTTP/1.1\r\nHost: localhost\r\nX-Pad: {pad}");
                Some(c)
            })
            .collect();
        std::thread::sleep(Duration::from_secs(2));
        drop(held);
    });
    eprintln!("| case | peak RSS growth | took |\n|---|---|---|\n{}", rows.join("\n"));
}
