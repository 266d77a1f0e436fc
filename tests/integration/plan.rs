//! The planning pipeline (`hexaslide::planner::plan`, `hexaslide plan`): the paper's circle as a
//! plan against the analytic circle through evaluate, checks between samples against dense
//! sampling, the violation policies, sampling, CSV, and bad input.

use std::io::Write;
use std::process::{Command, Stdio};

use hexaslide::dynamics::{DynamicsOptions, inverse_dynamics};
use hexaslide::kinematics::{LinkModel, inverse_kinematics};
use hexaslide::model::{PAPER_HOME_Z, Robot};
use hexaslide::planner::plan::{PlanError, PlanOptions, ViolationPolicy, plan, sample_trajectory};
use hexaslide::planner::trajectory::{Move, PathInput, PathLimits, PhaseKind, Waypoint, plan_trajectory};
use hexaslide::planner::types::TimingMode;
use hexaslide::trajectories::circle;

const ZH: f64 = PAPER_HOME_Z;

fn home() -> [f64; 6] {
    [0.0, 0.0, ZH, 0.0, 0.0, 0.0]
}

fn limits(v: f64, a: f64) -> PathLimits {
    PathLimits::new(&Robot::paper(), [v; 6], [a; 6], None)
}

fn run_cli(args: &[&str], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hexaslide"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The paper's test case as a plan: 100 mm circle at 40 rpm, two turns. During the cruise
/// phase the platform must be exactly on the analytic circle at the feed, so the slider motion
/// and forces equal evaluate's on the analytically sampled circle at the same angle.
#[test]
fn paper_circle_plan_matches_the_analytic_circle() {
    let robot = Robot::paper();
    let (r, rpm) = (0.1, 40.0);
    let w = rpm * 2.0 * std::f64::consts::PI / 60.0;
    let start = [r, 0.0, ZH, 0.0, 0.0, 0.0];
    let mut lim = limits(2.0, 20.0);
    lim.feed = Some(r * w);
    let input = PathInput {
        waypoints: vec![
            Waypoint::new(start, Move::Linear),
            Waypoint {
                pose: start,
                motion: Move::Arc { center: [0.0, 0.0, ZH], normal: [0.0, 0.0, 1.0], turns: 2 },
                ..Default::default()
            },
        ],
        limits: lim,
        blend_tolerance: 0.0,
    };
    let opts = PlanOptions { sample_period: 0.005, timing: TimingMode::Coordinate, ..Default::default() };
    let p = plan(&robot, &input, &opts).unwrap();
    let piece = &p.trajectory.pieces()[0];
    let cruise = piece.phases.iter().find(|ph| ph.kind == PhaseKind::Cruise).expect("a cruise phase");
    assert!(cruise.t_end - cruise.t_start > 1.0, "cruise too short: {cruise:?}");
    let dyn_opts = DynamicsOptions::default();
    let mut compared = 0;
    for s in p.samples.iter().filter(|s| s.t > cruise.t_start + 1e-6 && s.t < cruise.t_end - 1e-6) {
        let [x, y, ..] = s.state.pose;
        let theta = y.atan2(x).rem_euclid(2.0 * std::f64::consts::PI);
        let reference = circle(&robot, r, rpm, theta / w);
        for k in 0..6 {
            assert!((s.state.pose[k] - reference.pose[k]).abs() < 1e-9, "t={} pose[{k}]", s.t);
            assert!((s.state.velocity[k] - reference.velocity[k]).abs() < 1e-9, "t={} velocity[{k}]", s.t);
            assert!((s.state.acceleration[k] - reference.acceleration[k]).abs() < 1e-8, "t={} acc[{k}]", s.t);
        }
        let kin = inverse_kinematics(&robot, &reference, LinkModel::Slender).unwrap();
        let d = inverse_dynamics(&robot, &kin, &dyn_opts).unwrap();
        for i in 0..6 {
            assert!((s.slider_position[i] - kin.legs[i].lambda).abs() < 1e-9, "t={} leg {i} lambda", s.t);
            assert!((s.slider_velocity[i] - kin.legs[i].lambda_dot).abs() < 1e-8, "t={} leg {i}", s.t);
            assert!(
                (s.force[i] - d.force[i]).abs() < 1e-6 * (1.0 + d.force[i].abs()),
                "t={} leg {i} force",
                s.t
            );
        }
        compared += 1;
    }
    assert!(compared > 300, "only {compared} cruise samples compared");
}

#[test]
fn samples_are_periodic_and_the_last_lands_on_the_end() {
    let robot = Robot::paper();
    let input = PathInput {
        waypoints: vec![
            Waypoint::new(home(), Move::Linear),
            Waypoint::new([0.03, 0.01, ZH, 0.0, 0.0, 0.05], Move::Linear),
        ],
        limits: limits(0.1, 0.5),
        blend_tolerance: 0.0,
    };
    let period = 0.0037;
    let p = plan(&robot, &input, &PlanOptions { sample_period: period, ..Default::default() }).unwrap();
    let n = p.samples.len();
    let duration = p.trajectory.duration();
    assert_eq!(p.samples[n - 1].t, duration, "last sample must be at the end");
    for (k, s) in p.samples[..n - 1].iter().enumerate() {
        assert!((s.t - k as f64 * period).abs() < 1e-12, "sample {k} at {}", s.t);
    }
    assert!(duration - p.samples[n - 2].t > 0.0 && duration - p.samples[n - 2].t <= period + 1e-12);
    assert_eq!(n, (duration / period).ceil() as usize + 1);
}

/// Far from every limit the summary is the trajectory's: never below the samples' own
/// extrema (worked out here from the returned samples and the robot's stroke and margin), and
/// within 1% of them at 10 ms (slow moves; a force peaks where an acceleration starts, between
/// samples. The peaks against a dense evaluation:
/// `checks::peaks_are_the_trajectorys_against_a_dense_10_khz_evaluation`).
#[test]
fn summary_of_a_plan_far_from_its_limits_bounds_the_samples_extrema() {
    let robot = Robot::paper();
    let input = PathInput {
        waypoints: vec![
            Waypoint::new(home(), Move::Linear),
            Waypoint::new([0.03, -0.02, ZH + 0.01, 0.02, 0.0, -0.03], Move::Linear),
            Waypoint::new([-0.02, 0.03, ZH - 0.01, 0.0, 0.02, 0.0], Move::Linear),
        ],
        limits: limits(0.05, 0.5),
        blend_tolerance: 0.0,
    };
    let tr = plan_trajectory(&robot, &input, &[]).unwrap();
    let opts = PlanOptions { sample_period: 0.01, ..Default::default() };
    let (samples, report) = sample_trajectory(&robot, &tr, &opts).unwrap();
    assert!(report.ok && report.violations.is_empty(), "{:?}", report.violations);
    let lim = robot.limits();
    for leg in 0..6 {
        let speed = samples.iter().map(|s| s.slider_velocity[leg].abs()).fold(0.0, f64::max);
        let force = samples.iter().map(|s| s.force[leg].abs()).fold(0.0, f64::max);
        let margin = samples
            .iter()
            .map(|s| {
                let x = s.slider_position[leg];
                (x - lim.stroke_margin).min(robot.legs()[leg].stroke - lim.stroke_margin - x)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(speed < 0.9 * lim.slider_speed && force < 0.9 * lim.force, "leg {leg}: too close to a limit");
        let (rs, rf, rm) =
            (report.peak_slider_speed[leg], report.peak_force[leg], report.min_stroke_margin[leg]);
        assert!(
            rs >= speed * (1.0 - 1e-6) && rs <= speed * 1.01,
            "leg {leg}: peak slider speed {rs} vs {speed}"
        );
        assert!(rf >= force * (1.0 - 1e-6) && rf <= force * 1.01, "leg {leg}: peak force {rf} vs {force}");
        assert!(
            rm <= margin + 1e-9 && rm >= margin - 1e-2 * margin.abs(),
            "leg {leg}: least stroke margin {rm} vs {margin}"
        );
    }
}

/// A slider-speed peak between coarse samples must be found: the reported peak equals the
/// maximum of a dense sampling written here (1e-5 s steps), and exceeds the coarse samples'.
#[test]
fn peaks_between_samples_are_refined() {
    let robot = Robot::paper();
    let input = PathInput {
        waypoints: vec![
            Waypoint::new(home(), Move::Linear),
            Waypoint::new([0.08, -0.05, ZH + 0.03, 0.0, 0.0, 0.0], Move::Linear),
        ],
        limits: limits(0.3, 3.0),
        blend_tolerance: 0.0,
    };
    let tr = plan_trajectory(&robot, &input, &[]).unwrap();
    // Tighten the slider speed limit to just above the real peak so that refinement is
    // triggered (>= 90% of the limit), then check the refined peak.
    let mut dense_peak = [0.0_f64; 6];
    let steps = (tr.duration() / 1e-5) as usize;
    for k in 0..=steps {
        let t = (k as f64 * 1e-5).min(tr.duration());
        let st = tr.state_at(&robot, t).unwrap();
        let kin = inverse_kinematics(&robot, &st, LinkModel::Slender).unwrap();
        for (peak, leg) in dense_peak.iter_mut().zip(&kin.legs) {
            *peak = peak.max(leg.lambda_dot.abs());
        }
    }
    let top = dense_peak.iter().cloned().fold(0.0, f64::max);
    let mut spec = robot.spec().clone();
    spec.limits.slider_speed = top * 1.05;
    let tight = Robot::new(spec).unwrap();
    let opts = PlanOptions { sample_period: 0.07, ..Default::default() };
    let (samples, report) = sample_trajectory(&tight, &tr, &opts).unwrap();
    let leg = (0..6).max_by(|&a, &b| dense_peak[a].total_cmp(&dense_peak[b])).unwrap();
    let coarse = samples.iter().map(|s| s.slider_velocity[leg].abs()).fold(0.0, f64::max);
    assert!(coarse < dense_peak[leg] - 1e-4, "the coarse samples already hit the peak; pick another period");
    // The refined peak is at least the dense one and above it by no more than the slope times
    // the dense step (the peak may sit on a kink of the velocity, where the profile's
    // acceleration jumps): |slider acceleration| < 5 m/s² here, step 1e-5 s.
    assert!(
        report.peak_slider_speed[leg] >= dense_peak[leg] - 1e-12
            && report.peak_slider_speed[leg] - dense_peak[leg] < 5e-5,
        "leg {leg}: refined peak {} vs dense {} (coarse {coarse})",
        report.peak_slider_speed[leg],
        dense_peak[leg]
    );
    // And a limit between the coarse maximum and the true peak is reported as broken.
    let mut spec = robot.spec().clone();
    spec.limits.slider_speed = 0.5 * (coarse + dense_peak[leg]);
    let (_, report) = sample_trajectory(&Robot::new(spec).unwrap(), &tr, &opts).unwrap();
    assert!(
        report.violations.iter().any(|v| v.leg == Some(leg) && v.kind.as_str() == "slider_speed"),
        "a violation between samples slipped through: {:?}",
        report.violations
    );
}

fn fast_input() -> PathInput {
    PathInput {
        waypoints: vec![
            Waypoint::new(home(), Move::Linear),
            Waypoint::new([0.1, 0.0, ZH, 0.0, 0.0, 0.0], Move::Linear),
            Waypoint::new([0.1, 0.08, ZH + 0.02, 0.0, 0.05, 0.0], Move::Linear),
        ],
        limits: limits(3.0, 60.0),
        blend_tolerance: 0.0,
    }
}

#[test]
fn policies_report_reject_and_slow_down() {
    let robot = Robot::paper();
    let input = fast_input();
    // Coordinate timing: the machine's limits are only checked, so this fast input breaks them.
    let coordinate = PlanOptions { timing: TimingMode::Coordinate, ..Default::default() };
    let report = plan(&robot, &input, &coordinate).unwrap();
    assert!(!report.checks.ok && !report.checks.violations.is_empty());
    let kinds: Vec<_> = report.checks.violations.iter().map(|v| v.kind.as_str()).collect();
    assert!(kinds.iter().all(|k| ["slider_speed", "slider_acceleration", "force"].contains(k)), "{kinds:?}");
    for v in &report.checks.violations {
        assert!(v.first_time <= v.worst_time + 1e-12 || v.first_time >= 0.0);
        assert!(v.worst_value.abs() > v.limit, "{v:?}");
    }
    match plan(&robot, &input, &PlanOptions { policy: ViolationPolicy::Reject, ..coordinate.clone() }) {
        Err(PlanError::Rejected { violations }) => assert_eq!(violations, report.checks.violations),
        other => panic!("reject: {other:?}"),
    }
    let slow = plan(&robot, &input, &PlanOptions { policy: ViolationPolicy::SlowDown, ..coordinate.clone() })
        .unwrap();
    assert!(slow.checks.ok, "slow_down left {:?}", slow.checks.violations);
    assert!(slow.trajectory.duration() > report.trajectory.duration());
    // No slower than needed: shrinking any stretched piece's factor by 1% breaks a limit.
    for (i, &k) in slow.time_scale.iter().enumerate().filter(|(_, k)| **k > 1.0) {
        let mut scale = slow.time_scale.clone();
        scale[i] = (k * 0.99).max(1.0);
        let tr = plan_trajectory(&robot, &input, &scale).unwrap();
        let (_, rep) = sample_trajectory(&robot, &tr, &coordinate).unwrap();
        assert!(!rep.ok, "piece {i}: a 1% smaller stretch ({}) still satisfies every limit", scale[i]);
    }
    assert!(slow.time_scale.iter().any(|&k| k > 1.0));
}

#[test]
fn slow_down_refuses_what_time_cannot_fix() {
    let robot = Robot::paper();
    // Move far enough down that a slider leaves its stroke (reachable, but outside the rail).
    let mut target = home();
    let mut found = false;
    for k in 1..60 {
        target[2] = ZH + 0.01 * k as f64;
        let st = hexaslide::kinematics::PoseState::at_rest(target);
        match inverse_kinematics(&robot, &st, LinkModel::Slender) {
            Ok(kin)
                if kin.legs.iter().zip(robot.legs()).any(|(l, g)| l.lambda < 0.0 || l.lambda > g.stroke) =>
            {
                found = true;
                break;
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    assert!(found, "no reachable pose outside the stroke found");
    let input = PathInput {
        waypoints: vec![Waypoint::new(home(), Move::Linear), Waypoint::new(target, Move::Linear)],
        limits: limits(0.1, 1.0),
        blend_tolerance: 0.0,
    };
    let coordinate = PlanOptions { timing: TimingMode::Coordinate, ..Default::default() };
    match plan(&robot, &input, &PlanOptions { policy: ViolationPolicy::SlowDown, ..coordinate.clone() }) {
        Err(PlanError::Unfixable { reason, violations, .. }) => {
            assert!(reason.contains("stroke"), "{reason}");
            assert!(violations.iter().any(|v| v.kind.as_str() == "stroke"));
        }
        other => panic!("expected Unfixable, got {other:?}"),
    }
    let reported = plan(&robot, &input, &coordinate).unwrap();
    let v = reported.checks.violations.iter().find(|v| v.kind.as_str() == "stroke").unwrap();
    let leg = v.leg.unwrap();
    assert!(reported.checks.min_stroke_margin[leg] < 0.0);
    // The first time is where lambda first leaves the stroke on the samples (or earlier,
    // refined); check against the samples directly.
    let first_sample = reported
        .samples
        .iter()
        .find(|s| s.slider_position[leg] < 0.0 || s.slider_position[leg] > robot.legs()[leg].stroke)
        .unwrap();
    assert!(v.first_time <= first_sample.t + 1e-12);
}

#[test]
fn cli_plan_json_csv_and_errors() {
    let req = r#"{"waypoints":[{"pose":[0,0,0.930172230640337,0,0,0]},{"pose":[0.02,0,0.930172230640337,0,0,0]}],
                 "timing":"coordinate","limits":{"velocity":[0.1,0.1,0.1,0.5,0.5,0.5],"acceleration":[1,1,1,2,2,2]},"sample_period":0.01}"#;
    let (code, out, err) = run_cli(&["plan", "--input", "-"], req);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let n = v["samples"].as_array().unwrap().len();
    assert_eq!(n, v["sample_count"].as_u64().unwrap() as usize);
    for key in [
        "t",
        "pose",
        "velocity",
        "acceleration",
        "slider_position",
        "slider_velocity",
        "slider_acceleration",
        "force",
    ] {
        assert!(v["samples"][0].get(key).is_some(), "sample field {key} missing");
    }
    for key in ["ok", "violations", "peak_slider_speed", "peak_force", "min_stroke_margin"] {
        assert!(v["checks"].get(key).is_some(), "checks field {key} missing");
    }
    assert!(v["trajectory"]["pieces"][0]["phases"].as_array().unwrap().len() >= 2);
    assert!(v["duration"].as_f64().unwrap() > 0.0);

    let (code, csv, err) = run_cli(&["plan", "--input", "-", "--csv"], req);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), n + 1);
    assert!(lines[0].starts_with("t_s,x_m,y_m,z_m,psi_rad,theta_rad,phi_rad,vx_m_per_s"), "{}", lines[0]);
    // Times are the multiples of the period (0.01 s) they are, in its decimals.
    for (k, l) in lines[1..n].iter().enumerate() {
        assert_eq!(l.split(',').next().unwrap(), format!("{:.2}", k as f64 / 100.0), "row {k}");
    }
    assert_eq!(lines[0].split(',').count(), 1 + 18 + 24);
    assert!(lines[1..].iter().all(|l| l.split(',').count() == 43));

    let bad = [
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
            "waypoints",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
            "waypoints: every waypoint coincides",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0],"feed":0}]}"#,
            "waypoints[1].feed",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0],"dwell":-1},{"pose":[0.01,0,0.93,0,0,0]}]}"#,
            "waypoints[0].dwell",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0],"move":"rapid","feed":0.1}]}"#,
            "waypoints[1].feed",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0],"dwell":1,"blend_tolerance":0.001}]}"#,
            "waypoints[1].blend_tolerance",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"limits":{"velocity":[1,0,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
            "limits.velocity[1]",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,-1,1,1,1]}}"#,
            "limits.acceleration[2]",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]},"sample_period":1e-12}"#,
            "sample_period",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]},"sample_period":0}"#,
            "sample_period",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0],"move":"arc"}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
            "waypoints[1].center",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0],"center":[0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
            "waypoints[1].move",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]},"blend_tolerance":-1}"#,
            "blend_tolerance",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]},"on_violation":"ignore"}"#,
            "on_violation",
        ),
        (
            r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,1e999]}],"limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#,
            "waypoints[1].pose",
        ),
    ];
    for (body, field) in bad {
        let (code, _, err) = run_cli(&["plan", "--input", "-"], body);
        assert_eq!(code, cli_exit(&err), "{field}: exit {code}, stderr {err}");
        assert!(err.starts_with(&format!("error: {field}")), "expected the error to name {field}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // An unreachable waypoint: exit 3, named.
    let far = r#"{"waypoints":[{"pose":[0,0,0.930172230640337,0,0,0]},{"pose":[0,0,5,0,0,0]}],
                 "limits":{"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,1]}}"#;
    let (code, _, err) = run_cli(&["plan", "--input", "-"], far);
    assert_eq!(code, 3, "{err}");
    assert!(err.starts_with("error: waypoints[1].pose: pose unreachable for leg 1 "), "{err}");
    // Reject: exit 3 and the violations as details.
    let fast = r#"{"waypoints":[{"pose":[0,0,0.930172230640337,0,0,0]},{"pose":[0.1,0,0.930172230640337,0,0,0]}],
                  "timing":"coordinate","limits":{"velocity":[3,3,3,3,3,3],"acceleration":[60,60,60,60,60,60]},"on_violation":"reject"}"#;
    let (code, _, err) = run_cli(&["plan", "--input", "-"], fast);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("details: [") && err.contains("\"kind\""), "{err}");
}

/// The README's plan example runs, is feasible, and is the paper's circle followed by a rapid
/// move home.
#[test]
fn readme_plan_example_runs() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let at = readme.find("## Planning").expect("README has a Planning section");
    let start = readme[at..].find("```json").unwrap() + at + 7;
    let end = readme[start..].find("```").unwrap() + start;
    let (code, out, err) = run_cli(&["plan", "--input", "-"], &readme[start..end]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["checks"]["ok"], true, "{}", v["checks"]);
    let kinds: Vec<_> =
        v["trajectory"]["pieces"].as_array().unwrap().iter().map(|p| p["kind"].clone()).collect();
    assert_eq!(kinds, ["arc", "rapid"]);
    // Two turns of a 0.1 m circle at the feed take at least 4 pi r / feed.
    let arc = &v["trajectory"]["pieces"][0];
    let t_arc = arc["t_end"].as_f64().unwrap() - arc["t_start"].as_f64().unwrap();
    assert!(t_arc > 4.0 * std::f64::consts::PI * 0.1 / 0.41887902047863906);
}

// ---------------------------------------------------------------------------------------------
// The plan options of the wire: `timing`, optional `limits`, `slider_limits.force`
// ---------------------------------------------------------------------------------------------

const LINE: &str =
    r#""waypoints":[{"pose":[0,0,0.930172230640337,0,0,0]},{"pose":[0.02,0,0.930172230640337,0,0,0]}]"#;
const LIMITS: &str = r#""limits":{"velocity":[0.1,0.1,0.1,0.5,0.5,0.5],"acceleration":[1,1,1,2,2,2]}"#;

/// A plan request: the 20 mm line, a 10 ms period and `rest` (more members, or nothing).
fn line_request(rest: &str) -> String {
    let sep = if rest.is_empty() { "" } else { "," };
    format!(r#"{{{LINE},"sample_period":0.01{sep}{rest}}}"#)
}

/// The exit code of a refused plan: 3 for a check across fields or against the robot (HTTP
/// 422: no motion, a slider limit above the robot's), else 2 (invalid input, HTTP 400).
fn cli_exit(err: &str) -> i32 {
    let cross_field = [
        "exceeds the robot's",
        "every waypoint coincides",
        "has no feed",
        "has no move to feed",
        "is an exact stop",
    ];
    if cross_field.iter().any(|m| err.contains(m)) { 3 } else { 2 }
}

/// `hexaslide plan` on `body` fails with exit 2 (3 for a cross-field check) and exactly this
/// first line on stderr.
fn cli_refuses(body: &str, expected: &str) {
    let (code, out, err) = run_cli(&["plan", "--input", "-"], body);
    assert_eq!(code, cli_exit(&err), "{body}: exit {code}, stderr {err}");
    assert!(out.is_empty(), "{body}: a partial answer {out}");
    assert_eq!(err.lines().next(), Some(expected), "{body}");
}

/// `hexaslide plan` on `body` fails with exit 2 and a first line on stderr starting with
/// `prefix`.
fn cli_refuses_with(body: &str, prefix: &str) {
    let (code, out, err) = run_cli(&["plan", "--input", "-"], body);
    assert_eq!(code, 2, "{body}: exit {code}, stderr {err}");
    assert!(out.is_empty(), "{body}: a partial answer {out}");
    assert!(err.lines().next().is_some_and(|l| l.starts_with(prefix)), "{body}: {err:?} vs {prefix:?}");
}

/// `hexaslide plan` on `body` succeeds; its JSON answer.
fn cli_plans(body: &str) -> serde_json::Value {
    let (code, out, err) = run_cli(&["plan", "--input", "-"], body);
    assert_eq!(code, 0, "{body}: {err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn cli_plan_timing_limits_and_slider_force_are_validated_naming_the_field() {
    let required = r#"required with "timing": "coordinate""#;
    // timing: only "machine" or "coordinate".
    // (serde's words, then " at line L column C").
    cli_refuses_with(
        &line_request(&format!(r#""timing":"fast",{LIMITS}"#)),
        "error: timing: unknown variant `fast`, expected `machine` or `coordinate` at line 1",
    );
    cli_refuses_with(&line_request(&format!(r#""timing":1,{LIMITS}"#)), "error: timing: ");
    cli_refuses_with(&line_request(r#""timing":"Machine""#), "error: timing: unknown variant `Machine`");
    // Unknown members of limits and slider_limits are refused as before.
    cli_refuses_with(
        &line_request(r#""slider_limits":{"forces":100}"#),
        "error: slider_limits.forces: unknown field",
    );
    cli_refuses_with(
        &line_request(r#""limits":{"speed":[1,1,1,1,1,1]}"#),
        "error: limits.speed: unknown field",
    );
    // Coordinate timing needs its limits: the whole object, and velocity and acceleration.
    cli_refuses(&line_request(r#""timing":"coordinate""#), &format!("error: limits: {required}"));
    cli_refuses(
        &line_request(r#""timing":"coordinate","limits":{"acceleration":[1,1,1,2,2,2]}"#),
        &format!("error: limits.velocity: {required}"),
    );
    cli_refuses(
        &line_request(r#""timing":"coordinate","limits":{"velocity":[1,1,1,2,2,2],"feed":0.1}"#),
        &format!("error: limits.acceleration: {required}"),
    );
    // Given coordinate limits are checked under machine timing too.
    cli_refuses(
        &line_request(r#""limits":{"velocity":[1,1,1,0,1,1]}"#),
        "error: limits.velocity[3]: limit must be finite and > 0, got 0",
    );
    cli_refuses(
        &line_request(r#""limits":{"acceleration":[1,1,1,1,1,-2]}"#),
        "error: limits.acceleration[5]: limit must be finite and > 0, got -2",
    );
    // slider_limits.force: finite and > 0, and (either timing) at most the robot's 400 N.
    for (force, expected) in [
        ("0", "limit must be finite and > 0, got 0"),
        ("-1", "limit must be finite and > 0, got -1"),
        ("-0.0", "limit must be finite and > 0, got -0"),
        (
            "400.5",
            "400.5 N exceeds the robot's force limit 400 N (a request may only tighten the robot's limits)",
        ),
        (
            "500",
            "500 N exceeds the robot's force limit 400 N (a request may only tighten the robot's limits)",
        ),
    ] {
        cli_refuses(
            &line_request(&format!(r#"{LIMITS},"slider_limits":{{"force":{force}}}"#)),
            &format!("error: slider_limits.force: {expected}"),
        );
        // Without any coordinate limit the same, and under coordinate timing.
        cli_refuses(
            &line_request(&format!(r#""timing":"machine","slider_limits":{{"force":{force}}}"#)),
            &format!("error: slider_limits.force: {expected}"),
        );
        cli_refuses(
            &line_request(&format!(r#""timing":"coordinate",{LIMITS},"slider_limits":{{"force":{force}}}"#)),
            &format!("error: slider_limits.force: {expected}"),
        );
    }
    // JSON has no NaN or infinity: an overflowing literal is a parse error naming the field.
    cli_refuses_with(&line_request(r#""slider_limits":{"force":1e999}"#), "error: slider_limits.force: ");
    // The slider speed and acceleration alike, against the robot's 1.5 m/s and 20 m/s².
    cli_refuses(
        &line_request(r#""slider_limits":{"velocity":1.6}"#),
        "error: slider_limits.velocity: 1.6 m/s exceeds the robot's slider speed limit 1.5 m/s (a request may only tighten the robot's limits)",
    );
    cli_refuses(
        &line_request(r#""slider_limits":{"acceleration":20.001}"#),
        "error: slider_limits.acceleration: 20.001 m/s² exceeds the robot's slider acceleration limit 20 m/s² (a request may only tighten the robot's limits)",
    );
    cli_refuses(
        &line_request(&format!(r#""timing":"coordinate",{LIMITS},"slider_limits":{{"velocity":0}}"#)),
        "error: slider_limits.velocity: limit must be finite and > 0, got 0",
    );
    // The robot's limit is the request's robot's: an inline robot with a 250 N force limit.
    let (code, robot, err) = run_cli(&["robot", "--format", "json"], "");
    assert_eq!(code, 0, "{err}");
    let mut robot: serde_json::Value = serde_json::from_str(&robot).unwrap();
    robot["name"] = "weak".into();
    robot["limits"]["force"] = 250.0.into();
    cli_refuses(
        &line_request(&format!(r#""robot":{robot},"slider_limits":{{"force":300}}"#)),
        "error: slider_limits.force: 300 N exceeds the robot's force limit 250 N (a request may only tighten the robot's limits)",
    );
    let v = cli_plans(&line_request(&format!(r#""robot":{robot},{LIMITS},"slider_limits":{{"force":250}}"#)));
    assert_eq!(v["robot"], "weak");
}

#[test]
fn cli_plan_answer_names_the_timing_used() {
    // Default: machine.
    let v = cli_plans(&line_request(LIMITS));
    assert_eq!(v["timing"], "machine");
    let v =
        cli_plans(&line_request(&format!(r#""timing":"machine",{LIMITS},"slider_limits":{{"force":399}}"#)));
    assert_eq!(v["timing"], "machine");
    let v = cli_plans(&line_request(&format!(r#""timing":"coordinate",{LIMITS}"#)));
    assert_eq!(v["timing"], "coordinate");
    // Coordinate timing does not time linear moves by slider_limits.force, but judges them by
    // it: the trajectory is the one without it, the checks use the tighter limit.
    let with = cli_plans(&line_request(&format!(
        r#""timing":"coordinate",{LIMITS},"slider_limits":{{"force":300}}"#
    )));
    assert_eq!(with["timing"], "coordinate");
    assert_eq!(with["duration"], v["duration"]);
    assert_eq!(with["trajectory"], v["trajectory"]);
    // The CSV takes the same options.
    let (code, csv, err) = run_cli(
        &["plan", "--input", "-", "--csv"],
        &line_request(&format!(r#""timing":"coordinate",{LIMITS}"#)),
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(csv.lines().count(), v["samples"].as_array().unwrap().len() + 1);
}

/// Needs the core's machine timing: today's core refuses the infinite coordinate limits that
/// stand for "no limit" (`limits.velocity[0]: limit must be finite and > 0, got inf`).
#[test]
fn cli_plan_machine_timing_needs_no_limits() {
    let v = cli_plans(&line_request(""));
    assert_eq!(v["timing"], "machine");
    assert_eq!(v["checks"]["ok"], true, "{}", v["checks"]);
    let v = cli_plans(&line_request(r#""timing":"machine","limits":{"feed":0.05}"#));
    assert_eq!(v["timing"], "machine");
}

/// The request's fields reach the core's inputs: the timing, infinite coordinate limits for
/// absent arrays under machine timing, the slider limits with the robot's as defaults.
#[test]
fn plan_options_map_onto_the_core_inputs() {
    use hexaslide::api::{Robots, from_json, plan::PlanRequest, plan::to_core};
    let robots = Robots::builtin();
    let core = |body: &str| {
        let req: PlanRequest = from_json(body).unwrap_or_else(|e| panic!("{body}: {e}"));
        let (_, input, opts) = to_core(&robots, &req, 1_000_000).unwrap_or_else(|e| panic!("{body}: {e}"));
        (input.limits, opts.timing)
    };
    let robot = Robot::paper();
    let lim = robot.limits();

    let (l, timing) = core(&line_request(""));
    assert_eq!(timing, TimingMode::Machine);
    assert_eq!(
        (l.velocity, l.acceleration, l.jerk, l.feed),
        ([f64::INFINITY; 6], [f64::INFINITY; 6], None, None)
    );
    assert_eq!(
        (l.slider_velocity, l.slider_acceleration, l.slider_jerk, l.slider_force),
        (lim.slider_speed, lim.slider_acceleration, None, lim.force)
    );
    assert_eq!(
        (lim.slider_speed, lim.slider_acceleration, lim.force),
        (1.5, 20.0, 400.0),
        "the paper machine"
    );

    let (l, timing) = core(&line_request(
        r#""timing":"machine","limits":{"velocity":[1,2,3,4,5,6],"feed":0.2},"slider_limits":{"velocity":1,"acceleration":10,"jerk":300,"force":350}"#,
    ));
    assert_eq!(timing, TimingMode::Machine);
    assert_eq!(
        (l.velocity, l.acceleration, l.feed),
        ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [f64::INFINITY; 6], Some(0.2))
    );
    assert_eq!(
        (l.slider_velocity, l.slider_acceleration, l.slider_jerk, l.slider_force),
        (1.0, 10.0, Some(300.0), 350.0)
    );

    let (l, timing) = core(&line_request(&format!(r#""timing":"coordinate",{LIMITS}"#)));
    assert_eq!(timing, TimingMode::Coordinate);
    assert_eq!(
        (l.velocity, l.acceleration),
        ([0.1, 0.1, 0.1, 0.5, 0.5, 0.5], [1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
    );
    assert_eq!(l.slider_force, lim.force);
    let (l, _) =
        core(&line_request(&format!(r#""timing":"coordinate",{LIMITS},"slider_limits":{{"force":300}}"#)));
    assert_eq!(l.slider_force, 300.0);
}

/// Machine timing's refusals are infeasible requests (exit 3, HTTP 422), named once: a force
/// limit below what holding the start pose takes (about 40 N per leg at home).
#[test]
fn cli_machine_timing_infeasible_is_exit_3_with_the_place() {
    let req = r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.05,0,0.93,0,0,0]}],"slider_limits":{"force":20}}"#;
    let (code, _, err) = run_cli(&["plan", "--input", "-"], req);
    assert_eq!(code, 3, "{err}");
    assert!(
        err.starts_with("error: waypoints[1]: machine timing: holding this pose at rest takes "),
        "{err}"
    );
    assert!(err.contains("over the force limit 20 N at 0.0% of the piece"), "{err}");
}

#[test]
fn the_sample_limit_error_reads_however_long_the_trajectory() {
    use hexaslide::planner::plan::samples_over;
    assert_eq!(samples_over(5_000_101, 50.001), "5000101 samples over 50.001000 s");
    // A near-infinite duration (a fuzzed limit of 1e-300 m/s): its count saturates.
    assert_eq!(samples_over(usize::MAX, 5e298), "1.845e19 samples over 5.000e298 s");
    assert_eq!(samples_over(999_999_999, 999_999.5), "999999999 samples over 999999.500000 s");
    assert_eq!(samples_over(1_000_000_000, 1e6), "1.000e9 samples over 1.000e6 s");
}
