//! The drive side (issue 29 part 5): a robot's `[drive]` (and a leg's own) turns every answer's
//! slider motion and force into motor setpoints. The expected numbers are computed here from
//! the README's equations, with the answer's own force, acceleration, speed and position:
//! tau_m = F lead / (2 pi n) k + (J_m + J_s / n²) 2 pi n lambdaddot / lead, with k = 1 / eta
//! when the motor drives the slider (F lambdadot >= 0) and k = eta when the slider back-drives
//! the motor (F lambdadot < 0); speed = 60 n lambdadot / lead (rpm), position = counts n lambda / lead.
//! Bad drive fields are refused naming the field; the section survives TOML and JSON round
//! trips; CSV columns carry the units and the JSON's numbers.

use std::f64::consts::PI;

use hexaslide::api::RobotFile;
use hexaslide::api::model_file::DriveFile;
use hexaslide::model::Robot;
use hexaslide::service::Config;
use hexaslide::service::convert::robot_out;
use hexaslide_client::pb;
use serde_json::{Value, json};

use super::service::{post, start};

/// The drive of every leg in these tests.
fn common() -> DriveFile {
    DriveFile {
        screw_lead: Some(0.01),
        efficiency: Some(0.9),
        motor_inertia: Some(5e-5),
        screw_inertia: Some(2e-4),
        gear_ratio: Some(2.0),
        encoder_counts: Some(131_072.0),
    }
}

/// Leg 3 (index 2) has its own gear and efficiency.
fn leg2() -> DriveFile {
    DriveFile { gear_ratio: Some(3.0), efficiency: Some(0.8), ..DriveFile::default() }
}

/// The paper machine with drives, named "driven".
fn driven() -> RobotFile {
    let mut f = RobotFile::from_spec(Robot::paper().spec());
    f.name = "driven".into();
    f.drive = Some(common());
    f.legs[2].drive = Some(leg2());
    f
}

/// The drive parameters of leg `i` as this test merges them: (lead, eta, J_m, J_s, n, counts).
fn params(i: usize) -> (f64, f64, f64, f64, f64, f64) {
    let (n, eta) = if i == 2 { (3.0, 0.8) } else { (2.0, 0.9) };
    (0.01, eta, 5e-5, 2e-4, n, 131_072.0)
}

fn six(v: &Value) -> [f64; 6] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    assert_eq!(a.len(), 6, "{v}");
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{what}: got {got}, want {want}");
}

/// What a checked sample showed: the largest share of the rotor and screw inertia in a
/// torque, and how many legs the motor drove (F lambdadot >= 0) or was back-driven by.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    inertia_share: f64,
    driving: usize,
    back_driven: usize,
}

impl Seen {
    fn and(self, o: Seen) -> Seen {
        Seen {
            inertia_share: self.inertia_share.max(o.inertia_share),
            driving: self.driving + o.driving,
            back_driven: self.back_driven + o.back_driven,
        }
    }
}

/// Checks the motor numbers of one sample against the equations, from its own slider motion
/// and force: the efficiency divides the load's share when the motor drives the slider
/// (F lambdadot >= 0) and multiplies it when the slider back-drives the motor.
#[allow(clippy::too_many_arguments)]
fn check_motor(
    what: &str,
    lambda: &[f64; 6],
    lambda_dot: &[f64; 6],
    lambda_ddot: &[f64; 6],
    force: &[f64; 6],
    torque: &[f64; 6],
    speed: &[f64; 6],
    position: &[f64; 6],
) -> Seen {
    let mut seen = Seen::default();
    for i in 0..6 {
        let (lead, eta, jm, js, n, counts) = params(i);
        let alpha = 2.0 * PI * n * lambda_ddot[i] / lead;
        let inertial = (jm + js / (n * n)) * alpha;
        let ideal = force[i] * lead / (2.0 * PI * n);
        let back_driven = force[i] * lambda_dot[i] < 0.0;
        let load = if back_driven { ideal * eta } else { ideal / eta };
        if back_driven {
            seen.back_driven += 1;
        } else {
            seen.driving += 1;
        }
        let want = load + inertial;
        close(torque[i], want, &format!("{what}: motor_torque[{i}]"));
        close(speed[i], 60.0 * n * lambda_dot[i] / lead, &format!("{what}: motor_speed[{i}]"));
        close(position[i], counts * n * lambda[i] / lead, &format!("{what}: motor_position[{i}]"));
        seen.inertia_share = seen.inertia_share.max(inertial.abs() / want.abs().max(1e-12));
    }
    seen
}

fn check_sample(what: &str, s: &Value) -> Seen {
    check_motor(
        what,
        &six(&s["slider_position"]),
        &six(&s["slider_velocity"]),
        &six(&s["slider_acceleration"]),
        &six(&s["force"]),
        &six(&s["motor_torque"]),
        &six(&s["motor_speed"]),
        &six(&s["motor_position"]),
    )
}

/// A moving sample near home: every leg moves and accelerates.
const MOVING: &str = r#"{"t":0.25,"pose":[0.02,-0.01,0.94,0.02,-0.03,0.05],
    "velocity":[0.3,-0.2,0.1,0.4,0.2,-0.3],"acceleration":[6.0,-4.0,3.0,8.0,-5.0,10.0]}"#;

fn evaluate_body(robot: &RobotFile) -> String {
    format!(r#"{{"robot":{},"samples":[{MOVING}]}}"#, serde_json::to_string(robot).unwrap())
}

fn inline(robot: &RobotFile) -> Option<pb::RobotRef> {
    Some(pb::RobotRef { robot: Some(pb::robot_ref::Robot::Inline(robot_out(robot))) })
}

fn moving_pb() -> pb::SampleIn {
    let v: Value = serde_json::from_str(MOVING).unwrap();
    pb::SampleIn {
        t: 0.25,
        pose: six(&v["pose"]).to_vec(),
        velocity: six(&v["velocity"]).to_vec(),
        acceleration: six(&v["acceleration"]).to_vec(),
        wrench: None,
    }
}

fn arr(v: &[f64]) -> [f64; 6] {
    v.try_into().unwrap_or_else(|_| panic!("6 numbers, got {}", v.len()))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_answers_motor_torque_speed_and_counts_over_http_and_grpc() {
    let s = start(Config::default()).await;
    let robot = driven();

    // HTTP: the JSON sample carries the three motor arrays, matching the equations.
    let reply = post(&s.url("/v1/evaluate"), &evaluate_body(&robot)).await;
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    let body = reply.json();
    let sample = &body["samples"][0];
    let seen = check_sample("HTTP evaluate", sample);
    // The rotor and screw inertia are a real part of the torque at these accelerations.
    assert!(seen.inertia_share > 0.05, "the inertia term is only {} of the torque", seen.inertia_share);
    // ... and with include [] (only t, slider motion and force) they are still there.
    let bare = format!(
        r#"{{"robot":{},"include":[],"samples":[{MOVING}]}}"#,
        serde_json::to_string(&robot).unwrap()
    );
    let b = post(&s.url("/v1/evaluate"), &bare).await.json();
    assert_eq!(b["samples"][0]["motor_torque"], sample["motor_torque"]);
    // A long answer (computed a chunk of 2,048 samples at a time as it is sent, past the 8 MiB
    // held back): every sample's motor numbers, in every chunk, are the equations' too.
    let n = 5000;
    let long = format!(
        r#"{{"robot":{},"samples":[{}]}}"#,
        serde_json::to_string(&robot).unwrap(),
        vec![MOVING; n].join(",")
    );
    let reply = post(&s.url("/v1/evaluate"), &long).await;
    assert_eq!(reply.status, 200);
    assert!(reply.body.len() > 8 << 20, "the answer streams: {} bytes", reply.body.len());
    let samples = reply.json()["samples"].as_array().unwrap().clone();
    assert_eq!(samples.len(), n);
    for (k, x) in samples.iter().enumerate() {
        check_sample(&format!("HTTP evaluate, long answer, sample {k}"), x);
    }

    // Without a drive the fields are absent, not zeros.
    let paper = post(&s.url("/v1/evaluate"), &format!(r#"{{"samples":[{MOVING}]}}"#)).await.json();
    for k in ["motor_torque", "motor_speed", "motor_position"] {
        assert!(paper["samples"][0].get(k).is_none(), "{k} without a drive: {}", paper["samples"][0]);
    }

    // gRPC: the same numbers in SampleOut, and in the columns of a sample_columns request.
    let client = s.client().await;
    let got = client
        .evaluate(pb::EvaluateRequest {
            robot: inline(&robot),
            samples: vec![moving_pb()],
            ..Default::default()
        })
        .await
        .expect("gRPC evaluate");
    let g = &got.samples[0];
    check_motor(
        "gRPC evaluate",
        &arr(&g.slider_position),
        &arr(&g.slider_velocity),
        &arr(&g.slider_acceleration),
        &arr(&g.force),
        &arr(&g.motor_torque),
        &arr(&g.motor_speed),
        &arr(&g.motor_position),
    );
    assert_eq!(arr(&g.motor_torque), six(&sample["motor_torque"]), "gRPC and HTTP agree");
    let m = moving_pb();
    let cols = client
        .evaluate(pb::EvaluateRequest {
            robot: inline(&robot),
            sample_columns: Some(pb::SampleInColumns {
                t: vec![m.t, m.t],
                pose: [m.pose.clone(), m.pose.clone()].concat(),
                velocity: [m.velocity.clone(), m.velocity.clone()].concat(),
                acceleration: [m.acceleration.clone(), m.acceleration.clone()].concat(),
            }),
            ..Default::default()
        })
        .await
        .expect("gRPC evaluate, columns")
        .columns
        .expect("columns");
    assert_eq!(cols.motor_torque.len(), 12);
    assert_eq!(arr(&cols.motor_torque[6..]), arr(&g.motor_torque));
    assert_eq!(arr(&cols.motor_speed[..6]), arr(&g.motor_speed));
    assert_eq!(arr(&cols.motor_position[..6]), arr(&g.motor_position));
    let without = client
        .evaluate(pb::EvaluateRequest { samples: vec![moving_pb()], ..Default::default() })
        .await
        .expect("gRPC evaluate, paper");
    assert!(without.samples[0].motor_torque.is_empty(), "no drive: no motor numbers");
    s.stop().await;
}

/// A short plan near home: a 30 mm move along x and a tilt, sampled at 1 ms.
fn plan_body(robot: &RobotFile) -> String {
    format!(
        r#"{{"robot":{},"waypoints":[{{"pose":[0,0,0.930172230640337,0,0,0]}},{{"pose":[0.03,0,0.930172230640337,0.05,0,0]}}],"sample_period":0.001}}"#,
        serde_json::to_string(robot).unwrap()
    )
}

async fn post_accept(url: &str, accept: &str, body: &str) -> (u16, String) {
    use bytes::Bytes;
    use http_body_util::{BodyExt, Full};
    let client = hyper_util::client::legacy::Client::builder(hyper_util::rt::TokioExecutor::new())
        .build_http::<Full<Bytes>>();
    let req = hyper::Request::builder()
        .method("POST")
        .uri(url)
        .header("content-type", "application/json")
        .header("accept", accept)
        .body(Full::new(Bytes::from(body.to_string())))
        .unwrap();
    let res = client.request(req).await.unwrap();
    let status = res.status().as_u16();
    let body = res.into_body().collect().await.unwrap().to_bytes();
    (status, String::from_utf8(body.to_vec()).unwrap())
}

/// The CSV's header and rows, as numbers by column name.
fn csv_columns(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().expect("a header").split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_carries_the_motor_setpoints_in_json_csv_ndjson_and_grpc() {
    let s = start(Config::default()).await;
    let robot = driven();
    let body = plan_body(&robot);
    let url = s.url("/v1/plan");

    let (status, json_text) = post_accept(&url, "application/json", &body).await;
    assert_eq!(status, 200, "{json_text}");
    let plan: Value = serde_json::from_str(&json_text).unwrap();
    let samples = plan["samples"].as_array().unwrap();
    assert!(samples.len() > 20, "{} samples", samples.len());
    let mut seen = Seen::default();
    for (k, smp) in samples.iter().enumerate() {
        seen = seen.and(check_sample(&format!("plan sample {k}"), smp));
    }
    assert!(seen.inertia_share > 0.01, "the plan never accelerates the rotors noticeably ({seen:?})");
    // Both sides of the efficiency are exercised: legs pushed by their motor and legs braking.
    assert!(seen.driving > 0 && seen.back_driven > 0, "{seen:?}");

    // CSV: the motor columns with their units, after the force, holding the JSON's numbers.
    let (status, csv) = post_accept(&url, "text/csv", &body).await;
    assert_eq!(status, 200, "{csv}");
    let (header, rows) = csv_columns(&csv);
    let force_end = header.iter().position(|h| h == "force_6_N").expect("force_6_N") + 1;
    let mut want = Vec::new();
    for (q, unit) in [("motor_torque", "Nm"), ("motor_speed", "rpm"), ("motor_position", "counts")] {
        for leg in 1..=6 {
            want.push(format!("{q}_{leg}_{unit}"));
        }
    }
    assert_eq!(header[force_end..], want[..], "the motor columns end the CSV header");
    assert_eq!(rows.len(), samples.len());
    for (row, smp) in rows.iter().zip(samples) {
        let mut json_numbers = Vec::new();
        for q in ["motor_torque", "motor_speed", "motor_position"] {
            json_numbers.extend(six(&smp[q]));
        }
        assert_eq!(row[force_end..], json_numbers[..], "CSV row and JSON sample differ");
    }
    // Its times are the multiples of the 1 ms period in decimal (`0.009`), the JSON's `t` the
    // double k x period (9 x 0.001 = 0.009000000000000001).
    for (k, line) in csv.lines().skip(1).enumerate().take(samples.len() - 1) {
        let t = line.split(',').next().unwrap();
        assert_eq!(t, format!("{}.{:03}", k / 1000, k % 1000), "row {k}");
        assert_eq!(samples[k]["t"].as_f64().unwrap(), k as f64 * 0.001, "sample {k}");
        assert!((t.parse::<f64>().unwrap() - k as f64 * 0.001).abs() < 1e-15, "row {k}");
    }

    // NDJSON: the header line, then samples with the same motor numbers.
    let (status, nd) = post_accept(&url, "application/x-ndjson", &body).await;
    assert_eq!(status, 200, "{nd}");
    let lines: Vec<Value> = nd.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), samples.len() + 1);
    assert_eq!(lines[5]["motor_torque"], samples[4]["motor_torque"]);

    // gRPC Plan and PlanStream columns.
    let client = s.client().await;
    let req: hexaslide::api::plan::PlanRequest = serde_json::from_str(&body).unwrap();
    let mut preq = pb::PlanRequest {
        robot: inline(&robot),
        waypoints: req
            .waypoints
            .as_deref()
            .unwrap_or_default()
            .iter()
            .map(|w| pb::Waypoint { pose: w.pose.to_vec(), ..Default::default() })
            .collect(),
        sample_period: Some(0.001),
        ..Default::default()
    };
    let whole = client.plan(preq.clone()).await.expect("gRPC plan");
    let c = whole.samples.expect("samples");
    let flat = |q: &str| -> Vec<f64> { samples.iter().flat_map(|s| six(&s[q])).collect() };
    assert_eq!(c.motor_torque, flat("motor_torque"));
    assert_eq!(c.motor_speed, flat("motor_speed"));
    assert_eq!(c.motor_position, flat("motor_position"));
    preq.chunk_samples = Some(7);
    let stream = client.plan_stream(preq).await.expect("gRPC plan stream");
    let (_, streamed) = hexaslide_client::collect_plan(stream).await.expect("the whole stream");
    assert_eq!(streamed.motor_torque, flat("motor_torque"));
    assert_eq!(streamed.motor_position, flat("motor_position"));
    s.stop().await;
}

#[test]
fn the_cli_csv_and_robot_print_carry_the_drives() {
    let dir = std::env::temp_dir().join(format!("hexaslide-drive-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let robot = dir.join("driven.toml");
    std::fs::write(&robot, driven().to_toml_with_units().unwrap()).unwrap();
    let input = dir.join("plan.json");
    let v: Value = serde_json::from_str(&plan_body(&driven())).unwrap();
    std::fs::write(
        &input,
        json!({ "robot": "driven", "waypoints": v["waypoints"], "sample_period": 0.001 }).to_string(),
    )
    .unwrap();
    let o = super::cli::run(
        &["plan", "--input", input.to_str().unwrap(), "--robot-file", robot.to_str().unwrap(), "--csv"],
        "",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let (header, rows) = csv_columns(&text);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no {name}"));
    for k in [0, rows.len() / 2, rows.len() - 1] {
        let r = &rows[k];
        let get = |q: &str, unit: &str| -> [f64; 6] {
            std::array::from_fn(|i| r[col(&format!("{q}_{}_{unit}", i + 1))])
        };
        check_motor(
            &format!("CLI row {k}"),
            &get("slider_position", "m"),
            &get("slider_velocity", "m_per_s"),
            &get("slider_acceleration", "m_per_s2"),
            &get("force", "N"),
            &get("motor_torque", "Nm"),
            &get("motor_speed", "rpm"),
            &get("motor_position", "counts"),
        );
    }
    // The times: the exact multiple of the 1 ms period each is (`0.009`, never
    // `0.009000000000000001`), the last the trajectory's end.
    let times: Vec<&str> = text.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    for (k, t) in times.iter().enumerate().take(times.len() - 1) {
        assert_eq!(*t, format!("{}.{:03}", k / 1000, k % 1000), "row {k}");
    }
    assert_eq!(times.last().unwrap().parse::<f64>().unwrap(), rows.last().unwrap()[0]);

    // `hexaslide evaluate --csv`: the motor columns after the force, the equations' numbers.
    let ev = dir.join("evaluate.json");
    std::fs::write(&ev, format!(r#"{{"robot":"driven","samples":[{MOVING}]}}"#)).unwrap();
    let o = super::cli::run(
        &["evaluate", "--input", ev.to_str().unwrap(), "--robot-file", robot.to_str().unwrap(), "--csv"],
        "",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let row: Vec<f64> =
        text.lines().nth(1).unwrap().split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"));
    assert_eq!(col("motor_torque_1_Nm"), col("force_6_N") + 1);
    let get = |q: &str, unit: &str| -> [f64; 6] {
        std::array::from_fn(|i| row[col(&format!("{q}_{}_{unit}", i + 1))])
    };
    check_motor(
        "CLI evaluate",
        &get("slider_position", "m"),
        &get("slider_velocity", "m_per_s"),
        &get("slider_acceleration", "m_per_s2"),
        &get("force", "N"),
        &get("motor_torque", "Nm"),
        &get("motor_speed", "rpm"),
        &get("motor_position", "counts"),
    );

    // `hexaslide robot` prints the drives with their units, and the print reads back as the file.
    let o = super::cli::run(&["robot", "driven", "--robot-file", robot.to_str().unwrap()], "");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8(o.stdout).unwrap();
    for line in [
        "[drive]",
        "efficiency = 0.9  # 1, 0.01 <= efficiency <= 1 (1/eta driving, eta back-driven)",
        "motor_inertia = 0.00005  # kg·m², rotor, on the motor shaft",
        "encoder_counts = 131072.0  # counts per motor revolution",
        "[legs.drive]",
        "gear_ratio = 3.0  # motor revolutions per screw revolution (default 1)",
    ] {
        assert!(printed.lines().any(|l| l == line), "{line:?} not in\n{printed}");
    }
    assert_eq!(RobotFile::from_toml_str(&printed).unwrap(), driven());
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// Bad fields
// ---------------------------------------------------------------------------------------------

fn with(edit: impl FnOnce(&mut RobotFile)) -> RobotFile {
    let mut f = driven();
    edit(&mut f);
    f
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_drive_fields_are_refused_naming_the_field() {
    let cases: Vec<(RobotFile, u16, &str, &str)> = vec![
        (with(|f| f.drive.as_mut().unwrap().efficiency = Some(0.0)), 400, "drive.efficiency", ">= 0.01"),
        // The ranges that keep every motor number finite.
        (with(|f| f.drive.as_mut().unwrap().gear_ratio = Some(1e-4)), 400, "drive.gear_ratio", ">= 0.001"),
        (with(|f| f.drive.as_mut().unwrap().gear_ratio = Some(1e7)), 400, "drive.gear_ratio", "<= 1000000"),
        (
            with(|f| f.drive.as_mut().unwrap().encoder_counts = Some(1e13)),
            400,
            "drive.encoder_counts",
            "<= 1000000000000",
        ),
        (
            with(|f| f.drive.as_mut().unwrap().motor_inertia = Some(1e4)),
            400,
            "drive.motor_inertia",
            "<= 1000",
        ),
        (
            with(|f| {
                f.drive.as_mut().unwrap().screw_lead = Some(1e-7);
                f.friction.screw_lead = None;
            }),
            400,
            "drive.screw_lead",
            ">= 0.000001",
        ),
        (
            with(|f| {
                f.drive.as_mut().unwrap().screw_lead = None;
                f.friction.screw_lead = Some(20.0);
            }),
            400,
            "friction.screw_lead",
            "<= 10",
        ),
        (with(|f| f.drive.as_mut().unwrap().efficiency = Some(1.5)), 400, "drive.efficiency", "<= 1"),
        (
            with(|f| f.legs[2].drive.as_mut().unwrap().efficiency = Some(1.5)),
            400,
            "legs[2].drive.efficiency",
            "<= 1",
        ),
        (with(|f| f.drive.as_mut().unwrap().motor_inertia = Some(-1e-5)), 400, "drive.motor_inertia", ">= 0"),
        (
            with(|f| f.legs[4].drive = Some(DriveFile { screw_inertia: Some(-1.0), ..DriveFile::default() })),
            400,
            "legs[4].drive.screw_inertia",
            ">= 0",
        ),
        (with(|f| f.drive.as_mut().unwrap().gear_ratio = Some(0.0)), 400, "drive.gear_ratio", "> 0"),
        (with(|f| f.drive.as_mut().unwrap().encoder_counts = Some(-4.0)), 400, "drive.encoder_counts", "> 0"),
        (with(|f| f.drive.as_mut().unwrap().screw_lead = Some(f64::NAN)), 400, "drive.screw_lead", "finite"),
        // Missing after the merge.
        (with(|f| f.drive.as_mut().unwrap().encoder_counts = None), 400, "drive.encoder_counts", "missing"),
        // The lead: one for the machine.
        (
            with(|f| f.drive.as_mut().unwrap().screw_lead = Some(0.005)),
            422,
            "drive.screw_lead",
            "friction.screw_lead",
        ),
        (
            with(|f| f.legs[2].drive.as_mut().unwrap().screw_lead = Some(0.02)),
            422,
            "legs[2].drive.screw_lead",
            "friction.screw_lead",
        ),
        // Drives on some legs only.
        (
            with(|f| {
                f.drive = None;
                f.legs[0].drive = Some(common());
            }),
            422,
            "legs[1].drive",
            "every leg",
        ),
    ];
    let s = start(Config::default()).await;
    let client = s.client().await;
    for (file, status, field, words) in &cases {
        // The library (a robot file as loaded by the CLI and the service).
        let e = file.to_robot().expect_err(field);
        assert_eq!(e.field, *field, "{e}");
        assert!(e.message.contains(words), "{field}: {words:?} not in {:?}", e.message);
        if file.drive.as_ref().and_then(|d| d.screw_lead).is_some_and(f64::is_nan) {
            // Not a number JSON can carry (it writes null: absent); gRPC can.
            let st = client
                .evaluate(pb::EvaluateRequest {
                    robot: inline(file),
                    samples: vec![moving_pb()],
                    ..Default::default()
                })
                .await
                .expect_err(field);
            assert_eq!(st.code(), tonic::Code::InvalidArgument, "{st:?}");
            assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("robot.drive.screw_lead"));
            continue;
        }
        // HTTP: the status and the field.
        let reply = post(&s.url("/v1/evaluate"), &evaluate_body(file)).await;
        assert_eq!(reply.status, *status, "{field}: {}", String::from_utf8_lossy(&reply.body));
        let p = reply.json();
        assert_eq!(p["field"], format!("robot.{field}"), "{p}");
        // gRPC: INVALID_ARGUMENT or FAILED_PRECONDITION, naming the field.
        let st = client
            .evaluate(pb::EvaluateRequest {
                robot: inline(file),
                samples: vec![moving_pb()],
                ..Default::default()
            })
            .await
            .expect_err(field);
        let code =
            if *status == 400 { tonic::Code::InvalidArgument } else { tonic::Code::FailedPrecondition };
        assert_eq!(st.code(), code, "{field}: {st:?}");
        assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some(format!("robot.{field}").as_str()));
    }
    s.stop().await;
}

#[test]
fn the_lead_given_once_is_the_lead_of_the_screw_friction_and_the_drives() {
    // Only the drive gives it: friction.screw_lead follows (the screw friction uses it).
    let f = with(|f| {
        f.friction.screw_lead = None;
        f.drive.as_mut().unwrap().screw_lead = Some(0.005);
    });
    let r = f.to_robot().expect("valid");
    assert_eq!(r.friction().screw_lead, 0.005);
    assert!(r.drives().unwrap().iter().all(|d| d.screw_lead == 0.005));
    // Only friction gives it: the drives take it.
    let f = with(|f| {
        f.friction.screw_lead = Some(0.02);
        f.drive.as_mut().unwrap().screw_lead = None;
    });
    let r = f.to_robot().expect("valid");
    assert!(r.drives().unwrap().iter().all(|d| d.screw_lead == 0.02));
    // Neither: 0.01 for both. Both equal: fine.
    let f = with(|f| {
        f.friction.screw_lead = None;
        f.drive.as_mut().unwrap().screw_lead = None;
    });
    let r = f.to_robot().expect("valid");
    assert_eq!(r.friction().screw_lead, 0.01);
    assert!(r.drives().unwrap().iter().all(|d| d.screw_lead == 0.01));
    // A leg's own fields replace the common ones; the gear ratio defaults to 1.
    let r = with(|f| f.drive.as_mut().unwrap().gear_ratio = None).to_robot().unwrap();
    let d = r.drives().unwrap();
    assert_eq!(
        (d[0].gear_ratio, d[2].gear_ratio, d[2].efficiency, d[2].motor_inertia),
        (1.0, 3.0, 0.8, 5e-5)
    );
    // No drive anywhere: none.
    assert!(RobotFile::from_spec(Robot::paper().spec()).to_robot().unwrap().drives().is_none());
}

// ---------------------------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------------------------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_drive_section_round_trips_through_toml_json_the_robot_and_the_service() {
    let file = driven();
    // TOML (plain and with units as comments) and JSON give the same file back.
    let toml_text = toml::to_string(&file).unwrap();
    assert!(toml_text.contains("[drive]"), "{toml_text}");
    assert_eq!(RobotFile::from_toml_str(&toml_text).unwrap(), file);
    let with_units = file.to_toml_with_units().unwrap();
    for (key, unit) in [
        ("efficiency = 0.9", "# 1, 0.01 <= efficiency <= 1 (1/eta driving, eta back-driven)"),
        ("motor_inertia = ", "# kg·m², rotor, on the motor shaft"),
        ("screw_inertia = ", "# kg·m², screw side of the gear"),
        ("gear_ratio = 3.0", "# motor revolutions per screw revolution (default 1)"),
        ("encoder_counts = 131072.0", "# counts per motor revolution"),
    ] {
        assert!(
            with_units.lines().any(|l| l.starts_with(key) && l.ends_with(unit)),
            "{key:?} with {unit:?} not in\n{with_units}"
        );
    }
    assert_eq!(RobotFile::from_toml_str(&with_units).unwrap(), file);
    let json_text = serde_json::to_string(&file).unwrap();
    assert_eq!(RobotFile::from_json_str(&json_text).unwrap(), file);
    // Through the model and back: the file as written.
    let robot = file.to_robot().unwrap();
    assert_eq!(RobotFile::from_spec(robot.spec()), file);
    // A hand-written TOML with an inline per-leg drive reads the same.
    let hand = toml_text.replacen("[legs.drive]\nefficiency = 0.8\ngear_ratio = 3.0\n", "", 1);
    assert_ne!(hand, toml_text, "the per-leg table was found:\n{toml_text}");
    let hand = hand.replacen("[[legs]]", "[[legs]]\ndrive = { gear_ratio = 3.0, efficiency = 0.8 }", 3);
    let hand = hand.replacen("[[legs]]\ndrive = { gear_ratio = 3.0, efficiency = 0.8 }", "[[legs]]", 2);
    assert_eq!(RobotFile::from_toml_str(&hand).unwrap(), file, "{hand}");
    // An unknown drive field is refused, naming it.
    let typo = toml_text.replacen("encoder_counts", "encoder_count", 1);
    let e = RobotFile::from_toml_str(&typo).expect_err("a typo");
    assert!(e.field.starts_with("drive") && e.message.contains("encoder_count"), "{e}");

    // The service: GET /v1/robots/NAME shows the drive as written, GetRobot carries it.
    let dir = std::env::temp_dir().join(format!("hexaslide-drive-dir-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("driven.toml"), &with_units).unwrap();
    let s = start(Config { robot_dir: Some(dir.clone()), ..Config::default() }).await;
    let got = super::service::get(&s.url("/v1/robots/driven")).await.json();
    // The OpenAPI's Drive has exactly the fields of the file's drive, with their ranges.
    let doc = super::service::get(&s.url("/openapi.json")).await.json();
    let schema = &doc["components"]["schemas"]["Drive"]["properties"];
    let documented: Vec<&String> = schema.as_object().unwrap().keys().collect();
    let given = serde_json::to_value(common()).unwrap();
    assert_eq!(documented, given.as_object().unwrap().keys().collect::<Vec<_>>());
    assert_eq!(
        (schema["efficiency"]["minimum"].as_f64(), schema["efficiency"]["maximum"].as_f64()),
        (Some(0.01), Some(1.0))
    );
    assert_eq!(got["drive"], serde_json::to_value(common()).unwrap(), "{got}");
    assert_eq!(got["legs"][2]["drive"], json!({ "gear_ratio": 3.0, "efficiency": 0.8 }));
    assert!(got["legs"][0].get("drive").is_none());
    assert_eq!(RobotFile::from_json_str(&got.to_string()).unwrap(), file);
    let client = s.client().await;
    let pr = client.get_robot("driven").await.expect("GetRobot");
    let d = pr.drive.as_ref().expect("Robot.drive");
    assert_eq!((d.efficiency, d.encoder_counts, d.gear_ratio), (Some(0.9), Some(131_072.0), Some(2.0)));
    assert_eq!(pr.legs[2].drive.as_ref().and_then(|d| d.gear_ratio), Some(3.0));
    assert_eq!(hexaslide::service::convert::robot_file(&pr, "robot").unwrap(), file);
    // The named robot evaluates with its drives.
    let reply = post(&s.url("/v1/evaluate"), &format!(r#"{{"robot":"driven","samples":[{MOVING}]}}"#)).await;
    assert_eq!(reply.status, 200);
    check_sample("named robot", &reply.json()["samples"][0]);
    s.stop().await;
    let _ = std::fs::remove_dir_all(&dir);
}

/// The README's drive example: its `[drive]` is this test's common drive, its per-leg line
/// this test's leg 3, and a robot with both has the motor numbers the README's worked example
/// gives.
#[test]
fn the_readme_drive_example_is_this_tests_robot() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let marker = "A drive on every leg, leg 3 with its own gear:";
    let rest = &readme[readme.find(marker).expect("the README's drive example") + marker.len()..];
    let body = &rest[rest.find("```toml\n").unwrap() + 8..];
    let block = &body[..body.find("\n```").unwrap()];
    #[derive(serde::Deserialize)]
    struct Section {
        drive: DriveFile,
    }
    let section: Section = toml::from_str(block).unwrap_or_else(|e| panic!("{e}\n{block}"));
    assert_eq!(section.drive, common());
    let leg_line = block
        .lines()
        .find_map(|l| l.trim().strip_prefix("# drive = "))
        .expect("a commented per-leg drive line");
    let leg: Section = toml::from_str(&format!("drive = {leg_line}")).unwrap();
    assert_eq!(leg.drive, leg2());
    // The worked example's numbers (leg 1, F = 200 N, lambdaddot = 10 m/s², driving and
    // back-driven) are the library's, printed to 4 decimals.
    let robot = driven().to_robot().unwrap();
    let d = &robot.drives().unwrap()[0];
    let flat: String = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    for (v, words) in [(0.5, "N·m in all; with lambdadot < 0"), (-0.5, "N·m in all: at such")] {
        let text = format!("{:.4} {words}", d.motor_torque(200.0, v, 10.0));
        assert!(flat.contains(&text), "{text:?} not in the README's example");
    }
}
