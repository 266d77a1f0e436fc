//! Robot files: a name clash with a known robot is refused, `serve --robot-dir` reloads on
//! SIGHUP (keeping the old set when the new one does not load), the `[tool]` section is a
//! payload the machine always carries, `hexaslide robot` prints units, `study` runs on any
//! robot.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hexaslide::api::RobotFile;
use hexaslide::service::Config;
use serde_json::{Value, json};

use super::cli::run;
use super::service::{get, post, start};

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hexaslide-robot-files-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn paper_file() -> RobotFile {
    RobotFile::from_spec(hexaslide::model::Robot::paper().spec())
}

/// The paper's machine under another name, written as TOML to `dir/NAME.toml`.
fn write_robot(dir: &Path, file: &RobotFile) -> PathBuf {
    let path = dir.join(format!("{}.toml", file.name));
    std::fs::write(&path, toml::to_string(file).unwrap()).unwrap();
    path
}

fn renamed(name: &str) -> RobotFile {
    RobotFile { name: name.into(), ..paper_file() }
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

// ---------------------------------------------------------------------------------------------
// Name clashes
// ---------------------------------------------------------------------------------------------

#[test]
fn a_robot_file_named_like_a_known_robot_is_refused_naming_the_file_and_the_name() {
    let dir = scratch("clash");
    let paper = write_robot(&dir, &paper_file());
    let req = dir.join("req.json");
    std::fs::write(&req, r#"{"samples":[{"pose":[0,0,0.930172230640337,0,0,0]}]}"#).unwrap();
    // Every command that takes --robot-file: exit 2, the file and the name in the message.
    for cmd in ["evaluate", "fk", "capacity"] {
        let o = run(&[cmd, "--input", req.to_str().unwrap(), "--robot-file", paper.to_str().unwrap()], "");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        for needle in [paper.to_str().unwrap(), "name", "\"paper\"", "built-in", "already known"] {
            assert!(err.contains(needle), "{cmd}: {needle:?} not in {err}");
        }
    }
    // Two files with one name: the second is refused.
    let twin = write_robot(&dir, &renamed("twin"));
    let twin2 = dir.join("twin-again.toml");
    std::fs::copy(&twin, &twin2).unwrap();
    let o = run(
        &[
            "evaluate",
            "--input",
            req.to_str().unwrap(),
            "--robot-file",
            twin.to_str().unwrap(),
            "--robot-file",
            twin2.to_str().unwrap(),
        ],
        "",
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("twin-again.toml") && err.contains("\"twin\""), "{err}");
    // One of them alone is fine.
    let o = run(&["evaluate", "--input", req.to_str().unwrap(), "--robot-file", twin.to_str().unwrap()], "");
    assert!(o.status.success(), "{}", stderr(&o));

    // The server: a robot_dir with a file named "paper" does not start, naming file and name.
    let robots = scratch("clash-dir");
    let clash = write_robot(&robots, &paper_file());
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let config = Config {
        robot_dir: Some(robots.clone()),
        http: "127.0.0.1:0".parse().unwrap(),
        grpc: "127.0.0.1:0".parse().unwrap(),
        ..Config::default()
    };
    let e = rt.block_on(hexaslide::service::Server::bind(config)).expect_err("a clash does not start");
    let e = format!("{e:#}");
    assert!(e.contains(clash.to_str().unwrap()) && e.contains("\"paper\"") && e.contains("built-in"), "{e}");
    // ... and neither does `serve --robot-dir` (exit 1, the message on standard error).
    let o = run(
        &["serve", "--robot-dir", robots.to_str().unwrap(), "--http", "127.0.0.1:0", "--grpc", "127.0.0.1:0"],
        "",
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(clash.to_str().unwrap()) && err.contains("\"paper\""), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&robots);
}

// ---------------------------------------------------------------------------------------------
// serve --robot-dir, SIGHUP
// ---------------------------------------------------------------------------------------------

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

async fn robot_names(addr: SocketAddr) -> Option<Vec<String>> {
    let url = format!("http://{addr}/v1/robots");
    let client = hyper_util::client::legacy::Client::builder(hyper_util::rt::TokioExecutor::new())
        .build_http::<http_body_util::Full<bytes::Bytes>>();
    let res = client.get(url.parse().unwrap()).await.ok()?;
    if res.status() != 200 {
        return None;
    }
    use http_body_util::BodyExt;
    let body = res.into_body().collect().await.ok()?.to_bytes();
    let v: Value = serde_json::from_slice(&body).ok()?;
    Some(v["robots"].as_array()?.iter().map(|n| n.as_str().unwrap().to_string()).collect())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sighup_reloads_the_robot_dir_and_a_bad_reload_keeps_the_old_set() {
    let dir = scratch("sighup");
    let robots = dir.join("robots");
    std::fs::create_dir_all(&robots).unwrap();
    let (http_port, grpc_port) = (free_port(), free_port());
    let log = dir.join("server.log");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hexaslide"))
        .args(["serve", "--robot-dir", robots.to_str().unwrap()])
        .args(["--http", &format!("127.0.0.1:{http_port}"), "--grpc", &format!("127.0.0.1:{grpc_port}")])
        .env("RUST_LOG", "info")
        .env("HEXASLIDE_LOG_FORMAT", "text")
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let addr: SocketAddr = format!("127.0.0.1:{http_port}").parse().unwrap();
    let t0 = Instant::now();
    let first = loop {
        if let Some(n) = robot_names(addr).await {
            break n;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "the server did not come up");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(first, ["paper"]);
    let pid = child.id().to_string();
    let kill = |sig: &str| std::process::Command::new("kill").args([sig, &pid]).status().unwrap();
    let wait_for = |want: Vec<&'static str>| async move {
        let t0 = Instant::now();
        loop {
            let got = robot_names(addr).await.unwrap_or_default();
            if got == want {
                return;
            }
            assert!(t0.elapsed() < Duration::from_secs(5), "after SIGHUP: {got:?}, expected {want:?}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    };

    // A new file appears only on SIGHUP.
    let mut shop = renamed("shop");
    shop.limits.force = 250.0;
    write_robot(&robots, &shop);
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(robot_names(addr).await.unwrap(), ["paper"], "no reload without SIGHUP");
    assert!(kill("-HUP").success());
    wait_for(vec!["paper", "shop"]).await;
    let url = format!("http://{addr}/v1/robots/shop");
    let got: RobotFile = serde_json::from_slice(&get(&url).await.body).unwrap();
    assert_eq!(got, shop);

    // A bad directory (a second file named "paper") keeps the previous set, logged.
    let clash = write_robot(&robots, &paper_file());
    assert!(kill("-HUP").success());
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(robot_names(addr).await.unwrap(), ["paper", "shop"], "a failed reload keeps the old set");
    // Fixed, and a file removed: the next SIGHUP applies both.
    std::fs::remove_file(&clash).unwrap();
    std::fs::remove_file(robots.join("shop.toml")).unwrap();
    write_robot(&robots, &renamed("lathe"));
    assert!(kill("-HUP").success());
    wait_for(vec!["lathe", "paper"]).await;

    assert!(child.try_wait().unwrap().is_none(), "SIGHUP does not end the server");
    assert!(kill("-TERM").success());
    let code = tokio::task::spawn_blocking(move || child.wait().unwrap()).await.unwrap();
    assert!(code.success(), "{code:?}");
    let log = std::fs::read_to_string(&log).unwrap();
    let failed =
        log.lines().find(|l| l.contains("keeping the previous robots")).unwrap_or_else(|| panic!("{log}"));
    assert!(
        failed.contains("WARN") && failed.contains(clash.to_str().unwrap()) && failed.contains("\"paper\""),
        "{failed}"
    );
    assert!(log.contains("robot files reloaded"), "{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// The tool section
// ---------------------------------------------------------------------------------------------

/// A rigid union computed here (not by the library): total mass, mass-weighted CG, inertias
/// moved to the common CG by the parallel-axis theorem. Inertias as diagonals in, full out.
fn union(a: (f64, [f64; 3], [f64; 3]), b: (f64, [f64; 3], [f64; 3])) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let m = a.0 + b.0;
    let cg: [f64; 3] = std::array::from_fn(|i| (a.0 * a.1[i] + b.0 * b.1[i]) / m);
    let mut inertia = [[0.0; 3]; 3];
    for (mass, c, diag) in [a, b] {
        let r: [f64; 3] = std::array::from_fn(|i| c[i] - cg[i]);
        let rr = r.iter().map(|x| x * x).sum::<f64>();
        for i in 0..3 {
            for j in 0..3 {
                let d = if i == j { diag[i] + mass * rr } else { 0.0 };
                inertia[i][j] += d - mass * r[i] * r[j];
            }
        }
    }
    (m, cg, inertia)
}

fn forces(plan: &Value) -> Vec<f64> {
    plan["samples"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["force"].as_array().unwrap().iter().map(|f| f.as_f64().unwrap()))
        .collect()
}

fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: sample counts");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= tol * (1.0 + w.abs()), "{what}: force {i}: {g} vs {w}");
    }
}

const TOOL: (f64, [f64; 3], [f64; 3]) = (3.5, [0.01, -0.02, -0.08], [0.02, 0.03, 0.01]);
const WORKPIECE: (f64, [f64; 3], [f64; 3]) = (1.5, [-0.03, 0.0, -0.15], [0.004, 0.004, 0.002]);

fn plan_json(robot: &str, payload: Option<Value>) -> String {
    let mut req = json!({
        "robot": robot,
        "timing": "coordinate",
        "waypoints": [{"pose": [0, 0, 0.93, 0, 0, 0]}, {"pose": [0.05, 0.02, 0.95, 0.05, 0, 0.1]},
                      {"pose": [0, 0, 0.93, 0, 0, 0]}],
        "limits": {"velocity": [0.1, 0.1, 0.1, 1, 1, 1], "acceleration": [1, 1, 1, 10, 10, 10]},
        "sample_period": 0.01
    });
    if let Some(p) = payload {
        req["payload"] = p;
    }
    req.to_string()
}

fn body_json((mass, cg, inertia): (f64, [f64; 3], [f64; 3])) -> Value {
    json!({"mass": mass, "cg": cg, "inertia": inertia})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_tool_section_is_carried_like_a_payload() {
    let dir = scratch("tool");
    let mut tooled = renamed("tooled");
    let toml_text = toml::to_string(&tooled).unwrap()
        + &format!("\n[tool]\nmass = {}\ncg = {:?}\ninertia = {:?}\n", TOOL.0, TOOL.1, TOOL.2);
    std::fs::write(dir.join("tooled.toml"), &toml_text).unwrap();
    tooled = RobotFile::from_toml_str(&toml_text).unwrap();
    assert!(tooled.tool.is_some());
    let s = start(Config { robot_dir: Some(dir.clone()), ..Config::default() }).await;
    let plan = |body: String| {
        let url = s.url("/v1/plan");
        async move {
            let r = post(&url, &body).await;
            assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
            r.json()
        }
    };

    // The tooled machine equals the paper's with the tool as the request's payload ...
    let with_tool = plan(plan_json("tooled", None)).await;
    let as_payload = plan(plan_json("paper", Some(body_json(TOOL)))).await;
    let bare = plan(plan_json("paper", None)).await;
    assert_close("tool vs payload", &forces(&with_tool), &forces(&as_payload), 1e-9);
    let diff = forces(&with_tool).iter().zip(forces(&bare)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(diff > 5.0, "a 3.5 kg tool changes the forces by more than 5 N (by {diff} N)");
    // ... and with a payload on top, the paper's with the union (computed here) as payload.
    let (m, cg, inertia) = union(TOOL, WORKPIECE);
    let both = plan(plan_json("tooled", Some(body_json(WORKPIECE)))).await;
    let united = plan(plan_json("paper", Some(json!({"mass": m, "cg": cg, "inertia": inertia})))).await;
    assert_close("tool + payload vs their union", &forces(&both), &forces(&united), 1e-9);

    // The robot file keeps its tool on every wire.
    let got: RobotFile = serde_json::from_slice(&get(&s.url("/v1/robots/tooled")).await.body).unwrap();
    assert_eq!(got, tooled);
    let pb = s.client().await.get_robot("tooled").await.unwrap();
    assert_eq!(pb.tool.as_ref().map(|t| t.mass), Some(TOOL.0));
    assert_eq!(hexaslide::service::convert::robot_file(&pb, "").unwrap(), tooled);

    // An inline robot with a bad tool is refused naming the field.
    let mut inline = serde_json::to_value(&tooled).unwrap();
    inline["tool"]["mass"] = json!(-1.0);
    let r = post(&s.url("/v1/plan"), &plan_json("x", None).replace("\"x\"", &inline.to_string())).await;
    assert_eq!(r.status, 400, "{}", String::from_utf8_lossy(&r.body));
    let p = r.problem();
    assert_eq!(p.field, "robot.tool.mass", "{p:?}");
    s.stop().await;
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// hexaslide robot: units
// ---------------------------------------------------------------------------------------------

#[test]
fn robot_prints_each_value_with_its_unit_as_a_toml_comment() {
    let o = run(&["robot"], "");
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut table = String::new();
    for line in text.lines() {
        if line.starts_with('[') {
            table = line.trim_matches(|c| c == '[' || c == ']').to_string();
            continue;
        }
        let Some((key, _)) = line.split_once(" = ") else { continue };
        if key == "name" {
            continue;
        }
        assert!(line.contains("  # "), "[{table}] {key} has no unit: {line}");
    }
    for (table, line) in [
        ("", "gravity = [0.0, 0.0, 9.81]  # m/s²"),
        ("link", "length = 0.9  # m"),
        ("slider", "mass = 0.9971  # kg"),
        ("friction", "screw_lead = 0.01  # m/rev"),
        ("friction", "slider_viscous = 0.001  # N·s/m"),
        ("limits", "force = 400.0  # N"),
        ("limits", "slider_speed = 1.5  # m/s"),
        ("limits", "slider_acceleration = 20.0  # m/s²"),
        ("limits", "slider_jerk = 500.0  # m/s³"),
    ] {
        assert!(text.contains(line), "[{table}] {line:?} not in:\n{text}");
    }
    // The comments change nothing: the same robot as the JSON form.
    let from_toml = RobotFile::from_toml_str(&text).unwrap();
    let json = run(&["robot", "--format", "json"], "");
    assert_eq!(from_toml, RobotFile::from_json_str(&String::from_utf8(json.stdout).unwrap()).unwrap());
    assert_eq!(from_toml, paper_file());

    // A robot file's robot, its tool section with units too.
    let dir = scratch("units");
    let path = dir.join("t.toml");
    std::fs::write(
        &path,
        toml::to_string(&renamed("t")).unwrap()
            + "\n[tool]\nmass = 2.0\ncg = [0.0, 0.0, -0.1]\ninertia = [0.01, 0.01, 0.005]\n",
    )
    .unwrap();
    let o = run(&["robot", "t", "--robot-file", path.to_str().unwrap()], "");
    let text = String::from_utf8(o.stdout).unwrap();
    let tool = &text[text.find("[tool]").unwrap_or_else(|| panic!("{text}"))..];
    assert!(
        tool.contains("mass = 2.0  # kg") && tool.contains("cg = [0.0, 0.0, -0.1]  # m, platform frame"),
        "{tool}"
    );
    let o = run(&["robot", "nope"], "");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// study on any robot
// ---------------------------------------------------------------------------------------------

/// The study's CSV for one speed: the totals per row (six per row).
fn study_totals(out: &Path, args: &[&str]) -> (String, Vec<Vec<f64>>) {
    let mut all = vec!["study", "--rpm", "40", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = run(&all, "");
    assert!(o.status.success(), "study {args:?}: {}", stderr(&o));
    let text = std::fs::read_to_string(out.join("circle_40rpm.csv")).unwrap();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).take(6).map(|x| x.parse().unwrap()).collect())
        .collect();
    (String::from_utf8(o.stdout).unwrap(), rows)
}

#[test]
fn study_runs_on_a_robot_file() {
    let dir = scratch("study");
    // A renamed copy of the built-in machine gives the built-in machine's numbers exactly.
    let copy = write_robot(&dir, &renamed("copy"));
    let (_, paper) = study_totals(&dir.join("paper"), &[]);
    let (stdout, copied) =
        study_totals(&dir.join("copy"), &["--robot", "copy", "--robot-file", copy.to_str().unwrap()]);
    assert!(stdout.contains("\"copy\""), "{stdout}");
    assert_eq!(paper.len(), 601);
    assert_eq!(paper, copied);
    // Without friction the forces are affine in the platform mass (the dynamics is linear in
    // the inertial parameters): +1 kg and +2 kg on the platform, second difference zero.
    let mut files = Vec::new();
    for (name, extra) in [("m0", 0.0), ("m1", 1.0), ("m2", 2.0)] {
        let mut f = renamed(name);
        f.friction = Default::default();
        f.platform.mass += extra;
        files.push(write_robot(&dir, &f));
    }
    let totals: Vec<Vec<Vec<f64>>> = ["m0", "m1", "m2"]
        .iter()
        .zip(&files)
        .map(|(name, f)| {
            study_totals(&dir.join(name), &["--robot", name, "--robot-file", f.to_str().unwrap()]).1
        })
        .collect();
    let mut largest_step = 0.0_f64;
    assert!(totals.iter().all(|t| t.len() == 601));
    for (row, ((r0, r1), r2)) in totals[0].iter().zip(&totals[1]).zip(&totals[2]).enumerate() {
        for leg in 0..6 {
            let (a, b, c) = (r0[leg], r1[leg], r2[leg]);
            assert!((c - 2.0 * b + a).abs() < 1e-9 * (1.0 + a.abs()), "row {row} leg {leg}: {a} {b} {c}");
            largest_step = largest_step.max((b - a).abs());
        }
    }
    assert!(largest_step > 1.0, "1 kg more on the platform changes the forces ({largest_step} N)");
    assert_ne!(totals[0], paper, "friction off differs from the paper's study");
    // An unknown robot: exit 2, naming --robot.
    let o = run(&["study", "--robot", "nope", "--out", dir.join("x").to_str().unwrap()], "");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--robot") && stderr(&o).contains("nope"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
