//! Work stops with its request: the release-style server (the `hexaslide serve` binary, a child
//! process on loopback) cuts a long G-code plan and a long evaluate at their deadline, and the
//! computation stops too: the process's CPU time stays still afterwards (read from
//! /proc/PID/stat) and a small request is answered at once on the single worker. SIGTERM during
//! a long plan ends the process within the shutdown timeout.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hexaslide");

/// A `hexaslide serve` child on two free loopback ports, killed on drop.
pub(crate) struct Served {
    pub(crate) child: Child,
    pub(crate) http: SocketAddr,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> SocketAddr {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap()
}

pub(crate) fn serve(env: &[(&str, &str)]) -> Served {
    serve_binary(BIN, env)
}

/// [`serve`] with another `hexaslide` binary (a release build, for measurements).
pub(crate) fn serve_binary(bin: &str, env: &[(&str, &str)]) -> Served {
    serve_logging(bin, env, Stdio::null())
}

/// [`serve_binary`] with its log (standard error) going to `log`.
pub(crate) fn serve_logging(bin: &str, env: &[(&str, &str)], log: Stdio) -> Served {
    let (http, grpc) = (free_port(), free_port());
    let mut cmd = Command::new(bin);
    cmd.args(["serve", "--http", &http.to_string(), "--grpc", &grpc.to_string()])
        .stdout(Stdio::null())
        .stderr(log);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let s = Served { child: cmd.spawn().expect("spawn hexaslide serve"), http };
    let t0 = Instant::now();
    while request(s.http, "GET", "/healthz", "").map(|r| r.0) != Some(200) {
        assert!(t0.elapsed() < Duration::from_secs(20), "the server answers /healthz");
        std::thread::sleep(Duration::from_millis(50));
    }
    s
}

/// One HTTP/1.1 request (Connection: close): status and body, `None` when the connection fails.
pub(crate) fn request(addr: SocketAddr, method: &str, path: &str, body: &str) -> Option<(u16, String)> {
    let mut s = TcpStream::connect(addr).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(120))).ok()?;
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).ok()?;
    s.write_all(body.as_bytes()).ok()?;
    let mut out = Vec::new();
    // A body cut by the server may end in a reset: what came before it counts.
    if s.read_to_end(&mut out).is_err() && out.is_empty() {
        return None;
    }
    let text = String::from_utf8_lossy(&out).into_owned();
    let status = text.split_whitespace().nth(1)?.parse().ok()?;
    let body = text.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default();
    Some((status, body))
}

/// User plus system CPU time of a process (s), from /proc/PID/stat (clock ticks of 1/100 s).
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("the server's /proc/PID/stat");
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name and state.
    let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
    ticks / 100.0
}

/// A G-code plan of `moves` exact-stop lines (a zigzag in a 20 mm square): each line is its
/// own piece, timed by machine timing with friction, some ms each in a release build.
fn long_gcode_plan(moves: usize) -> String {
    let mut g = String::from("G21 G90 G61\\nG1 F3000 X0 Y0 Z0\\n");
    for k in 0..moves {
        let x = if k % 2 == 0 { 20.0 } else { 0.0 };
        let y = 20.0 * (k as f64 / moves as f64);
        g.push_str(&format!("G1 X{x:.3} Y{y:.4}\\n"));
    }
    format!(r#"{{"gcode": "{g}", "sample_period": 0.01}}"#)
}

/// A small request that needs the worker (fk runs on the blocking pool).
const FK: &str = r#"{"slider_position": [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]}"#;

#[test]
fn a_long_plan_and_a_long_evaluate_cut_by_their_deadline_stop_computing() {
    let s = serve(&[("HEXASLIDE_TIMEOUT_MS", "1500"), ("HEXASLIDE_WORKERS", "1")]);
    let pid = s.child.id();
    let fk_ok = || request(s.http, "POST", "/v1/fk", FK).map(|r| r.0);
    assert_eq!(fk_ok(), Some(200), "the small request works");
    let samples: Vec<String> = (0..100_000)
        .map(|k| {
            let a = k as f64 * 1e-4;
            format!(r#"{{"pose":[{:.6},{:.6},0.93,0,0,0]}}"#, 0.02 * a.cos(), 0.02 * a.sin())
        })
        .collect();
    let evaluate = format!(r#"{{"link_model":"exact","samples":[{}]}}"#, samples.join(","));
    for (name, path, body) in
        [("plan", "/v1/plan", long_gcode_plan(4000)), ("evaluate", "/v1/evaluate", evaluate)]
    {
        let t0 = Instant::now();
        let (status, text) = request(s.http, "POST", path, &body).expect("an answer");
        let waited = t0.elapsed();
        // A long evaluate streams once its first 8 MiB are computed: cut at the deadline, its
        // chunked body ends without the last chunk.
        let cut = name == "evaluate" && status == 200 && !text.ends_with("\r\n0\r\n\r\n");
        assert!(status == 504 || cut, "{name}: {status} {}", text.chars().take(300).collect::<String>());
        assert!(
            waited < Duration::from_secs(5),
            "{name}: answered at the deadline, not after the work: {waited:?}"
        );
        // The worker is free at once: the small request is answered, and the process computes
        // nothing more (an idle server spends well under 0.1 s of CPU in a second).
        // (A worker still computing would hold each request until its deadline, 1.5 s: a 504.
        // A few tries within a second, for a machine loaded by other work.)
        let free = (0..5).any(|_| {
            std::thread::sleep(Duration::from_millis(200));
            fk_ok() == Some(200)
        });
        assert!(free, "{name}: the single worker is free");
        let c0 = cpu_seconds(pid);
        std::thread::sleep(Duration::from_millis(1500));
        let spent = cpu_seconds(pid) - c0;
        assert!(spent < 0.3, "{name}: the server spent {spent} s of CPU in 1.5 s after the deadline");
    }
}

#[test]
fn sigterm_during_a_long_plan_ends_the_process_within_the_shutdown_timeout() {
    let mut s = serve(&[("HEXASLIDE_TIMEOUT_MS", "600000"), ("HEXASLIDE_SHUTDOWN_TIMEOUT_MS", "1000")]);
    let addr = s.http;
    let body = long_gcode_plan(4000);
    let client = std::thread::spawn(move || request(addr, "POST", "/v1/plan", &body));
    std::thread::sleep(Duration::from_millis(800));
    assert!(s.child.try_wait().unwrap().is_none(), "the server is running");
    let t0 = Instant::now();
    // The shell's own kill (no procps needed on a fresh machine).
    let kill = Command::new("sh").args(["-c", &format!("kill -TERM {}", s.child.id())]).status().expect("sh");
    assert!(kill.success());
    let exited = loop {
        if let Some(status) = s.child.try_wait().unwrap() {
            break Some(status);
        }
        if t0.elapsed() > Duration::from_secs(10) {
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let took = t0.elapsed();
    assert!(exited.is_some(), "the process still runs 10 s after SIGTERM");
    // The drain (1 s), then the computation cancelled and at most 1 s for it to notice.
    assert!(took < Duration::from_millis(3500), "SIGTERM to exit took {took:?}");
    // The client got an answer or a closed connection, not a hang.
    let _ = client.join().unwrap();
}

#[test]
fn a_plan_over_the_move_limit_is_refused_before_any_timing() {
    let s = serve(&[("HEXASLIDE_MAX_MOVES", "100")]);
    let t0 = Instant::now();
    let (status, body) = request(s.http, "POST", "/v1/plan", &long_gcode_plan(4000)).expect("an answer");
    assert_eq!(status, 413, "{body}");
    let p: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(p["field"], "gcode", "{p}");
    // Refused at the 101st move, read on line 103 (the first G1 goes to the start pose, the
    // program zero: no move), before the other 3,899 lines are translated.
    let detail = p["detail"].as_str().unwrap();
    assert!(detail.contains("more than 100 moves by this line"), "{detail}");
    assert!(detail.contains("limits.max_moves"), "{detail}");
    assert_eq!((p["line"].as_u64(), p["column"].as_u64()), (Some(103), Some(1)), "{p}");
    assert!(t0.elapsed() < Duration::from_secs(5), "refused before the timing: {:?}", t0.elapsed());
    // The translation alone has the same limit.
    let gcode = long_gcode_plan(4000).replace(r#", "sample_period": 0.01"#, "");
    let (status, body) = request(s.http, "POST", "/v1/gcode/translate", &gcode).expect("an answer");
    assert_eq!(status, 413, "{body}");
    assert!(body.contains("\"line\":103") && body.contains("limits.max_moves"), "{body}");
    let waypoints: Vec<String> = (0..=101)
        .map(|k| format!(r#"{{"pose":[{},0,0.93,0,0,0]}}"#, if k % 2 == 0 { 0.0 } else { 0.01 }))
        .collect();
    let body = format!(r#"{{"waypoints":[{}]}}"#, waypoints.join(","));
    let (status, body) = request(s.http, "POST", "/v1/plan", &body).expect("an answer");
    assert_eq!(status, 413, "{body}");
    assert!(body.contains("\"field\":\"waypoints\"") && body.contains("101 moves exceed"), "{body}");
}

#[test]
fn probes_that_succeed_are_logged_at_debug_and_requests_at_info() {
    let log = std::env::temp_dir().join(format!("hexaslide-probes-{}.log", std::process::id()));
    let file = std::fs::File::create(&log).unwrap();
    let s = serve_logging(BIN, &[("RUST_LOG", "info")], Stdio::from(file));
    for path in ["/healthz", "/readyz", "/metrics", "/healthz"] {
        assert_eq!(request(s.http, "GET", path, "").map(|r| r.0), Some(200), "{path}");
    }
    assert_eq!(request(s.http, "POST", "/v1/fk", FK).map(|r| r.0), Some(200));
    assert_eq!(request(s.http, "GET", "/nope", "").map(|r| r.0), Some(404));
    drop(s);
    let text = std::fs::read_to_string(&log).unwrap();
    let _ = std::fs::remove_file(&log);
    let lines: Vec<&str> = text.lines().filter(|l| l.contains("request")).collect();
    assert!(lines.iter().any(|l| l.contains("/v1/fk")), "the fk request is logged: {text}");
    assert!(lines.iter().any(|l| l.contains("unmatched")), "a 404 is logged: {text}");
    for probe in ["/healthz", "/readyz", "/metrics"] {
        assert!(!lines.iter().any(|l| l.contains(probe)), "{probe} is not logged at INFO: {text}");
    }
}
