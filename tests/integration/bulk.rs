//! Lean bulk answers (issue 13): `include` gives exactly the groups asked for, with the numbers
//! of the full answer; `evaluate --csv` carries the JSON's numbers; gRPC carries the same.

use std::collections::BTreeSet;

use hexaslide::api::{self, Robots};
use hexaslide::model::Robot;
use hexaslide_client::pb;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};

/// Random moving samples near home, some of them over the force limit.
fn samples(n: usize, seed: u64) -> Vec<Value> {
    let home = Robot::paper().home();
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let mut u = |s: f64| rng.random_range(-s..s);
            let pose: Vec<f64> = (0..6).map(|j| home[j] + u(if j < 3 { 0.03 } else { 0.1 })).collect();
            let velocity: Vec<f64> = (0..6).map(|j| u(if j < 3 { 0.5 } else { 2.0 })).collect();
            let acceleration: Vec<f64> = (0..6).map(|j| u(if j < 3 { 30.0 } else { 100.0 })).collect();
            json!({ "t": 0.001 * k as f64, "pose": pose, "velocity": velocity, "acceleration": acceleration })
        })
        .collect()
}

fn evaluate(body: &Value) -> Result<Value, api::ApiError> {
    let req = api::from_json(&body.to_string())?;
    Ok(serde_json::to_value(api::evaluate(&Robots::builtin(), &req, 1_000_000)?).unwrap())
}

/// The keys each group adds to a sample.
fn group_keys(group: &str) -> &'static [&'static str] {
    match group {
        "reactions" => &["reactions"],
        "friction" => &["friction"],
        "contributions" => &["contributions"],
        "links" => &["links"],
        "angles" => &["u_angle", "s_angle"],
        "stroke_margin" => &["stroke_margin"],
        "singularity" => &["singularity"],
        "violations" => &["violations"],
        other => panic!("no group {other}"),
    }
}

const GROUPS: [&str; 8] = [
    "reactions",
    "friction",
    "contributions",
    "links",
    "angles",
    "stroke_margin",
    "singularity",
    "violations",
];
const BASE: [&str; 5] = ["t", "slider_position", "slider_velocity", "slider_acceleration", "force"];

#[test]
fn include_gives_exactly_the_listed_groups_with_the_full_answers_numbers() {
    let body = json!({ "samples": samples(40, 1) });
    let full = evaluate(&body).unwrap();
    assert!(full["violation_count"].as_u64().unwrap() > 0, "no violation: the test cannot see the group");
    let mut rng = StdRng::seed_from_u64(2);
    let mut selections: Vec<Vec<&str>> = vec![vec![], GROUPS.to_vec()];
    for _ in 0..10 {
        selections.push(GROUPS.iter().copied().filter(|_| rng.random_bool(0.5)).collect());
    }
    for include in selections {
        let mut req = body.clone();
        req["include"] = json!(include);
        let lean = evaluate(&req).unwrap();
        let want: BTreeSet<&str> =
            BASE.iter().copied().chain(include.iter().flat_map(|g| group_keys(g).iter().copied())).collect();
        let has_violations = include.contains(&"violations");
        for key in ["ok", "violation_count"] {
            assert_eq!(lean.get(key).is_some(), has_violations, "{include:?}: top-level {key}");
            if has_violations {
                assert_eq!(lean[key], full[key], "{include:?}: {key}");
            }
        }
        for (l, f) in lean["samples"].as_array().unwrap().iter().zip(full["samples"].as_array().unwrap()) {
            let got: BTreeSet<&str> = l.as_object().unwrap().keys().map(String::as_str).collect();
            assert_eq!(got, want, "{include:?}: the sample's keys");
            for key in got {
                // Equal JSON values: the same doubles, printed the same.
                assert_eq!(l[key], f[key], "{include:?}: {key} differs from the full answer");
            }
        }
    }
}

#[test]
fn include_errors_name_the_entry() {
    let base = json!({ "samples": samples(2, 3) });
    let cases = [
        (json!({ "include": ["reactions", "forces"] }), "include[1]", api::ErrorKind::InvalidInput),
        (json!({ "include": ["pose_state"] }), "include[0]", api::ErrorKind::InvalidInput),
        (json!({ "include": [], "contributions": true }), "contributions", api::ErrorKind::InvalidInput),
        (
            json!({ "include": ["links", "friction"], "friction": false }),
            "include[1]",
            api::ErrorKind::Infeasible,
        ),
    ];
    for (extra, field, kind) in cases {
        let mut req = base.clone();
        for (k, v) in extra.as_object().unwrap() {
            req[k] = v.clone();
        }
        let e = evaluate(&req).expect_err(&extra.to_string());
        assert_eq!((e.field.as_str(), e.kind), (field, kind), "{extra}: {}", e.message);
    }
    // Friction off without include: no friction group, and no error.
    let mut req = base.clone();
    req["friction"] = json!(false);
    assert!(evaluate(&req).unwrap()["samples"][0].get("friction").is_none());
}

/// Parses the CSV of `evaluate --csv` into (header, rows).
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(str::to_string).collect()).collect())
}

fn legs(name: &str, unit: &str) -> Vec<String> {
    (1..=6).map(|i| format!("{name}_{i}_{unit}")).collect()
}

#[test]
fn evaluate_csv_carries_the_json_numbers() {
    for include in [Some(json!([])), None] {
        let mut body = json!({ "samples": samples(25, 4) });
        if let Some(i) = &include {
            body["include"] = i.clone();
        }
        let text = body.to_string();
        let json_out = crate::cli::run(&["evaluate", "--input", "-"], &text);
        assert!(json_out.status.success(), "{}", String::from_utf8_lossy(&json_out.stderr));
        let answer: Value = serde_json::from_slice(&json_out.stdout).unwrap();
        let csv_out = crate::cli::run(&["evaluate", "--input", "-", "--csv"], &text);
        assert!(csv_out.status.success(), "{}", String::from_utf8_lossy(&csv_out.stderr));
        let (header, rows) = parse_csv(std::str::from_utf8(&csv_out.stdout).unwrap());
        let mut want = vec!["t_s".to_string()];
        for (q, unit) in [
            ("slider_position", "m"),
            ("slider_velocity", "m_per_s"),
            ("slider_acceleration", "m_per_s2"),
            ("force", "N"),
        ] {
            want.extend(legs(q, unit));
        }
        if include.is_none() {
            want.extend(legs("stroke_margin", "m"));
            want.extend(legs("u_angle", "rad"));
            want.extend(legs("s_angle", "rad"));
            want.extend(
                ["t1_condition", "min_transmission", "min_transmission_leg", "violations"].map(String::from),
            );
            for q in [
                "slider_inertia",
                "link_inertia",
                "platform",
                "gravity",
                "wrench",
                "slider_friction",
                "u_friction",
                "s_friction",
            ] {
                want.extend(legs(q, "N"));
            }
        }
        assert_eq!(header, want, "CSV columns ({include:?})");
        let samples = answer["samples"].as_array().unwrap();
        assert_eq!(rows.len(), samples.len());
        for (row, s) in rows.iter().zip(samples) {
            assert_eq!(row.len(), header.len());
            for (name, cell) in header.iter().zip(row) {
                // QUANTITY_LEG_UNIT: the unit off, then the leg.
                let unit_off = ["_m_per_s2", "_m_per_s", "_m", "_rad", "_N"]
                    .iter()
                    .find_map(|u| name.strip_suffix(u))
                    .unwrap_or(name);
                let expected = match unit_off.rsplit_once('_') {
                    _ if name == "t_s" => s["t"].clone(),
                    _ if name == "violations" => json!(s["violations"].as_array().unwrap().len()),
                    _ if ["t1_condition", "min_transmission", "min_transmission_leg"]
                        .contains(&name.as_str()) =>
                    {
                        s["singularity"][name].clone()
                    }
                    Some((q, leg)) => {
                        let leg: usize = leg.parse::<usize>().unwrap() - 1;
                        let v = if s.get(q).is_some() { &s[q] } else { &s["contributions"][q] };
                        v[leg].clone()
                    }
                    None => panic!("column {name}"),
                };
                let got: f64 = cell.parse().unwrap_or_else(|e| panic!("{name}: {cell:?}: {e}"));
                assert_eq!(
                    got.to_bits(),
                    expected.as_f64().unwrap().to_bits(),
                    "column {name}: {cell} vs {expected}"
                );
            }
        }
    }
}

/// gRPC with `include`: the same groups and numbers as the JSON answer.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_include_matches_json() {
    let s = crate::service::start_default().await;
    let client = s.client().await;
    let body = json!({ "samples": samples(5, 5), "include": ["stroke_margin", "violations"] });
    let http = crate::service::post(&s.url("/v1/evaluate"), &body.to_string()).await.json();
    let req = pb::EvaluateRequest {
        samples: body["samples"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| {
                let f = |k: &str| v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                pb::SampleIn {
                    t: v["t"].as_f64().unwrap(),
                    pose: f("pose"),
                    velocity: f("velocity"),
                    acceleration: f("acceleration"),
                    wrench: None,
                }
            })
            .collect(),
        include: Some(pb::Groups { groups: vec!["stroke_margin".into(), "violations".into()] }),
        ..Default::default()
    };
    let got = client.evaluate(req.clone()).await.unwrap();
    assert_eq!(got.ok, http["ok"].as_bool());
    assert_eq!(got.violation_count, http["violation_count"].as_u64());
    for (g, h) in got.samples.iter().zip(http["samples"].as_array().unwrap()) {
        assert!(
            g.reactions.is_none() && g.links.is_none() && g.singularity.is_none() && g.friction.is_none()
        );
        assert!(g.u_angle.is_empty() && g.contributions.is_none());
        let margin: Vec<f64> =
            h["stroke_margin"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(g.stroke_margin, margin);
        let force: Vec<f64> = h["force"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(
            g.force.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            force.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(g.violations.len(), h["violations"].as_array().unwrap().len());
    }
    // An unknown group names its entry.
    let mut bad = req;
    bad.include = Some(pb::Groups { groups: vec!["links".into(), "everything".into()] });
    let st = client.evaluate(bad).await.expect_err("unknown group");
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("include[1]"));
    s.stop().await;
}

#[test]
fn plan_include_leaves_out_the_pose_state_and_nothing_else() {
    let plan = json!({
        "waypoints": [{"pose": [0, 0, 0.93, 0, 0, 0]}, {"pose": [0.05, 0.02, 0.93, 0, 0, 0.1]}],
        "sample_period": 0.01,
    });
    let run = |body: &Value| {
        let req: api::plan::PlanRequest = api::from_json(&body.to_string()).unwrap();
        api::plan::run_plan(&Robots::builtin(), &req, 1_000_000).map(|r| serde_json::to_value(r).unwrap())
    };
    let full = run(&plan).unwrap();
    for include in [json!(["pose_state"]), json!([])] {
        let mut req = plan.clone();
        req["include"] = include.clone();
        let lean = run(&req).unwrap();
        let with_pose = !include.as_array().unwrap().is_empty();
        for (l, f) in lean["samples"].as_array().unwrap().iter().zip(full["samples"].as_array().unwrap()) {
            for key in ["pose", "velocity", "acceleration"] {
                assert_eq!(l.get(key).is_some(), with_pose, "{include}: {key}");
            }
            for (key, value) in l.as_object().unwrap() {
                assert_eq!(value, &f[key], "{include}: {key}");
            }
        }
        assert_eq!(lean["checks"], full["checks"]);
        // The CSV drops the pose columns with the group.
        let out = crate::cli::run(&["plan", "--input", "-", "--csv"], &req.to_string());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let header = String::from_utf8_lossy(&out.stdout).lines().next().unwrap().to_string();
        assert_eq!(header.starts_with("t_s,x_m,y_m,z_m,"), with_pose, "{header}");
        assert!(header.ends_with(",force_6_N"));
    }
    let mut req = plan.clone();
    req["include"] = json!(["pose_state", "reactions"]);
    let e = run(&req).expect_err("reactions in a plan");
    assert_eq!((e.field.as_str(), e.kind), ("include[1]", api::ErrorKind::InvalidInput), "{}", e.message);
}

/// The column form (`sample_columns` in, `columns` out) carries the row form's numbers, every
/// group included, and refuses a column of the wrong length by name.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_columns_carry_the_rows_numbers() {
    let s = crate::service::start_default().await;
    let client = s.client().await;
    let json = samples(30, 6);
    let get = |v: &Value, k: &str| -> Vec<f64> {
        v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let rows: Vec<pb::SampleIn> = json
        .iter()
        .map(|v| pb::SampleIn {
            t: v["t"].as_f64().unwrap(),
            pose: get(v, "pose"),
            velocity: get(v, "velocity"),
            acceleration: get(v, "acceleration"),
            wrench: None,
        })
        .collect();
    let columns = pb::SampleInColumns {
        t: rows.iter().map(|r| r.t).collect(),
        pose: rows.iter().flat_map(|r| r.pose.clone()).collect(),
        velocity: rows.iter().flat_map(|r| r.velocity.clone()).collect(),
        acceleration: rows.iter().flat_map(|r| r.acceleration.clone()).collect(),
    };
    let exact = pb::LinkModel::Exact as i32;
    let by_rows = client
        .evaluate(pb::EvaluateRequest { samples: rows, link_model: exact, ..Default::default() })
        .await
        .unwrap();
    let by_cols = client
        .evaluate(pb::EvaluateRequest {
            sample_columns: Some(columns.clone()),
            link_model: exact,
            ..Default::default()
        })
        .await
        .unwrap();
    assert!(by_cols.samples.is_empty());
    let c = by_cols.columns.as_ref().expect("columns");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let rows = &by_rows.samples;
    let cat = |f: &dyn Fn(&pb::SampleOut) -> Vec<f64>| rows.iter().flat_map(f).collect::<Vec<f64>>();
    let checks: [(&str, &[f64], Vec<f64>); 12] = [
        ("t", &c.t, cat(&|r| vec![r.t])),
        ("force", &c.force, cat(&|r| r.force.clone())),
        ("slider_position", &c.slider_position, cat(&|r| r.slider_position.clone())),
        ("slider_acceleration", &c.slider_acceleration, cat(&|r| r.slider_acceleration.clone())),
        ("f_b", &c.f_b, cat(&|r| r.reactions.as_ref().unwrap().f_b.clone())),
        ("u_moment", &c.u_moment, cat(&|r| r.reactions.as_ref().unwrap().u_moment.clone())),
        ("friction_s_joint", &c.friction_s_joint, cat(&|r| r.friction.as_ref().unwrap().s_joint.clone())),
        ("s_friction", &c.s_friction, cat(&|r| r.contributions.as_ref().unwrap().s_friction.clone())),
        (
            "link_angular_velocity",
            &c.link_angular_velocity,
            cat(&|r| r.links.as_ref().unwrap().angular_velocity.clone()),
        ),
        ("s_angle", &c.s_angle, cat(&|r| r.s_angle.clone())),
        ("stroke_margin", &c.stroke_margin, cat(&|r| r.stroke_margin.clone())),
        (
            "t1_condition",
            &c.t1_condition,
            cat(&|r| vec![r.singularity.as_ref().unwrap().t1_condition.unwrap()]),
        ),
    ];
    for (name, got, want) in checks {
        assert_eq!(bits(got), bits(&want), "column {name}");
    }
    let want_sample: Vec<u64> = rows
        .iter()
        .enumerate()
        .flat_map(|(k, r)| std::iter::repeat_n(k as u64, r.violations.len()))
        .collect();
    assert!(!want_sample.is_empty(), "no violation: the test cannot see the column");
    assert_eq!(c.violation_sample, want_sample);
    assert_eq!((by_cols.ok, by_cols.violation_count), (by_rows.ok, by_rows.violation_count));
    // A short column is named; rows and columns together are refused.
    let mut bad = columns.clone();
    bad.velocity.pop();
    let st = client
        .evaluate(pb::EvaluateRequest { sample_columns: Some(bad), ..Default::default() })
        .await
        .expect_err("short column");
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("sample_columns.velocity"));
    let st = client
        .evaluate(pb::EvaluateRequest {
            sample_columns: Some(columns),
            samples: vec![hexaslide_client::sample(0.0, Robot::paper().home())],
            ..Default::default()
        })
        .await
        .expect_err("both");
    assert_eq!(hexaslide_client::bad_field(&st).as_deref(), Some("sample_columns"));
    s.stop().await;
}

/// The fast parse (no path tracking) refuses what the tracked one does, trailing characters
/// included, and the error still names the field.
#[test]
fn the_fast_parse_refuses_what_the_tracked_one_does() {
    let ok = json!({ "samples": samples(1, 7) }).to_string();
    assert!(api::from_json::<api::EvaluateRequest>(&ok).is_ok());
    let trailing = format!("{ok} x");
    let e = api::from_json::<api::EvaluateRequest>(&trailing).expect_err("trailing characters");
    assert!(e.message.contains("trailing"), "{}", e.message);
    let bad = ok.replacen("\"pose\":[", "\"pose\":[1,", 1);
    let e = api::from_json::<api::EvaluateRequest>(&bad).expect_err("seven numbers");
    assert_eq!(e.field, "samples[0].pose");
}

/// One f64 written as JSON in a random one of the forms a client may send: shortest round
/// trip, seventeen significant digits, an exponent form, an integer when whole, and the
/// negative zeros (which the fast parser misreads and `from_json` must route around).
fn number_text(rng: &mut StdRng, negative_zero: bool) -> String {
    loop {
        let text = any_number_text(rng);
        if negative_zero || !api::has_negative_zero(text.as_bytes()) {
            return text;
        }
    }
}

fn any_number_text(rng: &mut StdRng) -> String {
    let x: f64 = match rng.random_range(0..8) {
        0 => rng.random_range(-1.0..1.0),
        1 => rng.random_range(-1e3..1e3),
        2 => f64::from_bits(rng.random::<u64>() & !(0x7ffu64 << 52) | (rng.random_range(0..0x7ffu64) << 52)),
        3 => f64::from_bits(rng.random_range(0..(1u64 << 52))) * if rng.random() { 1.0 } else { -1.0 },
        4 => -0.0,
        5 => (rng.random_range(-1e6..1e6) as i64) as f64,
        6 => rng.random_range(-1e-3..1e-3),
        _ => 0.0,
    };
    match rng.random_range(0..6) {
        0 => format!("{x:e}"),
        1 => format!("{x:.16e}"),
        2 if x == x.trunc() && x.abs() < 1e15 => {
            if x == 0.0 && x.is_sign_negative() {
                ["-0", "-0.0", "-0e3", "-0.000E-2"][rng.random_range(0..4)].to_string()
            } else {
                format!("{}", x as i64)
            }
        }
        3 => format!("{:.20}", x).trim_end_matches('0').trim_end_matches('.').to_string(),
        _ => serde_json::to_string(&x).unwrap(),
    }
}

#[test]
fn requests_parse_to_the_same_bits_as_serde_json() {
    // api::from_json parses with sonic-rs first; serde_json (float_roundtrip: the nearest
    // double) is the reference. The comparison is of the re-encoded requests, whose shortest
    // round-trip numbers (and the sign of a zero) tell every bit.
    let mut rng = StdRng::seed_from_u64(41);
    let mut negative_zeros = 0;
    for case in 0..400 {
        // Half the texts without a negative zero (the fast parser's), half with them allowed.
        let zeros = case % 2 == 1;
        let n = rng.random_range(1..20);
        let samples: Vec<String> = (0..n)
            .map(|_| {
                let mut six = || (0..6).map(|_| number_text(&mut rng, zeros)).collect::<Vec<_>>().join(", ");
                let (p, v, a) = (six(), six(), six());
                let t = number_text(&mut rng, zeros);
                format!(r#"{{"t": {t}, "pose": [{p}], "velocity": [{v}],"acceleration":[{a}]}}"#)
            })
            .collect();
        let text = format!(r#"{{"friction": false, "include": [], "samples": [{}]}}"#, samples.join(",\n"));
        if api::has_negative_zero(text.as_bytes()) {
            negative_zeros += 1;
        }
        let fast: api::EvaluateRequest = api::from_json(&text).unwrap();
        let reference: api::EvaluateRequest = serde_json::from_str(&text).unwrap();
        assert_eq!(
            serde_json::to_string(&fast).unwrap(),
            serde_json::to_string(&reference).unwrap(),
            "case {case}: {text}"
        );
    }
    assert!(
        negative_zeros > 100 && negative_zeros <= 200,
        "{negative_zeros} of 400 texts held a negative zero"
    );
}

#[test]
fn negative_zeros_are_found_and_other_numbers_are_not() {
    for text in ["[-0]", "[-0.0]", "[1,-0e5]", "[-0.000E-3, 2]", "{\"t\":-0}", "[-0.0e0]", "-0"] {
        assert!(api::has_negative_zero(text.as_bytes()), "{text}");
        let v: Value = api::from_json(text).unwrap();
        assert_eq!(v.to_string(), serde_json::from_str::<Value>(text).unwrap().to_string(), "{text}");
    }
    for text in ["[-0.5]", "[-0.001]", "[-0.0001e3]", "[0.0, 10, -10]", "[-1e-3]", "{\"t\":-0.25}", ""] {
        assert!(!api::has_negative_zero(text.as_bytes()), "{text}");
    }
}

#[test]
fn the_command_line_answer_is_the_librarys_byte_for_byte() {
    // `hexaslide evaluate` computes on every core and formats its samples on them block by
    // block (blocks of 4096 samples a thread): 20,000 samples cross several blocks, the last
    // one short. The reference is the library's one-thread answer, serialised whole.
    for include in [json!([]), json!(["angles", "violations"])] {
        let body = json!({ "friction": false, "include": include, "samples": samples(20_000, 9) });
        let text = body.to_string();
        let out = crate::cli::run(&["evaluate", "--input", "-"], &text);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let req: api::EvaluateRequest = serde_json::from_str(&text).unwrap();
        let want = serde_json::to_string(&api::evaluate(&Robots::builtin(), &req, 1_000_000).unwrap())
            .unwrap()
            + "\n";
        assert!(
            out.stdout == want.as_bytes(),
            "include {include}: the command's answer differs from the library's"
        );
    }
}

#[test]
fn the_command_line_names_the_first_bad_sample() {
    // Two unreachable samples, one in each thread's share: the error is the first one's.
    let mut s = samples(12_000, 10);
    for i in [3_000, 11_000] {
        s[i]["pose"][2] = json!(5.0);
    }
    let out = crate::cli::run(&["evaluate", "--input", "-"], &json!({ "samples": s }).to_string());
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("samples[3000].pose") && !err.contains("samples[11000]"), "{err}");
}

/// A request text as a client may lay it out: `samples` first, in the middle or last, compact
/// or pretty, with numbers in any form (negative zeros in some texts).
fn request_text(rng: &mut StdRng, n: usize, zeros: bool) -> String {
    let samples: Vec<String> = (0..n)
        .map(|_| {
            let mut six = || (0..6).map(|_| number_text(rng, zeros)).collect::<Vec<_>>().join(",");
            let (p, v, a) = (six(), six(), six());
            let t = number_text(rng, zeros);
            format!(r#"{{"t":{t},"pose":[{p}],"velocity":[{v}],"acceleration":[{a}]}}"#)
        })
        .collect();
    let samples = samples.join(if rng.random() { "," } else { ",\n  " });
    match rng.random_range(0..3) {
        0 => format!(r#"{{"samples":[{samples}],"friction":false}}"#),
        1 => format!(r#"{{"friction": false, "samples": [ {samples} ], "include": ["angles"]}}"#),
        _ => format!(r#"{{"robot":"paper","wrench":{{"force":[0,0,-5]}},"samples":[{samples}]}}"#),
    }
}

/// The request `from_json` reads, or its error.
fn whole(text: &str) -> Result<String, (String, String)> {
    api::from_json::<api::EvaluateRequest>(text)
        .map(|r| serde_json::to_string(&r).unwrap())
        .map_err(|e| (e.field, e.message))
}

fn in_pieces(text: &str, threads: usize) -> Result<String, (String, String)> {
    api::bulk::parse_evaluate(text, threads)
        .map(|r| serde_json::to_string(&r).unwrap())
        .map_err(|e| (e.field, e.message))
}

#[test]
fn a_request_parsed_in_pieces_is_the_request_parsed_whole() {
    // Long enough to be cut (64 KiB a thread), in every layout; serde_json is the reference
    // of the value (its re-encoded text tells every bit and the sign of every zero).
    let mut rng = StdRng::seed_from_u64(43);
    for case in 0..24 {
        let n = rng.random_range(300..1200);
        let text = request_text(&mut rng, n, case % 3 == 2);
        let reference: api::EvaluateRequest = serde_json::from_str(&text).unwrap();
        let reference = serde_json::to_string(&reference).unwrap();
        for threads in 1..=4 {
            assert_eq!(in_pieces(&text, threads), Ok(reference.clone()), "case {case}, {threads} threads");
            // Cut in pieces indeed (not handed whole to from_json), when long enough.
            let cut = api::bulk::parse_in_pieces(&text, threads).is_some();
            assert_eq!(cut, threads > 1 && text.len() >= 65_536 * threads, "case {case}, {threads} threads");
        }
    }
}

#[test]
fn one_negative_zero_anywhere_in_a_long_request_is_kept() {
    // The parse in pieces scans for negative zeros only the samples that hold a zero, each in
    // its own text (told apart by their `{`, a wrench's `{` after a `:`): one -0 in a random
    // sample and field, among samples with wrenches, spaces around their braces and colons,
    // and +0 elsewhere or not; the sign of every zero is serde_json's.
    let mut rng = StdRng::seed_from_u64(46);
    let nonzero = |rng: &mut StdRng| {
        format!("{:?}", rng.random_range(0.001..1.0) * if rng.random() { 1.0 } else { -1.0 })
    };
    for case in 0..40 {
        let n = 1500;
        // Any number that is written in the text (v[19] is not).
        let at = rng.random_range(0..n);
        let field = match rng.random_range(0..25) {
            f if f >= 19 => f + 1,
            f => f,
        };
        let plus_zeros = case % 2 == 1;
        let samples: Vec<String> = (0..n)
            .map(|i| {
                let mut v: Vec<String> = (0..26).map(|_| nonzero(&mut rng)).collect();
                if plus_zeros {
                    v[rng.random_range(0..26)] = "0".into();
                }
                if i == at {
                    v[field] = ["-0", "-0.0", "-0e3", "-0.000E-2"][rng.random_range(0..4)].into();
                }
                let (sp, colon) = if rng.random() { ("", ":") } else { (" ", " : ") };
                let wrench = if i == at || rng.random() {
                    format!(
                        r#",{sp}"wrench"{colon}{sp}{{{sp}"force"{colon}[{}],"moment"{colon}[{}]{sp}}}"#,
                        v[20..23].join(","),
                        v[23..26].join(",")
                    )
                } else {
                    String::new()
                };
                format!(
                    r#"{sp}{{{sp}"t"{colon}{},"pose"{colon}[{}],"velocity"{colon}[{}],"acceleration"{colon}[{}]{wrench}{sp}}}"#,
                    v[0],
                    v[1..7].join(","),
                    v[7..13].join(","),
                    v[13..19].join(",")
                )
            })
            .collect();
        let text = format!(r#"{{"friction":false,"samples":[{}]}}"#, samples.join(","));
        let reference: api::EvaluateRequest = serde_json::from_str(&text).unwrap();
        let reference = serde_json::to_string(&reference).unwrap();
        assert!(reference.contains("-0.0"), "case {case}: the -0 is in the request");
        for threads in 2..=4 {
            let cut = api::bulk::parse_in_pieces(&text, threads).expect("cut in pieces");
            assert_eq!(serde_json::to_string(&cut).unwrap(), reference, "case {case}, {threads} threads");
        }
    }
}

#[test]
fn short_requests_cut_in_pieces_are_the_requests_parsed_whole() {
    // The cuts on texts of a few samples (the fuzz target's lengths), where a piece may hold
    // one sample or none: where the parse in pieces answers, it is serde_json's request.
    let mut rng = StdRng::seed_from_u64(45);
    let mut answered = 0;
    for case in 0..300 {
        let n = rng.random_range(1..12);
        let text = request_text(&mut rng, n, case % 2 == 1);
        let reference: api::EvaluateRequest = serde_json::from_str(&text).unwrap();
        for threads in 2..=4 {
            if let Some(cut) = api::bulk::parse_in_pieces_any_length(&text, threads) {
                answered += 1;
                assert_eq!(serde_json::to_string(&cut).unwrap(), serde_json::to_string(&reference).unwrap());
            }
        }
    }
    assert!(answered > 300, "{answered} of 900 cut");
}

#[test]
fn a_request_cut_in_pieces_is_refused_as_the_whole_one_is() {
    // Broken samples in every piece's place, broken texts around the array, and texts whose
    // cuts fall where no sample starts: the error (or the value) of from_json of the whole.
    let mut rng = StdRng::seed_from_u64(44);
    let base = request_text(&mut rng, 2000, false);
    let at = |frac: f64| {
        let k = (base.len() as f64 * frac) as usize;
        k + base[k..].find("\"pose\":[").unwrap() + 8
    };
    let mut texts = vec![
        format!("{base} x"),
        base.replacen("\"samples\"", "\"samples\":[],\"samples\"", 1),
        base.replacen("\"samples\":", "\"samples\":{\"a\":1},\"x\":", 1),
        base.replacen("\"samples\":[", "\"samples\":[,", 1),
        base.replacen("\"samples\":[", "\"sam\\u0070les\":[", 1),
        format!("{}]{}", &base[..base.len() - 1], "}"),
        // Long strings holding `,{` before the array (skipped by the search for it), and after
        // it, where the last cut falls (an unknown robot name is refused later, by evaluate).
        base.replacen("{", &format!("{{\"unknown\":\"{}\",", ",{\\\"".repeat(50_000)), 1),
        format!("{},\"robot\":\"{}\"}}", &base[..base.len() - 1], ",{".repeat(400_000)),
    ];
    for frac in [0.01, 0.3, 0.5, 0.51, 0.75, 0.97, 0.999] {
        let k = at(frac);
        texts.push(format!("{}1,{}", &base[..k], &base[k..]));
        texts.push(format!("{}\"1\",{}", &base[..k], &base[k..]));
        texts.push(format!("{}{}", &base[..k], &base[k + 1..]));
        let j = k - 8;
        texts.push(format!("{}\"extra\":1,{}", &base[..j], &base[j..]));
    }
    for (i, text) in texts.iter().enumerate() {
        let want = whole(text);
        for threads in 2..=4 {
            assert_eq!(in_pieces(text, threads), want, "text {i}, {threads} threads");
        }
    }
    assert!(texts.iter().filter(|t| whole(t).is_err()).count() >= 30);
    // The robot name after the array: a valid request, whose last cut fell inside the name.
    let after = &texts[7];
    assert!(whole(after).is_ok() || base.contains("\"robot\""));
    assert!(api::bulk::parse_in_pieces(after, 2).is_none());
}

/// Samples with every optional group, then some dropped and special numbers poked in.
fn answers(n: usize, seed: u64) -> api::EvaluateResponse {
    let body = json!({ "samples": samples(n, seed), "contributions": true });
    let req: api::EvaluateRequest = api::from_json(&body.to_string()).unwrap();
    let mut resp = api::evaluate(&Robots::builtin(), &req, 1_000_000).unwrap();
    let mut rng = StdRng::seed_from_u64(seed);
    let special =
        [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0, 5e-324, f64::MAX, -1e-310, 1e21, 1e-7];
    for s in &mut resp.samples {
        for k in 0..rng.random_range(0..4) {
            let v = special[rng.random_range(0..special.len())];
            let j = rng.random_range(0..6);
            match k {
                0 => s.slider_position[j] = v,
                1 => s.force[j] = v,
                _ => s.t = v,
            }
        }
        if rng.random() {
            s.reactions = None;
        }
        if rng.random() {
            s.links = None;
            s.singularity = None;
        }
        if rng.random() {
            s.u_angle = None;
            s.violations = None;
        }
        if rng.random_range(0..4) == 0 {
            s.friction = None;
            s.contributions = None;
            s.s_angle = None;
            s.stroke_margin = None;
        }
    }
    resp
}

#[test]
fn samples_are_encoded_as_serde_json_encodes_them() {
    let resp = answers(300, 12);
    for s in &resp.samples {
        let mut got = Vec::new();
        api::bulk::encode_sample(&mut got, s).unwrap();
        assert_eq!(String::from_utf8(got).unwrap(), serde_json::to_string(s).unwrap());
    }
}

#[test]
fn answers_encoded_on_threads_are_serde_jsons_bytes() {
    // Around the thresholds: one sample, one thread's share, and blocks of 4096 samples a
    // thread (the last one short).
    for n in [1, 511, 512, 4097, 8192, 12_289] {
        let mut resp = answers(n.min(600), n as u64);
        let copy = resp.samples.clone();
        resp.samples = copy.iter().cycle().take(n).cloned().collect();
        let want = serde_json::to_string(&resp).unwrap() + "\n";
        for threads in 1..=4 {
            // The command's way: the pieces handed to a sink, one buffer reused.
            let mut got = Vec::new();
            api::bulk::encode_evaluate(&resp, threads, |b: &[u8]| {
                got.extend_from_slice(b);
                Ok::<_, serde_json::Error>(())
            })
            .unwrap();
            assert!(got == want.as_bytes(), "{n} samples on {threads} threads");
            // The service's pieces: the same bytes, none empty but the envelope's own.
            let pieces = api::bulk::evaluate_json_pieces(&resp, threads).unwrap();
            assert!(pieces.concat() == want.as_bytes(), "{n} samples on {threads} threads, in pieces");
            assert!(
                pieces.len() >= 3 && pieces.iter().all(|p| !p.is_empty()),
                "{n} samples, {threads} threads"
            );
        }
    }
}

/// A long evaluate on a server with idle workers is computed on them (the loan) and answers
/// the library's one-thread bytes; the workers are back once it is done.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_long_request_on_lent_workers_answers_the_one_thread_bytes() {
    let mut config = hexaslide::service::config::Config::default();
    config.limits.workers = 3;
    let s = crate::service::start(config).await;
    for include in [json!([]), json!(["angles", "violations"])] {
        let text = json!({ "friction": false, "include": include, "samples": samples(3000, 13) }).to_string();
        let req: api::EvaluateRequest = serde_json::from_str(&text).unwrap();
        let want = serde_json::to_string(&api::evaluate(&Robots::builtin(), &req, 1_000_000).unwrap())
            .unwrap()
            + "\n";
        let got = crate::service::post(&s.url("/v1/evaluate"), &text).await;
        assert_eq!(got.status, 200);
        assert!(got.body == want.as_bytes(), "include {include}");
        // Sent in the pieces it was encoded in, with its length declared.
        let length = got.headers.get("content-length").and_then(|v| v.to_str().ok());
        assert_eq!(length, Some(want.len().to_string().as_str()), "include {include}");
    }
    let metrics = String::from_utf8(crate::service::get(&s.url("/metrics")).await.body).unwrap();
    let busy = metrics.lines().find(|l| l.starts_with("hexaslide_busy_workers ")).expect("the gauge");
    assert_eq!(busy, "hexaslide_busy_workers 0", "{busy}");
    s.stop().await;
}
