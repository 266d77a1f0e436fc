//! The calibration example shipped in examples/calibration/ (README "Calibration"): its
//! calibrated robot reaches the noise floor that the machine as built (as-built.toml, the
//! machine that made the readings) shows on the same held-out readings, the command line gives
//! the README's picture byte for byte, and the calibrated file plans.

use hexaslide::api::calibration::{CalibrateRequest, CalibrateResponse, calibrate};
use hexaslide::api::{RobotFile, Robots};
use hexaslide::cancel::Cancel;
use hexaslide::kinematics::{FkOptions, forward_kinematics, inverse_kinematics_position};
use hexaslide::model::Robot;
use nalgebra::Vector3;
use serde_json::Value;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/calibration");

fn read(name: &str) -> String {
    std::fs::read_to_string(format!("{DIR}/{name}")).unwrap_or_else(|e| panic!("{DIR}/{name}: {e}"))
}

fn as_built() -> Robot {
    RobotFile::from_toml_str(&read("as-built.toml")).unwrap().to_robot().unwrap()
}

fn answer() -> (CalibrateRequest, CalibrateResponse) {
    let req: CalibrateRequest = hexaslide::api::from_json(&read("request.json")).unwrap();
    let resp = calibrate(&Robots::builtin(), &req, &Cancel::default()).unwrap();
    (req, resp)
}

#[test]
fn the_example_reaches_the_noise_floor_of_the_machine_as_built() {
    let (req, resp) = answer();
    assert_eq!((req.measurements.len(), req.validation.len()), (50, 30));
    assert_eq!(resp.rank, 54);
    // The noise floor: the true machine's own position error on the held-out readings (its FK
    // of the noisy encoder readings against the noisy tracker poses).
    let truth = as_built();
    let e2: f64 = req
        .validation
        .iter()
        .map(|m| {
            let x = forward_kinematics(&truth, &m.slider_position, &FkOptions::default()).unwrap().pose;
            let p = m.pose.unwrap();
            (Vector3::new(x[0], x[1], x[2]) - Vector3::new(p[0], p[1], p[2])).norm_squared()
        })
        .sum();
    let floor = (e2 / req.validation.len() as f64).sqrt();
    let v = resp.residual.validation.as_ref().unwrap();
    let (before, after) = (v.before.position.unwrap().rms, v.after.position.unwrap().rms);
    assert!(after <= 1.2 * floor, "held out {after:e} m against the floor {floor:e} m");
    assert!(before > 30.0 * floor && before > 2e-4, "before {before:e} m");
    // The calibrated robot's IK agrees with the machine as built to a few micrometres at the
    // held-out poses (the nominal robot is off by tenths of a millimetre).
    let cal = resp.robot.to_robot().unwrap();
    let (mut worst_cal, mut worst_nominal) = (0.0f64, 0.0f64);
    for m in &req.validation {
        let pose = m.pose.unwrap();
        let (t, _) = inverse_kinematics_position(&truth, &pose).unwrap();
        let (c, _) = inverse_kinematics_position(&cal, &pose).unwrap();
        let (n, _) = inverse_kinematics_position(&Robot::paper(), &pose).unwrap();
        for k in 0..6 {
            worst_cal = worst_cal.max((c[k] - t[k]).abs());
            worst_nominal = worst_nominal.max((n[k] - t[k]).abs());
        }
    }
    assert!(worst_cal < 2e-5, "calibrated IK off by {worst_cal:e} m");
    assert!(worst_nominal > 3e-4, "nominal IK off by {worst_nominal:e} m");
}

#[test]
fn the_readme_picture_is_what_calibrate_svg_draws_and_the_file_plans() {
    let dir = std::env::temp_dir().join(format!("hexaslide-calibration-example-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (svg, toml) = (dir.join("errors.svg"), dir.join("paper-calibrated.toml"));
    let o = crate::cli::run(
        &[
            "calibrate",
            "--input",
            &format!("{DIR}/request.json"),
            "--output",
            toml.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let drawn = std::fs::read_to_string(&svg).unwrap();
    let kept = format!("{DIR}/errors.svg");
    if std::env::var_os("UPDATE_PICTURES").is_some() {
        std::fs::write(&kept, &drawn).unwrap();
    }
    assert!(
        std::fs::read_to_string(&kept).unwrap() == drawn,
        "examples/calibration/errors.svg is not what the code draws: run with UPDATE_PICTURES=1"
    );
    // The picture's markers carry the answer's per-measurement errors, and sit where the
    // logarithmic axis puts them.
    let doc = roxmltree::Document::parse(&drawn).unwrap();
    let area =
        doc.descendants().find(|n| n.has_tag_name("g") && n.attribute("class") == Some("hx-area")).unwrap();
    let num = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
    let (d0, d1, y0, y1) =
        (num(&area, "data-d0"), num(&area, "data-d1"), num(&area, "data-y0"), num(&area, "data-y1"));
    for (class, which) in [("hx-before", "before"), ("hx-after", "after")] {
        let marks: Vec<_> = doc.descendants().filter(|n| n.attribute("class") == Some(class)).collect();
        assert_eq!(marks.len(), 80, "{class}");
        for m in marks {
            let set = m.attribute("data-set").unwrap();
            let k: usize = m.attribute("data-index").unwrap().parse().unwrap();
            let e = v["residual"][set][which]["per_measurement"][k].as_f64().unwrap();
            assert!((num(&m, "data-error") - e).abs() <= 1e-5 * e, "{class} {set} {k}");
            let centre = if m.has_tag_name("circle") { num(&m, "cy") } else { num(&m, "y") + 3.5 };
            let want = y0 + (e.log10() - d0) / (d1 - d0) * (y1 - y0);
            assert!((centre - want).abs() <= 0.06, "{class} {set} {k}: y {centre} against {want}");
        }
    }
    // The README shows the picture and the commands that made it.
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for s in [
        "examples/calibration/errors.svg",
        "hexaslide calibration-poses --input examples/calibration/poses-request.json",
        "hexaslide calibrate --input examples/calibration/request.json --output paper-calibrated.toml --svg errors.svg",
        "hexaslide plan --input examples/calibration/plan.json --robot-file paper-calibrated.toml",
    ] {
        assert!(readme.contains(s), "README: {s}");
    }
    // The calibrated file plans (examples/calibration/plan.json names "paper-calibrated").
    let o = crate::cli::run(
        &["plan", "--input", &format!("{DIR}/plan.json"), "--robot-file", toml.to_str().unwrap()],
        "",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(plan["checks"]["ok"], true, "{}", plan["checks"]);
    std::fs::remove_dir_all(&dir).ok();
}
