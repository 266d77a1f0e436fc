//! The `hexaslide` command line (`src/main.rs`), run as a real process: `evaluate` against the
//! library, the README's examples (extracted from README.md at test time), errors on bad input
//! (field named, exit code, never a panic), `study`'s CSV files with an independent physics
//! check (the link-inertia force is a quadratic form in the speed), and `robot`.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

use hexaslide::dynamics::{DynamicsOptions, Wrench, inverse_dynamics};
use hexaslide::kinematics::{LinkModel, PoseState, inverse_kinematics};
use hexaslide::model::{MassProperties, PAPER_HOME_Z, Robot};
use nalgebra::{Matrix3, Vector3};
use serde_json::{Value, json};

const BIN: &str = env!("CARGO_BIN_EXE_hexaslide");

/// Runs the binary with `args`, feeding `stdin`.
pub(crate) fn run(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn hexaslide");
    {
        let mut sin = child.stdin.take().expect("stdin");
        // The process may exit before reading everything (e.g. on a bad argument).
        let _ = sin.write_all(stdin.as_bytes());
    }
    child.wait_with_output().expect("wait for hexaslide")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `evaluate --input -` on `request` and returns the parsed answer (asserting success).
fn evaluate(request: &str) -> Value {
    let o = run(&["evaluate", "--input", "-"], request);
    assert!(
        o.status.success(),
        "evaluate failed ({:?}): {}\nrequest: {request}",
        o.status.code(),
        stderr(&o)
    );
    serde_json::from_slice(&o.stdout).expect("evaluate prints JSON")
}

/// Asserts a clean failure: the exit code, `error: ` on stderr mentioning every `needles`, no
/// panic, nothing on stdout.
fn assert_fails(what: &str, o: &Output, code: i32, needles: &[&str]) -> String {
    let err = stderr(o);
    assert!(!err.contains("panicked"), "{what}: the process panicked:\n{err}");
    assert_eq!(o.status.code(), Some(code), "{what}: exit code (stderr: {err})");
    assert!(err.starts_with("error: "), "{what}: stderr does not start with 'error: ': {err:?}");
    for n in needles {
        assert!(err.contains(n), "{what}: stderr does not mention {n:?}: {err:?}");
    }
    assert!(
        o.stdout.is_empty(),
        "{what}: a partial answer on stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    err
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hexaslide-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn f64s(v: &Value, what: &str) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{what} is not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("{what}: not a number: {x}")))
        .collect()
}

fn vec3s(v: &Value, what: &str) -> Vec<Vector3<f64>> {
    let a = v.as_array().unwrap_or_else(|| panic!("{what} is not an array: {v}"));
    assert_eq!(a.len(), 6, "{what}: one vector per leg");
    a.iter()
        .map(|x| {
            let c = f64s(x, what);
            assert_eq!(c.len(), 3, "{what}: a 3-vector");
            Vector3::new(c[0], c[1], c[2])
        })
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

fn assert_legs_close(what: &str, sample: usize, got: &[f64], expected: &[f64], rel: f64) {
    assert_eq!(got.len(), 6, "{what}: six legs");
    for i in 0..6 {
        assert!(
            close(got[i], expected[i], rel),
            "sample {sample} {what} leg {i}: CLI {} vs library {} (diff {:e})",
            got[i],
            expected[i],
            got[i] - expected[i]
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 1. evaluate equals the library
// ---------------------------------------------------------------------------------------------

const SAMPLES: [([f64; 6], [f64; 6], [f64; 6]); 3] = [
    ([0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0], [0.0; 6], [0.0; 6]),
    (
        [0.1, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0],
        [0.0, 0.10472, 0.0, 0.0, 0.0, 0.0],
        [-0.10966, 0.0, 0.0, 0.0, 0.0, 0.0],
    ),
    (
        [0.03, -0.04, PAPER_HOME_Z + 0.02, 0.05, -0.04, 0.08],
        [0.2, -0.1, 0.05, 0.3, -0.2, 0.4],
        [1.0, 0.5, -0.8, 2.0, 1.5, -1.0],
    ),
];

fn request(link_model: &str) -> Value {
    json!({
        "link_model": link_model,
        "samples": SAMPLES.iter().enumerate().map(|(k, (p, v, a))| json!({
            "t": 0.25 * k as f64, "pose": p, "velocity": v, "acceleration": a
        })).collect::<Vec<_>>()
    })
}

#[test]
fn evaluate_matches_the_library_and_has_every_documented_field() {
    let robot = Robot::paper();
    for (name, model) in [("slender", LinkModel::Slender), ("exact", LinkModel::Exact)] {
        let resp = evaluate(&request(name).to_string());
        for key in ["robot", "link_model", "friction", "link_inertia", "ok", "violation_count", "samples"] {
            assert!(resp.get(key).is_some(), "response has no {key:?}: {resp}");
        }
        assert_eq!(resp["robot"], "paper");
        assert_eq!(resp["link_model"], name);
        assert_eq!(resp["friction"], true);
        assert_eq!(resp["link_inertia"], true);
        let samples = resp["samples"].as_array().expect("samples");
        assert_eq!(samples.len(), SAMPLES.len());
        let mut violations = 0;
        for (k, (s, (pose, vel, acc))) in samples.iter().zip(SAMPLES).enumerate() {
            for key in [
                "t",
                "slider_position",
                "slider_velocity",
                "slider_acceleration",
                "force",
                "reactions",
                "friction",
                "contributions",
                "links",
                "u_angle",
                "s_angle",
                "stroke_margin",
                "singularity",
                "violations",
            ] {
                assert!(s.get(key).is_some(), "sample {k} has no {key:?}: {s}");
            }
            assert_eq!(s["t"].as_f64(), Some(0.25 * k as f64), "sample {k}: t echoed");
            let state = PoseState { pose, velocity: vel, acceleration: acc };
            let kin = inverse_kinematics(&robot, &state, model).expect("library IK");
            let dynamics =
                inverse_dynamics(&robot, &kin, &DynamicsOptions::default()).expect("library dynamics");
            let rel = 1e-12;
            assert_legs_close(
                "slider_position",
                k,
                &f64s(&s["slider_position"], "slider_position"),
                &kin.lambda(),
                rel,
            );
            assert_legs_close(
                "slider_velocity",
                k,
                &f64s(&s["slider_velocity"], "slider_velocity"),
                &kin.lambda_dot(),
                rel,
            );
            assert_legs_close(
                "slider_acceleration",
                k,
                &f64s(&s["slider_acceleration"], "slider_acceleration"),
                &kin.lambda_ddot(),
                rel,
            );
            let force = f64s(&s["force"], "force");
            assert_legs_close("force", k, &force, &dynamics.force, rel);
            let r = &s["reactions"];
            for (key, lib) in [
                ("f_a", &dynamics.f_a),
                ("f_b", &dynamics.f_b),
                ("normal", &dynamics.normal),
                ("u_moment", &dynamics.u_moment),
            ] {
                let got = vec3s(&r[key], key);
                for i in 0..6 {
                    for c in 0..3 {
                        assert!(
                            close(got[i][c], lib[i][c], rel),
                            "sample {k} reactions.{key} leg {i}: {:?} vs {:?}",
                            got[i],
                            lib[i]
                        );
                    }
                }
            }
            let fr = &s["friction"];
            for key in ["slider", "u_joint", "s_joint", "iterations", "change"] {
                assert!(fr.get(key).is_some(), "sample {k}: friction has no {key:?}");
            }
            assert_legs_close(
                "friction.slider",
                k,
                &f64s(&fr["slider"], "friction.slider"),
                &dynamics.friction.slider,
                rel,
            );
            // The eight contributions add up to the force.
            let c = &s["contributions"];
            let parts = [
                "slider_inertia",
                "link_inertia",
                "platform",
                "gravity",
                "wrench",
                "slider_friction",
                "u_friction",
                "s_friction",
            ];
            assert_eq!(c.as_object().map(|o| o.len()), Some(8), "sample {k}: contributions has 8 parts: {c}");
            let mut sum = [0.0; 6];
            for p in parts {
                let v = f64s(&c[p], p);
                assert_eq!(v.len(), 6, "contributions.{p}");
                for i in 0..6 {
                    sum[i] += v[i];
                }
            }
            for i in 0..6 {
                assert!(
                    (sum[i] - force[i]).abs() < 1e-9,
                    "sample {k} leg {i}: contributions sum {} vs force {}",
                    sum[i],
                    force[i]
                );
            }
            let links = &s["links"];
            let dir = vec3s(&links["direction"], "links.direction");
            let w = vec3s(&links["angular_velocity"], "links.angular_velocity");
            vec3s(&links["angular_acceleration"], "links.angular_acceleration");
            for i in 0..6 {
                assert!((dir[i] - kin.legs[i].n).amax() < 1e-12, "sample {k} leg {i}: links.direction");
                assert!(
                    (w[i] - kin.legs[i].omega).amax() < 1e-12,
                    "sample {k} leg {i}: links.angular_velocity"
                );
            }
            for key in ["u_angle", "s_angle", "stroke_margin"] {
                assert_eq!(f64s(&s[key], key).len(), 6, "sample {k}: {key} per leg");
            }
            // stroke_margin: min(lambda, stroke - lambda) with a zero margin.
            let sm = f64s(&s["stroke_margin"], "stroke_margin");
            for (i, leg) in robot.legs().iter().enumerate() {
                let lam = kin.legs[i].lambda;
                assert!(
                    close(sm[i], lam.min(leg.stroke - lam), 1e-12),
                    "sample {k} leg {i}: stroke_margin {}",
                    sm[i]
                );
            }
            let sing = &s["singularity"];
            for key in ["t1_condition", "min_transmission", "min_transmission_leg"] {
                assert!(sing.get(key).is_some(), "sample {k}: singularity has no {key:?}");
            }
            violations += s["violations"].as_array().expect("violations array").len();
        }
        assert_eq!(resp["violation_count"].as_u64(), Some(violations as u64));
        assert_eq!(resp["ok"].as_bool(), Some(violations == 0));
    }
}

#[test]
fn evaluate_applies_wrench_payload_and_options_like_the_library() {
    let (pose, vel, acc) = SAMPLES[2];
    let req = json!({
        "friction": false,
        "link_inertia": false,
        "contributions": false,
        "wrench": {"force": [10, -5, 30], "moment": [1, 2, -3]},
        "payload": {"mass": 2.0, "cg": [0, 0, -0.05], "inertia": [0.01, 0.01, 0.005]},
        "samples": [
            {"pose": pose, "velocity": vel, "acceleration": acc},
            {"pose": pose, "velocity": vel, "acceleration": acc, "wrench": {"force": [0, 0, 50]}}
        ]
    });
    let resp = evaluate(&req.to_string());
    assert_eq!(resp["friction"], false);
    assert_eq!(resp["link_inertia"], false);
    let robot = Robot::paper()
        .with_payload(&MassProperties {
            mass: 2.0,
            cg: Vector3::new(0.0, 0.0, -0.05),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.005)),
        })
        .expect("payload");
    let kin =
        inverse_kinematics(&robot, &PoseState { pose, velocity: vel, acceleration: acc }, LinkModel::Slender)
            .expect("IK");
    let wrenches = [
        Wrench { force: Vector3::new(10.0, -5.0, 30.0), moment: Vector3::new(1.0, 2.0, -3.0) },
        // A sample's wrench replaces the request's; its absent moment is zero.
        Wrench { force: Vector3::new(0.0, 0.0, 50.0), moment: Vector3::zeros() },
    ];
    for (k, w) in wrenches.iter().enumerate() {
        let s = &resp["samples"][k];
        assert!(s.get("friction").is_none(), "sample {k}: friction reported although off");
        assert!(s.get("contributions").is_none(), "sample {k}: contributions reported although not asked");
        let opts = DynamicsOptions {
            friction: false,
            link_inertia: false,
            wrench: *w,
            ..DynamicsOptions::default()
        };
        let d = inverse_dynamics(&robot, &kin, &opts).expect("dynamics");
        assert_legs_close("force", k, &f64s(&s["force"], "force"), &d.force, 1e-12);
    }
}

// ---------------------------------------------------------------------------------------------
// 2. The README's examples
// ---------------------------------------------------------------------------------------------

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).expect("README.md")
}

/// The ```json block right after `marker`.
fn json_block_after(text: &str, marker: &str) -> String {
    let at = text.find(marker).unwrap_or_else(|| panic!("README has no {marker:?}"));
    let rest = &text[at + marker.len()..];
    let open = rest.find("```json\n").expect("a ```json block after the marker");
    let body = &rest[open + "```json\n".len()..];
    let end = body.find("\n```").expect("the json block is closed");
    body[..end].to_string()
}

#[test]
fn readme_request_example_runs() {
    let text = readme();
    let req = json_block_after(&text, "Request (only `samples[].pose` is required):");
    let parsed: Value = serde_json::from_str(&req).expect("the README's request is valid JSON");
    let o = run(&["evaluate", "--input", "-", "--pretty"], &req);
    assert!(o.status.success(), "README request failed: {}", stderr(&o));
    let resp: Value = serde_json::from_slice(&o.stdout).expect("JSON answer");
    assert_eq!(resp["samples"].as_array().map(Vec::len), parsed["samples"].as_array().map(Vec::len));
    // Every response field the README's table names is there.
    let s = &resp["samples"][0];
    for key in [
        "slider_position",
        "force",
        "reactions",
        "friction",
        "contributions",
        "links",
        "singularity",
        "violations",
    ] {
        assert!(s.get(key).is_some(), "README example: sample has no {key:?}");
    }
    // The README's request also parses into the library type (it documents the contract).
    hexaslide::api::from_json::<hexaslide::api::EvaluateRequest>(&req).expect("EvaluateRequest");
}

#[test]
fn readme_first_command_runs_and_holds_the_home_pose() {
    let text = readme();
    let sec = &text[text.find("## Two commands").expect("Two commands section")..];
    let start = sec.find("echo '").expect("an echo '...' command") + "echo '".len();
    let payload = &sec[start..start + sec[start..].find('\'').expect("closing quote")];
    let o = run(&["evaluate", "--input", "-", "--pretty"], payload);
    assert!(o.status.success(), "README first command failed: {}", stderr(&o));
    let resp: Value = serde_json::from_slice(&o.stdout).expect("JSON answer");
    // conventions.md: at rest at home every leg needs about -40.2 N.
    let force = f64s(&resp["samples"][0]["force"], "force");
    for (i, f) in force.iter().enumerate() {
        assert!(
            (f + 40.2).abs() < 0.1,
            "leg {i}: force at rest at home {f} N, conventions.md says about -40.2 N"
        );
    }
    // Mean lambda at home is half the stroke.
    let mean = f64s(&resp["samples"][0]["slider_position"], "slider_position").iter().sum::<f64>() / 6.0;
    assert!((mean - 0.35).abs() < 1e-9, "mean lambda at home {mean}");
    assert_eq!(resp["ok"], true, "home at rest breaks a limit: {}", resp["samples"][0]["violations"]);
}

// ---------------------------------------------------------------------------------------------
// 3. Bad input
// ---------------------------------------------------------------------------------------------

const HOME: &str = "[0,0,0.930172230640337,0,0,0]";

fn eval_fails(what: &str, request: &str, code: i32, needles: &[&str]) -> String {
    let o = run(&["evaluate", "--input", "-"], request);
    assert_fails(what, &o, code, needles)
}

#[test]
fn malformed_and_mistyped_requests_are_refused() {
    eval_fails("malformed JSON", &format!("{{\"samples\":[{{\"pose\":{HOME}}}"), 2, &["line"]);
    eval_fails("not JSON", "hello", 2, &["line 1"]);
    eval_fails("empty input", "", 2, &[]);
    // The README's example of an error line.
    let err = eval_fails(
        "5-element pose",
        r#"{"samples":[{"pose":[0,0,0.93,0,0]}]}"#,
        2,
        &["samples[0].pose", "invalid length 5"],
    );
    assert!(
        err.starts_with("error: samples[0].pose: invalid length 5, expected an array of length 6"),
        "the README documents this error line; got {err:?}"
    );
    eval_fails(
        "7-element velocity",
        &format!(r#"{{"samples":[{{"pose":{HOME},"velocity":[0,0,0,0,0,0,0]}}]}}"#),
        2,
        &["samples[0].velocity"],
    );
    eval_fails("NaN literal", r#"{"samples":[{"pose":[0,0,NaN,0,0,0]}]}"#, 2, &["samples[0].pose[2]"]);
    eval_fails("1e999", r#"{"samples":[{"pose":[0,0,1e999,0,0,0]}]}"#, 2, &["samples[0].pose[2]"]);
    eval_fails(
        "1e999 in an acceleration",
        &format!(r#"{{"samples":[{{"pose":{HOME}}},{{"pose":{HOME},"acceleration":[0,0,0,-1e999,0,0]}}]}}"#),
        2,
        &["samples[1].acceleration[3]"],
    );
    eval_fails(
        "string for a number",
        r#"{"samples":[{"pose":[0,0,"z",0,0,0]}]}"#,
        2,
        &["samples[0].pose[2]"],
    );
    eval_fails(
        "unknown top-level field",
        &format!(r#"{{"frcition":false,"samples":[{{"pose":{HOME}}}]}}"#),
        2,
        &["frcition", "unknown field"],
    );
    eval_fails(
        "unknown sample field",
        &format!(r#"{{"samples":[{{"pose":{HOME},"vel":[0,0,0,0,0,0]}}]}}"#),
        2,
        &["samples[0].vel", "unknown field"],
    );
    eval_fails(
        "unknown wrench field",
        &format!(r#"{{"wrench":{{"torque":[0,0,0]}},"samples":[{{"pose":{HOME}}}]}}"#),
        2,
        &["torque"],
    );
    eval_fails("missing pose", r#"{"samples":[{"t":0}]}"#, 2, &["pose"]);
    eval_fails("missing samples", r#"{"robot":"paper"}"#, 2, &["samples"]);
    eval_fails(
        "unknown link model",
        &format!(r#"{{"link_model":"rigid","samples":[{{"pose":{HOME}}}]}}"#),
        2,
        &["link_model"],
    );
}

#[test]
fn invalid_values_are_refused_naming_the_field() {
    let err = eval_fails(
        "unknown robot",
        &format!(r#"{{"robot":"nope","samples":[{{"pose":{HOME}}}]}}"#),
        2,
        &["robot", "nope"],
    );
    assert!(err.starts_with("error: robot: "), "{err:?}");
    let err = eval_fails("empty samples", r#"{"samples":[]}"#, 2, &["samples"]);
    assert!(err.starts_with("error: samples: "), "{err:?}");
    eval_fails(
        "negative payload mass",
        &format!(
            r#"{{"payload":{{"mass":-1,"cg":[0,0,0],"inertia":[1,1,1]}},"samples":[{{"pose":{HOME}}}]}}"#
        ),
        2,
        &["payload.mass"],
    );
    eval_fails(
        "non-symmetric payload inertia",
        &format!(
            r#"{{"payload":{{"mass":1,"cg":[0,0,0],"inertia":[[1,0.5,0],[0,1,0],[0,0,1]]}},"samples":[{{"pose":{HOME}}}]}}"#
        ),
        3,
        &["payload.inertia", "symmetric"],
    );
    eval_fails(
        "indefinite payload inertia",
        &format!(
            r#"{{"payload":{{"mass":1,"cg":[0,0,0],"inertia":[[1,2,0],[2,1,0],[0,0,1]]}},"samples":[{{"pose":{HOME}}}]}}"#
        ),
        3,
        &["payload.inertia", "semi-definite"],
    );
    for tol in ["0", "-1e-9"] {
        eval_fails(
            "friction_tolerance",
            &format!(r#"{{"friction_tolerance":{tol},"samples":[{{"pose":{HOME}}}]}}"#),
            2,
            &["friction_tolerance"],
        );
    }
}

/// Discriminant of Eq. 8 computed here, at a pose with zero angles.
fn discriminants(x: [f64; 3]) -> Vec<f64> {
    Robot::paper()
        .legs()
        .iter()
        .map(|leg| {
            let d = Vector3::new(x[0], x[1], x[2]) + leg.platform_joint - leg.rail_start;
            let ad = leg.rail_axis.dot(&d);
            ad * ad - d.dot(&d) + leg.link_length * leg.link_length
        })
        .collect()
}

#[test]
fn unreachable_pose_exits_3_naming_the_sample_and_legs() {
    let err = eval_fails(
        "z = 3 m",
        &format!(r#"{{"samples":[{{"pose":{HOME}}},{{"pose":[0,0,3,0,0,0]}}]}}"#),
        3,
        &["samples[1].pose", "unreachable"],
    );
    // Messages number the legs 1..6, like the paper.
    for i in 1..=6 {
        assert!(err.contains(&format!("leg {i}")), "z = 3 m: leg {i} not named: {err:?}");
    }
    // A pose where only some legs fail (found by walking out along y, discriminants here).
    let mut y = 0.0;
    let k = loop {
        y += 0.005;
        let k = discriminants([0.0, y, PAPER_HOME_Z]);
        if k.iter().any(|v| *v < 0.0) {
            break k;
        }
        assert!(y < 2.0, "no unreachable pose found along y");
    };
    assert!(k.iter().any(|v| *v > 0.0), "all legs fail at once along y: {k:?}");
    let err = eval_fails(
        "partly unreachable",
        &format!(r#"{{"samples":[{{"pose":[0,{y},{PAPER_HOME_Z},0,0,0]}}]}}"#),
        3,
        &["samples[0].pose"],
    );
    for (i, v) in k.iter().enumerate() {
        let n = i + 1;
        assert_eq!(
            err.contains(&format!("leg {n} ")),
            *v < 0.0,
            "leg {n} (discriminant {v}) named wrongly in {err:?}"
        );
    }
}

/// An edit of a robot file's JSON.
type EditJson = fn(&mut Value);

fn paper_json() -> Value {
    let o = run(&["robot", "--format", "json"], "");
    assert!(o.status.success());
    serde_json::from_slice(&o.stdout).expect("robot JSON")
}

#[test]
fn inline_robot_value_errors_name_the_robot_path() {
    // The inline paper robot works and gives the same answer as the name.
    let inline =
        json!({"robot": paper_json(), "samples": [{"pose": SAMPLES[2].0, "velocity": SAMPLES[2].1}]});
    let named = json!({"samples": [{"pose": SAMPLES[2].0, "velocity": SAMPLES[2].1}]});
    assert_eq!(evaluate(&inline.to_string())["samples"], evaluate(&named.to_string())["samples"]);
    // A value the document bounds is invalid input (exit 2); a robot whose values are each
    // fine but do not fit together (a rail of zero length) is infeasible (exit 3, HTTP 422).
    let cases: [(&str, i32, EditJson); 4] = [
        ("robot.link.mass", 2, |r| r["link"]["mass"] = json!(-1.0)),
        ("robot.slider.mass", 2, |r| r["slider"]["mass"] = json!(0.0)),
        ("robot.legs[2].rail_end", 3, |r| r["legs"][2]["rail_end"] = r["legs"][2]["rail_start"].clone()),
        ("robot.legs", 2, |r| {
            r["legs"].as_array_mut().unwrap().pop();
        }),
    ];
    for (field, code, edit) in cases {
        let mut robot = paper_json();
        edit(&mut robot);
        let req = json!({"robot": robot, "samples": [{"pose": SAMPLES[0].0}]});
        let err = eval_fails(field, &req.to_string(), code, &[field]);
        assert!(err.starts_with(&format!("error: {field}: ")), "{field}: {err:?}");
    }
}

#[test]
fn inline_robot_structural_errors_name_the_field() {
    // An unknown or mis-shaped field inside an inline robot must be named like anywhere else
    // (README: errors name the field path; unknown fields are refused, not ignored).
    let cases: [(&str, &str, EditJson); 3] = [
        ("unknown link field", "colour", |r| r["link"]["colour"] = json!(1)),
        ("2-element rail_end", "rail_end", |r| r["legs"][2]["rail_end"] = json!([0.0, 0.0])),
        ("string mass", "mass", |r| r["slider"]["mass"] = json!("heavy")),
    ];
    let mut failures = Vec::new();
    for (what, name, edit) in cases {
        let mut robot = paper_json();
        edit(&mut robot);
        let req = json!({"robot": robot, "samples": [{"pose": SAMPLES[0].0}]});
        // Exit 2 and no panic are required outright; the field name is collected so that one
        // run reports every case.
        let err = eval_fails(what, &req.to_string(), 2, &["robot"]);
        if !err.contains(name) {
            failures.push(format!("{what}: stderr does not name {name:?}: {}", err.trim_end()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn robot_files_and_input_files() {
    let dir = temp_dir("files");
    // A request from a file, and a robot file made known by name.
    let mut robot = paper_json();
    robot["name"] = json!("twin");
    let robot_path = dir.join("twin.json");
    std::fs::write(&robot_path, robot.to_string()).expect("write robot");
    let req_path = dir.join("req.json");
    std::fs::write(&req_path, format!(r#"{{"robot":"twin","samples":[{{"pose":{HOME}}}]}}"#))
        .expect("write request");
    let o = run(
        &["evaluate", "--input", req_path.to_str().unwrap(), "--robot-file", robot_path.to_str().unwrap()],
        "",
    );
    assert!(o.status.success(), "evaluate with --robot-file: {}", stderr(&o));
    let resp: Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(resp["robot"], "twin");
    // A TOML robot file with a bad value: exit 2, names the file and the field.
    let toml_text = String::from_utf8(run(&["robot"], "").stdout).expect("utf-8");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, toml_text.replacen("[slider]\nmass = 0.9971", "[slider]\nmass = nan", 1))
        .expect("write");
    let o =
        run(&["evaluate", "--input", req_path.to_str().unwrap(), "--robot-file", bad.to_str().unwrap()], "");
    assert_fails("bad robot file", &o, 2, &["bad.toml", "slider.mass", "finite"]);
    // A missing input file: exit 1.
    let missing = dir.join("does-not-exist.json");
    let o = run(&["evaluate", "--input", missing.to_str().unwrap()], "");
    assert_fails("missing input file", &o, 1, &["does-not-exist.json"]);
    // A missing robot file: exit 1.
    let o = run(
        &["evaluate", "--input", req_path.to_str().unwrap(), "--robot-file", missing.to_str().unwrap()],
        "",
    );
    assert_fails("missing robot file", &o, 1, &["does-not-exist.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 4. study
// ---------------------------------------------------------------------------------------------

struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_csv(path: &std::path::Path) -> Csv {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(str::to_string).collect();
    let rows = lines
        .enumerate()
        .map(|(r, l)| {
            l.split(',')
                .map(|x| {
                    x.parse::<f64>().unwrap_or_else(|e| panic!("{} row {r}: {x:?}: {e}", path.display()))
                })
                .collect()
        })
        .collect();
    Csv { header, rows }
}

fn expected_header() -> Vec<String> {
    let mut h = vec!["t".to_string()];
    for part in ["total", "link_inertia", "slider_friction", "u_friction", "s_friction"] {
        for leg in 1..=6 {
            h.push(format!("{part}_{leg}"));
        }
    }
    h
}

fn run_study(dir: &std::path::Path, extra: &[&str]) -> Vec<(f64, Csv)> {
    let mut args = vec!["study", "--out", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run(&args, "");
    assert!(o.status.success(), "study {extra:?} failed: {}", stderr(&o));
    let mut files: Vec<_> = std::fs::read_dir(dir).expect("out dir").map(|e| e.unwrap().path()).collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_str().unwrap().to_string();
            let rpm: f64 = name
                .strip_prefix("circle_")
                .and_then(|s| s.strip_suffix("rpm.csv"))
                .unwrap_or_else(|| panic!("unexpected file {name}"))
                .parse()
                .expect("rpm in the file name");
            (rpm, read_csv(p))
        })
        .collect()
}

/// Row k at `fast` rpm and row `ratio * k` at `slow` rpm are at the same circle phase; the
/// link-inertia force is a quadratic form in the speed (Pddot, omegadot and omega x I omega all
/// scale with the square of the speed at a fixed phase, T1 depends on the position only), so it
/// must scale exactly by (fast/slow)².
fn assert_link_inertia_scales(fast: &Csv, slow: &Csv, ratio: usize, what: &str) {
    let factor = (ratio * ratio) as f64;
    let col0 = fast.header.iter().position(|h| h == "link_inertia_1").expect("link_inertia_1");
    let mut checked = 0;
    for leg in 0..6 {
        let c = col0 + leg;
        let scale = fast.rows.iter().fold(0.0_f64, |m, r| m.max(r[c].abs()));
        assert!(scale > 0.1, "{what}: link inertia of leg {} is negligible ({scale} N)", leg + 1);
        for (k, row) in fast.rows.iter().enumerate() {
            let j = ratio * k;
            if j >= slow.rows.len() {
                break;
            }
            assert!(
                (row[0] - slow.rows[j][0] / ratio as f64).abs() < 1e-12,
                "{what}: row {k} t = {} vs row {j} t = {}",
                row[0],
                slow.rows[j][0]
            );
            let (a, b) = (row[c], factor * slow.rows[j][c]);
            assert!(
                (a - b).abs() <= 1e-9 * scale,
                "{what}: leg {} row {k} (t = {}): link inertia {a} N vs {factor} x {} = {b} N",
                leg + 1,
                row[0],
                slow.rows[j][c]
            );
            checked += 1;
        }
    }
    assert!(checked >= 6 * 150, "{what}: only {checked} pairs compared");
}

#[test]
fn study_writes_three_csv_files_with_quadratic_link_inertia() {
    let dir = temp_dir("study");
    let files = run_study(&dir, &[]);
    let rpms: Vec<f64> = files.iter().map(|f| f.0).collect();
    assert_eq!(rpms, vec![20.0, 40.0, 60.0], "study files");
    for (rpm, csv) in &files {
        assert_eq!(csv.header, expected_header(), "{rpm} rpm: header");
        assert_eq!(csv.rows.len(), 601, "{rpm} rpm: 601 samples (602 lines)");
        for (k, row) in csv.rows.iter().enumerate() {
            assert_eq!(row.len(), 31, "{rpm} rpm row {k}: column count");
            assert!(row.iter().all(|x| x.is_finite()), "{rpm} rpm row {k}: non-finite value {row:?}");
            assert!((row[0] - 0.005 * k as f64).abs() < 1e-12, "{rpm} rpm row {k}: t = {}", row[0]);
        }
    }
    let text = std::fs::read_to_string(dir.join("circle_20rpm.csv")).unwrap();
    assert_eq!(text.lines().count(), 602);
    let (c20, c40, c60) = (&files[0].1, &files[1].1, &files[2].1);
    assert_link_inertia_scales(c60, c20, 3, "60 vs 20 rpm");
    assert_link_inertia_scales(c40, c20, 2, "40 vs 20 rpm");
    // The totals do not scale like that (gravity dominates): the columns are not mixed up.
    let tot = expected_header().iter().position(|h| h == "total_1").unwrap();
    assert!(
        (c60.rows[10][tot] - 9.0 * c20.rows[30][tot]).abs() > 1.0,
        "total_1 scales like an inertia force"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn study_exact_link_model_scales_the_same() {
    let dir = temp_dir("study-exact");
    let files = run_study(&dir, &["--rpm", "20,60", "--link-model", "exact"]);
    assert_eq!(files.iter().map(|f| f.0).collect::<Vec<_>>(), vec![20.0, 60.0]);
    assert_link_inertia_scales(&files[1].1, &files[0].1, 3, "exact, 60 vs 20 rpm");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn study_refuses_bad_speeds() {
    let dir = temp_dir("study-bad");
    let o = run(&["study", "--out", dir.to_str().unwrap(), "--rpm", "-5"], "");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert_ne!(o.status.code(), Some(0), "study --rpm -5 succeeded");
    let o = run(&["study", "--out", dir.to_str().unwrap(), "--rpm", "abc"], "");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert_eq!(o.status.code(), Some(2), "clap refuses a non-number");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 5. robot
// ---------------------------------------------------------------------------------------------

#[test]
fn robot_command_formats_and_unknown_name() {
    for args in [&["robot"][..], &["robot", "--format", "toml"], &["robot", "paper", "--format", "json"]] {
        let o = run(args, "");
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(!o.stdout.is_empty(), "{args:?}: no output");
    }
    let json_out = run(&["robot", "--format", "json"], "");
    serde_json::from_slice::<Value>(&json_out.stdout).expect("robot --format json is JSON");
    let toml_out = run(&["robot", "--format", "toml"], "");
    String::from_utf8(toml_out.stdout).unwrap().parse::<toml::Table>().expect("robot --format toml is TOML");
    let o = run(&["robot", "nope"], "");
    assert_fails("robot nope", &o, 2, &["robot", "nope"]);
    let o = run(&["robot", "--format", "yaml"], "");
    assert!(!stderr(&o).contains("panicked"));
    assert_eq!(o.status.code(), Some(2), "unknown format");
}

/// Runs `args` with standard output a pipe whose reading end is already closed.
fn run_into_closed_pipe(args: &[&str], stdin: &str) -> Output {
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    {
        let mut sin = child.stdin.take().unwrap();
        let _ = sin.write_all(stdin.as_bytes());
    }
    child.wait_with_output().expect("wait")
}

#[test]
fn closed_stdout_is_not_a_panic() {
    // main.rs: "A closed pipe (`hexaslide evaluate ... | head`) is not an error."
    let dir = temp_dir("pipe");
    let req = format!(r#"{{"samples":[{{"pose":{HOME}}}]}}"#);
    let out_dir = dir.to_str().unwrap().to_string();
    let cases: [(&str, Vec<&str>, &str); 3] = [
        ("evaluate", vec!["evaluate", "--input", "-"], req.as_str()),
        ("robot", vec!["robot"], ""),
        ("study", vec!["study", "--out", out_dir.as_str(), "--rpm", "20"], ""),
    ];
    let mut failures = Vec::new();
    for (what, args, stdin) in cases {
        let o = run_into_closed_pipe(&args, stdin);
        let err = stderr(&o);
        if err.contains("panicked") || o.status.code() != Some(0) {
            failures.push(format!(
                "`hexaslide {}` into a closed pipe: exit {:?}, stderr: {}",
                args.join(" "),
                o.status.code(),
                err.lines().take(2).collect::<Vec<_>>().join(" | ")
            ));
        }
        let _ = what;
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------------------------
// fk (README: `hexaslide fk --input FILE`)
// ---------------------------------------------------------------------------------------------

#[test]
fn fk_inverts_the_library_ik_and_refuses_bad_requests() {
    let robot = Robot::paper();
    let x = [0.04, -0.03, PAPER_HOME_Z + 0.03, 0.06, -0.05, 0.08];
    let lambda = hexaslide::kinematics::inverse_kinematics_position(&robot, &x).expect("reachable").0;
    let o = run(&["fk", "--input", "-"], &json!({ "slider_position": lambda }).to_string());
    assert!(o.status.success(), "fk failed: {}", stderr(&o));
    let resp: Value = serde_json::from_slice(&o.stdout).expect("fk prints JSON");
    for key in ["robot", "pose", "iterations", "residual", "singularity"] {
        assert!(resp.get(key).is_some(), "fk response has no {key:?}: {resp}");
    }
    let pose = f64s(&resp["pose"], "pose");
    for k in 0..6 {
        assert!((pose[k] - x[k]).abs() < 1e-10, "fk pose[{k}] = {} vs {}", pose[k], x[k]);
    }
    assert!(resp["residual"].as_f64().unwrap() <= 1e-12);
    let lam = json!(lambda).to_string();
    let cases: [(&str, String, i32, &[&str]); 6] = [
        (
            "5 slider positions",
            r#"{"slider_position":[0.3,0.3,0.3,0.3,0.3]}"#.into(),
            2,
            &["slider_position"],
        ),
        (
            "one iteration",
            format!(r#"{{"slider_position":{lam},"max_iterations":1}}"#),
            3,
            &["slider_position"],
        ),
        (
            "zero iterations",
            format!(r#"{{"slider_position":{lam},"max_iterations":0}}"#),
            2,
            &["max_iterations"],
        ),
        ("zero tolerance", format!(r#"{{"slider_position":{lam},"tolerance":0}}"#), 2, &["tolerance"]),
        ("impossible sliders", r#"{"slider_position":[5,5,5,5,5,5]}"#.into(), 3, &["slider_position"]),
        (
            "unreachable start",
            format!(r#"{{"slider_position":{lam},"initial":[0,0,3,0,0,0]}}"#),
            3,
            &["initial"],
        ),
    ];
    for (what, req, code, needles) in cases {
        let o = run(&["fk", "--input", "-"], &req);
        assert_fails(what, &o, code, needles);
    }
}
