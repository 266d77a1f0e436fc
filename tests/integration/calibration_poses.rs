//! Pose selection for calibration (issue 22): the chosen poses keep every limit, and the
//! identification they give is better conditioned than that of random poses, by the fit's own
//! measure (`calibrate` on simulated measurements at them reports the same condition).

use hexaslide::calibration::poses::within_limits;
use hexaslide::calibration::{Groups, Options, Probe, Region, SelectOptions, calibrate, select_poses};
use hexaslide::cancel::Cancel;
use hexaslide::kinematics::{LinkModel, PoseState, inverse_kinematics};
use hexaslide::model::{Robot, paper_spec};
use nalgebra::Vector3;

use crate::calibration::{Kind, simulate};

fn opts(count: usize, probe: Probe) -> SelectOptions {
    let robot = Robot::paper();
    SelectOptions {
        count,
        probe,
        region: Region::about(&robot.home()),
        noise: Default::default(),
        groups: Groups::default(),
        candidates: 300,
        seed: 7,
    }
}

#[test]
fn selected_tracker_poses_keep_every_limit_and_beat_random_ones() {
    let o = opts(50, Probe::Pose);
    let s = select_poses(&paper_spec(), &o, &Cancel::default()).unwrap();
    eprintln!(
        "condition {} (rank {}), random {} (rank {})",
        s.condition, s.rank, s.random_condition, s.random_rank
    );
    assert_eq!(s.poses.len(), 50);
    assert_eq!(s.rank, 54);
    assert!(s.condition < s.random_condition, "{} vs {}", s.condition, s.random_condition);
    let robot = Robot::paper();
    for p in &s.poses {
        for (k, v) in p.iter().enumerate() {
            assert!(*v >= o.region.min[k] && *v <= o.region.max[k]);
        }
        // Every limit, checked here by hand on the stroke: inside the allowed range.
        let kin = inverse_kinematics(&robot, &PoseState::at_rest(*p), LinkModel::Slender).unwrap();
        for (i, leg) in robot.legs().iter().enumerate() {
            let (lo, hi) = leg.lambda_range(robot.limits().stroke_margin);
            assert!(kin.legs[i].lambda >= lo && kin.legs[i].lambda <= hi);
        }
        assert!(within_limits(&robot, p));
    }
    // The fit's own condition for measurements at these poses is the one reported.
    let ms = simulate(&paper_spec(), &s.poses, |_| Kind::Pose, None);
    let c = calibrate(&paper_spec(), &ms, &[], &Options::default(), &Cancel::default()).unwrap();
    assert_eq!(c.rank, s.rank);
    assert!((c.condition / s.condition - 1.0).abs() < 1e-6, "{} vs {}", c.condition, s.condition);
    // Deterministic: the same request gives the same poses.
    assert_eq!(select_poses(&paper_spec(), &o, &Cancel::default()).unwrap().poses, s.poses);
}

#[test]
fn selected_target_point_poses_beat_random_ones() {
    let targets =
        vec![Vector3::new(0.12, 0.0, 0.0), Vector3::new(-0.06, 0.1, 0.01), Vector3::new(-0.06, -0.1, -0.02)];
    let s = select_poses(&paper_spec(), &opts(30, Probe::Points(targets)), &Cancel::default()).unwrap();
    eprintln!(
        "points: condition {} (rank {}), random {} (rank {})",
        s.condition, s.rank, s.random_condition, s.random_rank
    );
    assert_eq!(s.rank, 54);
    assert!(s.condition < s.random_condition);
}

#[test]
fn a_region_out_of_reach_is_refused_naming_it() {
    let mut o = opts(10, Probe::Pose);
    o.candidates = 10;
    o.region.min[2] = 2.0;
    o.region.max[2] = 2.1;
    let e = select_poses(&paper_spec(), &o, &Cancel::default()).unwrap_err();
    assert_eq!(e.field(), "region");
    assert!(e.to_string().contains("only 0 of 500 random poses"), "{e}");
    let mut o = opts(10, Probe::Pose);
    o.region.min[4] = 0.2;
    o.region.max[4] = 0.1;
    assert_eq!(select_poses(&paper_spec(), &o, &Cancel::default()).unwrap_err().field(), "region.min[4]");
}

// ---------------------------------------------------------------------------------------------
// The wires: POST /v1/calibration/poses, gRPC CalibrationPoses, hexaslide calibration-poses
// ---------------------------------------------------------------------------------------------

mod wires {
    use hexaslide::api::Robots;
    use hexaslide::api::calibration_poses::{PosesRequest, calibration_poses};
    use hexaslide::cancel::Cancel;
    use hexaslide_client::{Code, pb};

    use crate::service::{post, start_default};

    const REQ: &str = r#"{"count": 12, "kind": "points", "candidates": 60, "seed": 3}"#;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn calibration_poses_on_http_grpc_and_the_cli_agree() {
        let s = start_default().await;
        let req: PosesRequest = hexaslide::api::from_json(REQ).unwrap();
        let want = calibration_poses(&Robots::builtin(), &req, &Cancel::default()).unwrap();
        let r = post(&s.url("/v1/calibration/poses"), REQ).await;
        assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
        let json = serde_json::to_string(&want).unwrap() + "\n";
        assert_eq!(String::from_utf8(r.body.clone()).unwrap(), json);
        let v = r.json();
        assert_eq!(v["poses"].as_array().unwrap().len(), 12);
        assert_eq!(v["kind"], "points");
        assert!(want.condition < want.random_condition);
        let o = crate::cli::run(&["calibration-poses", "--input", "-"], REQ);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(String::from_utf8(o.stdout).unwrap(), json);
        let c = s.client().await;
        let g = c
            .calibration_poses(pb::CalibrationPosesRequest {
                count: 12,
                kind: pb::CalibrationKind::Points as i32,
                candidates: Some(60),
                seed: Some(3),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(g.poses, want.poses.iter().flatten().copied().collect::<Vec<_>>());
        assert_eq!((g.condition, g.random_condition), (want.condition, want.random_condition));
        assert_eq!(g.kind, pb::CalibrationKind::Points as i32);
        // Errors name the field.
        for (body, status, field) in [
            (r#"{"count": 0}"#, 400, "count"),
            (r#"{"count": 5, "candidates": 4}"#, 400, "candidates"),
            (r#"{"count": 5, "targets": [[0, 0, 0]]}"#, 400, "targets"),
            (r#"{"count": 5, "kind": "ball_bar", "targets": [[0, 0, 0]]}"#, 400, "targets"),
            (
                r#"{"count": 5, "kind": "points", "ball_bar": {"base": [0, 0, 0], "platform": [0, 0, 0]}}"#,
                400,
                "ball_bar",
            ),
            (
                r#"{"count": 5, "region": {"min": [0, 0, 2, 0, 0, 0], "max": [0, 0, 2.1, 0, 0, 0]}, "candidates": 5}"#,
                422,
                "region",
            ),
            (
                r#"{"count": 5, "region": {"min": [0, 0, 1, 0, 0, 0], "max": [0, 0, 0.9, 0, 0, 0]}}"#,
                400,
                "region.min[2]",
            ),
            (r#"{"count": 5, "noise": {"slider": 0}}"#, 400, "noise.slider"),
            (r#"{"count": 5, "kind": "laser"}"#, 400, "kind"),
        ] {
            let r = post(&s.url("/v1/calibration/poses"), body).await;
            assert_eq!(r.status, status, "{body}: {}", String::from_utf8_lossy(&r.body));
            assert_eq!(r.problem().field, field, "{body}");
        }
        let e = c
            .calibration_poses(pb::CalibrationPosesRequest {
                count: 5,
                region_min: vec![0.0; 6],
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument);
        assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("region.max"));
        let e = c
            .calibration_poses(pb::CalibrationPosesRequest {
                count: 5,
                targets: vec![0.0; 4],
                kind: 2,
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("targets"));
        let o = crate::cli::run(&["calibration-poses", "--input", "-"], r#"{"count": 0}"#);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("count"));
        s.stop().await;
    }
}
