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
        for k in 0..6 {
            assert!(p[k] >= o.region.min[k] && p[k] <= o.region.max[k]);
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
