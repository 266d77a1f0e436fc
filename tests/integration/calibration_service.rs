//! Calibration on every wire (issue 22): `hexaslide calibrate`, `POST /v1/calibrate` and gRPC
//! `Calibrate`, through the real binary and a real server on loopback. The data come from a
//! perturbed machine and its IK (`super::calibration`'s generator); the independent check is
//! that the calibrated robot file, passed back as a robot, puts the platform where the true
//! machine does (forward kinematics of the true encoder readings).

use hexaslide::api::Robots;
use hexaslide::api::calibration::{CalibrateRequest, calibrate};
use hexaslide::calibration::{Measurement, Observation};
use hexaslide::cancel::Cancel;
use hexaslide::kinematics::inverse_kinematics_position;
use hexaslide::model::{Pose, Robot};
use hexaslide_client::{Code, pb};
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde_json::{Value, json};

use crate::calibration::{Kind, random_poses, simulate, truth};
use crate::service::{post, start_default};

fn measurement_json(m: &Measurement) -> Value {
    let v3 = |v: &nalgebra::Vector3<f64>| json!([v.x, v.y, v.z]);
    let mut o = json!({ "slider_position": m.slider_position });
    match &m.observation {
        Observation::Pose(p) => o["pose"] = json!(p),
        Observation::Points(ps) => {
            o["points"] =
                ps.iter().map(|p| json!({ "target": v3(&p.target), "position": v3(&p.position) })).collect()
        }
        Observation::BallBar(b) => {
            o["ball_bar"] = json!({ "base": v3(&b.base), "platform": v3(&b.platform), "length": b.length })
        }
    }
    o
}

fn measurement_pb(m: &Measurement) -> pb::CalibrationMeasurement {
    let v = |v: &nalgebra::Vector3<f64>| v.as_slice().to_vec();
    let mut o =
        pb::CalibrationMeasurement { slider_position: m.slider_position.to_vec(), ..Default::default() };
    match &m.observation {
        Observation::Pose(p) => o.pose = p.to_vec(),
        Observation::Points(ps) => {
            o.points = ps
                .iter()
                .map(|p| pb::CalibrationPoint { target: v(&p.target), position: v(&p.position) })
                .collect()
        }
        Observation::BallBar(b) => {
            o.ball_bar = Some(pb::BallBar { base: v(&b.base), platform: v(&b.platform), length: b.length })
        }
    }
    o
}

/// A fit set (poses, points and ball bars of the true machine, noise-free), a held-out set
/// (poses), and the held-out poses themselves.
fn data(seed: u64) -> (Robot, Vec<Measurement>, Vec<Measurement>, Vec<Pose>) {
    let t = truth(seed).spec();
    let mut rng = StdRng::seed_from_u64(seed + 1);
    let kinds = [Kind::Pose, Kind::Points, Kind::BallBar];
    let fit = simulate(&t, &random_poses(&mut rng, 36), |i| kinds[i % 3], None);
    let held_poses = random_poses(&mut rng, 6);
    let held = simulate(&t, &held_poses, |_| Kind::Pose, None);
    (Robot::new(t).unwrap(), fit, held, held_poses)
}

/// A `POST /v1/calibrate` body that fits: `n` exact poses of the paper machine itself.
pub(crate) fn nominal_body(n: usize) -> String {
    let mut rng = StdRng::seed_from_u64(1);
    let ms = simulate(&hexaslide::model::paper_spec(), &random_poses(&mut rng, n), |_| Kind::Pose, None);
    body(&ms, &[]).to_string()
}

/// The same as a gRPC request.
pub(crate) fn nominal_request(n: usize) -> pb::CalibrateRequest {
    let mut rng = StdRng::seed_from_u64(1);
    let ms = simulate(&hexaslide::model::paper_spec(), &random_poses(&mut rng, n), |_| Kind::Pose, None);
    pb::CalibrateRequest { measurements: ms.iter().map(measurement_pb).collect(), ..Default::default() }
}

fn body(fit: &[Measurement], held: &[Measurement]) -> Value {
    json!({
        "measurements": fit.iter().map(measurement_json).collect::<Vec<_>>(),
        "validation": held.iter().map(measurement_json).collect::<Vec<_>>(),
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn calibrate_over_http_gives_a_robot_file_that_places_the_platform_where_the_true_machine_does() {
    let (t, fit, held, held_poses) = data(40);
    let req = body(&fit, &held).to_string();
    let s = start_default().await;
    let r = post(&s.url("/v1/calibrate"), &req).await;
    assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
    // The CLI's JSON (the library's answer), byte for byte.
    let lib: CalibrateRequest = hexaslide::api::from_json(&req).unwrap();
    let want = calibrate(&Robots::builtin(), &lib, &Cancel::default()).unwrap();
    assert_eq!(String::from_utf8(r.body.clone()).unwrap(), serde_json::to_string(&want).unwrap() + "\n");
    let v = r.json();
    assert_eq!(v["rank"], 54);
    assert_eq!(v["parameters"].as_array().unwrap().len(), 54);
    assert_eq!(v["parameters"][9 + 5]["name"], "legs[1].platform_joint[0]");
    assert_eq!(v["robot"]["name"], "paper-calibrated");
    let val = &v["residual"]["validation"];
    assert!(val["before"]["position"]["max"].as_f64().unwrap() > 2e-4, "{val}");
    assert!(val["after"]["position"]["max"].as_f64().unwrap() < 1e-9, "{val}");
    assert!(val["after"]["orientation"]["rms"].as_f64().unwrap() < 1e-8, "no NaN (null): {val}");
    // The calibrated file as an inline robot: FK of the true encoder readings gives the true
    // pose (the nominal robot is off by a fraction of a millimetre).
    for (m, pose) in held.iter().zip(&held_poses) {
        let (lambda, _) = inverse_kinematics_position(&t, pose).unwrap();
        assert_eq!(m.slider_position, lambda);
        let fk = |robot: Value| {
            json!({ "robot": robot, "slider_position": lambda, "tolerance": 1e-13 }).to_string()
        };
        let after = post(&s.url("/v1/fk"), &fk(v["robot"].clone())).await;
        assert_eq!(after.status, 200, "{}", String::from_utf8_lossy(&after.body));
        let before = post(&s.url("/v1/fk"), &fk(json!("paper"))).await.json();
        let after = after.json();
        let err = |a: &Value| {
            (0..3).map(|k| (a["pose"][k].as_f64().unwrap() - pose[k]).powi(2)).sum::<f64>().sqrt()
        };
        assert!(err(&after) < 1e-9, "calibrated: {:e}", err(&after));
        assert!(err(&before) > 1e-5, "nominal: {:e}", err(&before));
    }
    // gRPC: the same numbers.
    let c = s.client().await;
    let g = c
        .calibrate(pb::CalibrateRequest {
            measurements: fit.iter().map(measurement_pb).collect(),
            validation: held.iter().map(measurement_pb).collect(),
            ..Default::default()
        })
        .await
        .unwrap();
    assert_eq!(g.rank, 54);
    assert_eq!(g.iterations as usize, want.iterations);
    assert_eq!(g.condition, want.condition);
    for (a, b) in g.parameters.iter().zip(&want.parameters) {
        assert_eq!(
            (&a.name, a.calibrated, a.std, a.identifiable),
            (&b.name, b.calibrated, b.std, b.identifiable)
        );
    }
    let robot = g.robot.unwrap();
    assert_eq!(robot.name, "paper-calibrated");
    for (a, b) in robot.legs.iter().zip(&want.robot.legs) {
        assert_eq!(a.rail_start, b.rail_start.to_vec());
        assert_eq!(a.platform_joint, b.platform_joint.to_vec());
        assert_eq!(a.zero, (b.zero != 0.0).then_some(b.zero));
        assert_eq!(a.link_length, b.link_length);
    }
    let va = g.validation_after.unwrap();
    assert_eq!(
        va.position.unwrap().max,
        want.residual.validation.as_ref().unwrap().after.position.unwrap().max
    );
    assert_eq!(g.fit_before.unwrap().per_measurement, want.residual.fit.before.per_measurement);
    s.stop().await;
}

/// A valid measurement (a pose at home) with `f` applied to its JSON.
fn one(f: impl Fn(&mut Value)) -> Value {
    let home = Robot::paper().home();
    let (lambda, _) = inverse_kinematics_position(&Robot::paper(), &home).unwrap();
    let mut m = json!({ "slider_position": lambda, "pose": home });
    f(&mut m);
    m
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn calibrate_errors_name_the_field_on_both_wires() {
    let (_, fit, _, _) = data(50);
    let good: Vec<Value> = fit.iter().map(measurement_json).collect();
    let with_first = |m: Value| {
        let mut list = good.clone();
        list[0] = m;
        json!({ "measurements": list })
    };
    let s = start_default().await;
    let cases: Vec<(Value, u16, &str, &str)> = vec![
        (
            with_first(one(|m| {
                m["ball_bar"] = json!({"base": [0, 0, 0.5], "platform": [0, 0, 0], "length": 0.4})
            })),
            400,
            "measurements[0]",
            "exactly one of pose, points or ball_bar; this one has 2",
        ),
        (with_first(one(|m| m["pose"] = json!([0, 0, 0.93, 0, 0]))), 400, "measurements[0].pose", "length 5"),
        (with_first(one(|m| m["points"] = json!([]))), 400, "measurements[0]", "exactly one"),
        (
            with_first(one(|m| m["pose"] = json!([0, 0, 3, 0, 0, 0]))),
            422,
            "measurements[0].pose",
            "nominal robot",
        ),
        (
            with_first(one(|m| {
                m["slider_position"][2] = json!(m["slider_position"][2].as_f64().unwrap() + 0.2)
            })),
            422,
            "measurements[0].slider_position[2]",
            "from the nominal robot's slider position",
        ),
        (
            with_first(one(|m| {
                m.as_object_mut().unwrap().remove("pose");
                m["points"] = json!([{ "target": [5, 0, 0], "position": [5, 0, 0.93] }]);
            })),
            422,
            "measurements[0].points[0].target",
            "beyond the machine's reach",
        ),
        (
            with_first(one(|m| {
                m.as_object_mut().unwrap().remove("pose");
                m["ball_bar"] = json!({"base": [0, 0, 0.5], "platform": [0, 0, 0], "length": -1});
            })),
            400,
            "measurements[0].ball_bar.length",
            "must be > 0",
        ),
        (
            json!({ "measurements": good[..3] }),
            422,
            "measurements",
            "measurement equations cannot determine 54 parameters",
        ),
        (json!({ "measurements": [] }), 400, "measurements", "at least one"),
        (json!({ "measurements": good, "noise": { "position": -1 } }), 400, "noise.position", "> 0"),
        (
            json!({ "measurements": good, "parameters": ["rails", "rails"] }),
            400,
            "parameters[1]",
            "second time",
        ),
        (json!({ "measurements": good, "parameters": ["rail"] }), 400, "parameters[0]", "unknown variant"),
        (json!({ "measurements": good, "max_iterations": 0 }), 400, "max_iterations", "between 1 and 1000"),
        (json!({ "measurements": good, "name": " " }), 400, "name", "must not be empty"),
        (json!({ "measurements": good, "robot": "nope" }), 404, "robot", "nope"),
        (
            json!({ "measurements": good, "max_iterations": 1 }),
            422,
            "measurements",
            "did not converge in 1 iterations",
        ),
    ];
    for (body, status, field, needle) in &cases {
        let r = post(&s.url("/v1/calibrate"), &body.to_string()).await;
        assert_eq!(r.status, *status, "{field}: {}", String::from_utf8_lossy(&r.body));
        let p = r.problem();
        assert_eq!(p.field, *field, "{}", p.detail);
        assert!(p.detail.contains(needle), "{field}: {:?} does not mention {needle:?}", p.detail);
    }
    // gRPC: the same fields, INVALID_ARGUMENT / FAILED_PRECONDITION.
    let c = s.client().await;
    let ms: Vec<pb::CalibrationMeasurement> = fit.iter().map(measurement_pb).collect();
    let mut short = ms.clone();
    short[1].slider_position.pop();
    let e =
        c.calibrate(pb::CalibrateRequest { measurements: short, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("measurements[1].slider_position"));
    let e = c
        .calibrate(pb::CalibrateRequest {
            measurements: ms.clone(),
            parameters: vec![1, 9],
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("parameters[1]"));
    let e = c
        .calibrate(pb::CalibrateRequest { measurements: ms[..3].to_vec(), ..Default::default() })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    assert!(
        e.message().contains("16 measurement equations cannot determine 54 parameters"),
        "{}",
        e.message()
    );
    let e = c
        .calibrate(pb::CalibrateRequest {
            measurements: ms,
            noise: Some(pb::CalibrationNoise { slider: Some(0.0), ..Default::default() }),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("noise.slider"));
    s.stop().await;
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hexaslide-calibrate-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn calibrate_cli_writes_a_toml_robot_file_that_other_commands_read() {
    let (t, fit, held, held_poses) = data(60);
    let dir = temp_dir("cli");
    let input = dir.join("request.json");
    std::fs::write(&input, body(&fit, &held).to_string()).unwrap();
    let out = dir.join("calibrated.toml");
    let o = crate::cli::run(
        &["calibrate", "--input", input.to_str().unwrap(), "--output", out.to_str().unwrap()],
        "",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rank"], 54);
    let toml = std::fs::read_to_string(&out).unwrap();
    assert!(toml.contains("name = \"paper-calibrated\""), "{toml}");
    assert!(toml.contains("link_length = "), "{toml}");
    assert!(toml.contains("zero = "), "{toml}");
    // The TOML is the answer's robot, and `fk --robot-file` reads it back by name.
    let file = hexaslide::api::RobotFile::from_toml_str(&toml).unwrap();
    assert_eq!(serde_json::to_value(&file).unwrap(), v["robot"]);
    let (lambda, _) = inverse_kinematics_position(&t, &held_poses[0]).unwrap();
    let req =
        json!({ "robot": "paper-calibrated", "slider_position": lambda, "tolerance": 1e-13 }).to_string();
    let o = crate::cli::run(&["fk", "--input", "-", "--robot-file", out.to_str().unwrap()], &req);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fk: Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in 0..6 {
        assert!((fk["pose"][k].as_f64().unwrap() - held_poses[0][k]).abs() < 1e-9, "{k}: {fk}");
    }
    // JSON output for a .json name.
    let out_json = dir.join("calibrated.json");
    let o = crate::cli::run(
        &["calibrate", "--input", "-", "--output", out_json.to_str().unwrap()],
        &body(&fit, &[]).to_string(),
    );
    assert!(o.status.success());
    let file: Value = serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap();
    assert_eq!(file, serde_json::from_slice::<Value>(&o.stdout).unwrap()["robot"]);
    // Errors: exit 2 for a bad value, 3 for too few equations; nothing on stdout, no file.
    let gone = dir.join("never.toml");
    let few = json!({ "measurements": body(&fit[..3], &[])["measurements"] }).to_string();
    let o = crate::cli::run(&["calibrate", "--input", "-", "--output", gone.to_str().unwrap()], &few);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty() && !gone.exists());
    assert!(String::from_utf8_lossy(&o.stderr).contains("error: measurements: 16 measurement equations"));
    let bad =
        json!({ "measurements": body(&fit, &[])["measurements"], "noise": { "length": 0 } }).to_string();
    let o = crate::cli::run(&["calibrate", "--input", "-"], &bad);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("noise.length"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}
